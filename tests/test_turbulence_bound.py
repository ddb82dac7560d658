"""scripts/turbulence_bound.py's bounds, checked on disturbances whose answer is known in closed form."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import solve_discrete_lyapunov

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "turbulence_bound.py"
spec = importlib.util.spec_from_file_location("turbulence_bound", SCRIPT)
tb = importlib.util.module_from_spec(spec)
spec.loader.exec_module(tb)

N_R, N_DELTA_R = -0.713, -4.10
L_P, L_DELTA_A = -4.11, 26.96


def sine(f_hz: float, amplitude_deg: float) -> np.ndarray:
    t = np.arange(0.0, 10.0, 1.0 / tb.RATE_HZ)
    return amplitude_deg * np.sin(2 * math.pi * f_hz * t)[None, :]


def test_a_gust_below_the_bandwidth_is_cancelled_by_the_rudder_its_yaw_equation_needs():
    # beta_g = A sin(w t): r = A w cos(w t), dr = (r_dot - n_r r) / n_delta_r of amplitude A w sqrt(w^2 + n_r^2) / |n_delta_r|
    A, f = 0.5, 0.3
    w = 2 * math.pi * f
    row = tb.sideslip_bound(sine(f, A), N_R, N_DELTA_R, 3.0)
    assert row["left_deg"][0] < 0.02 * A
    assert row["dr_deg"][0] == pytest.approx(A * w * math.hypot(w, N_R) / abs(N_DELTA_R), rel=0.02)
    assert row["dr_rate_deg_s"][0] == pytest.approx(A * w * w * math.hypot(w, N_R) / abs(N_DELTA_R), rel=0.02)


def test_a_gust_above_the_bandwidth_is_left_whole_and_asks_nothing_of_the_rudder():
    A = 0.5
    row = tb.sideslip_bound(sine(12.5, A), N_R, N_DELTA_R, 1.0)     # 8 samples a period: the peaks sampled
    assert row["left_deg"][0] == pytest.approx(A, rel=0.03)
    assert row["dr_deg"][0] < 0.01 * (2 * math.pi * 12.5) ** 2 * A / abs(N_DELTA_R)


def test_a_rolling_moment_below_the_bandwidth_is_cancelled_by_the_aileron_it_asks_for():
    # m = A sin(w t): da = -m / l_delta_a, of amplitude A / l_delta_a and rate A w / l_delta_a
    A, f = 2.0, 0.3
    w = 2 * math.pi * f
    row = tb.roll_bound(sine(f, A), L_P, L_DELTA_A, 3.0)
    assert row["left_deg"][0] < 0.02 * math.degrees(A / (w * math.hypot(w, L_P)))
    assert row["da_deg"][0] == pytest.approx(math.degrees(A / L_DELTA_A), rel=0.02)
    assert row["da_rate_deg_s"][0] == pytest.approx(math.degrees(A * w / L_DELTA_A), rel=0.02)


def test_a_rolling_moment_above_the_bandwidth_rolls_the_aircraft_as_its_damping_lets_it():
    # phi = m / (s (s - l_p)): amplitude A / (w sqrt(w^2 + l_p^2)); the aileron asked for nothing
    A, f = 2.0, 12.5
    w = 2 * math.pi * f
    t = np.arange(0.0, 10.0, 1.0 / tb.RATE_HZ)
    onset = np.minimum(1.0, t / 2.0)        # from rest, as the turbulence starts: no transient from a step
    row = tb.roll_bound(sine(f, A) * onset, L_P, L_DELTA_A, 1.0)
    # within the 100 Hz sampling's error at 8 samples a period (+18 % measured); a roll through the
    # damping alone or the rate alone would be off by w / |l_p| (19) or w (79)
    assert row["left_deg"][0] == pytest.approx(math.degrees(A / (w * math.hypot(w, L_P))), rel=0.2)
    assert row["da_deg"][0] < 0.01 * math.degrees(A / L_DELTA_A)


def test_a_steadily_growing_gust_asks_the_rudder_for_its_yaw_equations_damping_term():
    # beta_g = c t^2: r = 2 c t, r_dot = 2 c, dr = 2 c (1 - n_r t) / n_delta_r, largest at the record's
    # last counted sample (n_r < 0: the damping term adds to the rate's)
    c = 0.01
    t = np.arange(0.0, 10.0, 1.0 / tb.RATE_HZ)
    row = tb.sideslip_bound((c * t * t)[None, :], N_R, N_DELTA_R, 3.0)
    last = t[tb._inner(t.size)][-1]
    assert row["dr_deg"][0] == pytest.approx(2 * c * (1 - N_R * last) / abs(N_DELTA_R), rel=0.03)


def test_a_rolling_moment_in_the_records_first_edge_s_asks_nothing_of_the_aileron():
    # a burst over the first 0.3 s (< EDGE_S), its aileron rate A pi / (0.3 l_delta_a) at its steepest:
    # the bound counts the record but its first and last EDGE_S
    A = 2.0
    t = np.arange(0.0, 10.0, 1.0 / tb.RATE_HZ)
    burst = np.where(t < 0.3, A * np.sin(math.pi * t / 0.3) ** 2, 0.0)[None, :]
    row = tb.roll_bound(burst, L_P, L_DELTA_A, 3.0)
    assert row["da_rate_deg_s"][0] < 0.05 * math.degrees(A * math.pi / (0.3 * L_DELTA_A))


# the F-16 at FC2 (its FC2.toml, rounded): Eq. 28's yaw plane
YAW = {"y_beta": -0.487, "n_beta": 14.54, "n_r": -0.713, "n_delta_r": -4.10, "alpha0": math.radians(-0.135)}
V_FPS, L_FT, SIGMA = 781.5, 1750.0, math.radians(0.55)


def test_the_scale_length_is_mil_f_8785cs_as_jsbsim_interpolates_it():
    low = lambda h: h / (0.177 + 0.000823 * h) ** 1.2      # Fig. 10, below 1,000 ft: 1,000 ft at 1,000
    assert tb.lateral_scale_ft(500.0) == pytest.approx(low(500.0))
    assert tb.lateral_scale_ft(1000.0) == pytest.approx(1000.0, rel=1e-3)
    assert tb.lateral_scale_ft(1500.0) == pytest.approx(1375.0, rel=1e-3)      # FGWinds: 1000 + (h - 1000) 0.75
    assert tb.lateral_scale_ft(2000.0) == tb.lateral_scale_ft(20000.0) == 1750.0
    assert tb.lateral_scale_ft(0.0) == pytest.approx(low(10.0))                 # clipped at 10 ft, as JSBSim


def test_the_gust_model_sampled_at_jsbsims_step_is_fgwinds_milspec_recursion():
    # FGWinds, milspec: xi_v = (1 - 2 T / tau_u) xi_v + sigma sqrt(4 T / tau_u) nu, tau_u = L / V, at T = 1 ms
    T, tau_u = 0.001, L_FT / V_FPS
    Ad, _, Qd, H = tb.yaw_plane(**{k: YAW[k] for k in ("y_beta", "n_beta", "n_r", "n_delta_r", "alpha0")},
                                gust=tb.milspec_lateral(SIGMA, L_FT, V_FPS), dt=T)
    assert Ad[3, 3] == pytest.approx(1.0 - 2.0 * T / tau_u, abs=1e-6)
    assert math.sqrt(Qd[3, 3]) == pytest.approx(SIGMA * math.sqrt(4.0 * T / tau_u), rel=1e-3)
    # and it keeps the gust's variance sigma^2 step after step
    assert Ad[3, 3] ** 2 * SIGMA ** 2 + Qd[3, 3] == pytest.approx(SIGMA ** 2, rel=1e-9)
    assert H[3] == 1.0 and H[0] == 1.0              # the aerodynamic sideslip: inertial + gust


def test_the_sampled_yaw_plane_is_its_continuous_equations_under_a_held_rudder_rate():
    dt = 0.01
    Ad, Bd, _, _ = tb.yaw_plane(**YAW, gust=tb.milspec_lateral(SIGMA, L_FT, V_FPS), dt=dt)
    z0, u = np.array([0.01, -0.02, 0.03, 0.015]), 0.4
    tau = L_FT / (2 * V_FPS)

    def f(z):       # the docstring's equations, beta = beta_i + beta_g
        beta = z[0] + z[3]
        return np.array([YAW["y_beta"] * beta - math.cos(YAW["alpha0"]) * z[1],
                         YAW["n_beta"] * beta + YAW["n_r"] * z[1] + YAW["n_delta_r"] * z[2], u, -z[3] / tau])
    z, h = z0.copy(), dt / 200
    for _ in range(200):            # RK4
        k1 = f(z); k2 = f(z + h / 2 * k1); k3 = f(z + h / 2 * k2); k4 = f(z + h * k3)
        z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(Ad @ z0 + Bd * u, z, rtol=1e-9, atol=1e-12)


def test_the_lq_law_has_the_least_mean_square_of_the_laws_about_it():
    Ad, Bd, Qd, H = tb.yaw_plane(**YAW, gust=tb.milspec_lateral(SIGMA, L_FT, V_FPS), dt=0.01)
    weight = 1e-6
    K = tb.lq_gain(Ad, Bd, H, weight)
    best = tb.lq_cost(Ad, Bd, Qd, H, weight, K)
    assert math.isfinite(best)
    rng = np.random.default_rng(0)
    for _ in range(12):
        other = K * (1.0 + 0.05 * rng.standard_normal(K.size))
        assert tb.lq_cost(Ad, Bd, Qd, H, weight, other) > best


def milspec_record(seeds: int, samples: int, seed: int) -> np.ndarray:
    """Gust sideslips (rad, (seeds, samples) at 100 Hz) by FGWinds' milspec recursion sampled at 100 Hz."""
    rng = np.random.default_rng(seed)
    a = math.exp(-0.01 * 2 * V_FPS / L_FT)
    g = np.zeros((seeds, samples))
    g[:, 0] = SIGMA * rng.standard_normal(seeds)
    for k in range(1, samples):
        g[:, k] = a * g[:, k - 1] + SIGMA * math.sqrt(1 - a * a) * rng.standard_normal(seeds)
    return g


def test_the_causal_floor_asks_more_rudder_rate_for_less_sideslip_and_clips_only_past_the_limit():
    g = milspec_record(6, 1000, 3)
    w1 = {"y_beta": YAW["y_beta"]}
    w2 = {"n_beta": YAW["n_beta"], "n_r": YAW["n_r"]}
    wu = {"n_delta_r": YAW["n_delta_r"]}
    rows = tb.causal_sideslip_floor(g, w1, w2, wu, YAW["alpha0"], V_FPS, L_FT, math.radians(120.0),
                                    math.radians(30.0), weights=(1e-4, 1e-6, 1e-8))["rows"]
    e = [r["left_deg"].mean() for r in rows]
    rate = [r["dr_rate_deg_s"].mean() for r in rows]
    assert e[0] > e[1] > e[2] and rate[0] < rate[1] < rate[2]
    assert e[0] < 0.7 * math.degrees(np.abs(g[:, 50:-50]).max(axis=1).mean())     # the law takes some of it
    slow = rows[0]
    assert slow["dr_rate_deg_s"].max() < 120.0
    np.testing.assert_array_equal(slow["clipped_deg"], slow["left_deg"])          # never clipped
    assert rows[2]["clipped_deg"].mean() > rows[2]["left_deg"].mean()             # clipped, and worse


def test_the_floors_flights_hold_the_mean_square_the_lq_law_is_designed_to():
    # the simulation on a long milspec record against the closed loop's stationary covariance
    g = milspec_record(4, 20000, 5)
    w1, w2, wu = {"y_beta": YAW["y_beta"]}, {"n_beta": YAW["n_beta"], "n_r": YAW["n_r"]}, {"n_delta_r": YAW["n_delta_r"]}
    weight = 1e-6
    row = tb.causal_sideslip_floor(g, w1, w2, wu, YAW["alpha0"], V_FPS, L_FT, math.radians(120.0), math.radians(30.0),
                                   weights=(weight,))["rows"][0]
    sigma = math.sqrt(np.mean(g[:, 50:-50] ** 2))
    Ad, Bd, Qd, H = tb.yaw_plane(**YAW, gust=tb.milspec_lateral(sigma, L_FT, V_FPS), dt=0.01)
    K = tb.lq_gain(Ad, Bd, H, weight)
    X = solve_discrete_lyapunov(Ad - np.outer(Bd, K), Qd)
    assert np.sqrt(np.mean(row["rms_deg"] ** 2)) == pytest.approx(math.degrees(math.sqrt(H @ X @ H)), rel=0.05)
    assert np.sqrt(np.mean(row["dr_rate_rms_deg_s"] ** 2)) == pytest.approx(math.degrees(math.sqrt(K @ X @ K)), rel=0.05)


def test_the_rms_floor_is_the_lq_laws_sideslip_where_its_rate_spends_the_limit():
    # the bound max_w J(w) - w R^2 meets the LQ law whose mean square rate is R^2 (the trade-off's envelope)
    Ad, Bd, Qd, H = tb.yaw_plane(**YAW, gust=tb.milspec_lateral(SIGMA, L_FT, V_FPS), dt=0.01)
    for weight in (1e-5, 1e-7):
        K = tb.lq_gain(Ad, Bd, H, weight)
        X = solve_discrete_lyapunov(Ad - np.outer(Bd, K), Qd)
        rate, beta = math.sqrt(K @ X @ K), math.sqrt(H @ X @ H)
        floor = tb.rms_floor(Ad, Bd, Qd, H, rate)
        assert 0.98 * beta < floor <= beta * (1 + 1e-9)
    assert tb.rms_floor(Ad, Bd, Qd, H, 1.0) < tb.rms_floor(Ad, Bd, Qd, H, 0.1)      # a faster rudder, a lower floor
