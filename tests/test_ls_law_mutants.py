"""The least-squares law's newer code against its docstrings' definitions, where the mutation run
(``scripts/mutation.py --modules law-ls``) found the other tests blind: the identification input's
amplitude rule, the residual estimators' bandwidths and bounds, z_alpha's hold at its range, the
held share of a surface's move, the covariances' start, the projection of least squares, the
hedge's shortfall; (``--modules law-s25``) the moments' identifier's rates and Dh's own guard; and
(``--modules law-s26``) the options' checks at their bounds."""

import math

import numpy as np
import pytest

from jsbadapt import model
from jsbadapt.law import (IDENTIFICATION_HZ, IDENTIFICATION_RATE_SHARE, IDENTIFICATION_RESPONSE_DEG, LS_ORES,
                          LS_P_OFF, LS_SIZES, LS_T, LS_THETA, LS_W1G, LS_W1GPHI, LS_W1H, LS_W1P, LS_W1PHI,
                          OUTPUT_RESIDUAL_RAMP_S, W1H, LawConfig, _held_share, _ls_into, _ls_w1_into, _output_residual,
                          _z_alpha_held, identification_input, initial_state, modular_gains)
from jsbadapt.names import W1_NAMES, W2_NAMES, WU_NAMES


def test_the_alpha_scaled_aileron_derivatives_start_at_their_own_covariance():
    # initial_state's ls_alpha_p0: P's diagonal at l_alpha_delta_a (roll) and n_alpha_delta_a (yaw)
    # takes it, every other entry of every axis stays ls_p0 I, z_alpha's covariance ls_p0
    names = W1_NAMES + W2_NAMES + WU_NAMES            # xi[3:26]
    xi = initial_state(np.ones(7), 0.1, ls_p0=1e10, ls_alpha_p0=1e8)
    off = 0
    for n, po in zip(LS_SIZES, LS_P_OFF):
        own = [names[i - W1H.start] in ("l_alpha_delta_a", "n_alpha_delta_a") for i in LS_THETA[off:off + n]]
        np.testing.assert_array_equal(xi[po:po + n * n].reshape(n, n), np.diag(np.where(own, 1e8, 1e10)))
        off += n
    assert xi[LS_W1P] == 1e10


@pytest.mark.parametrize("n", [1.0, 2.0, 10.0])
def test_the_held_share_is_the_mean_part_of_the_move_met_over_the_fdm_steps(n):
    # _held_share's definition: FDM step k + 1 (k = 0 .. n - 1) meets min(k / m, 1) of a move of m
    # steps' travel; a move of no travel (m = 0) is complete from the first update on
    for m in sorted({0.0, 0.25, 0.5, 1.0, 1.5, n / 2, n - 0.5, n}):
        if 0.0 <= m <= n:
            want = np.mean([min(k / m, 1.0) if m > 0 else float(k > 0) for k in range(int(n))])
            assert _held_share(m, n) == pytest.approx(want, rel=1e-12, abs=1e-15), m


def test_the_output_residual_takes_each_equations_share_within_its_own_bound(f16_sets, rng):
    # _output_residual: per equation (dalpha, beta) share_i clip(lambda (y_i - z_i), +-cap_i), times
    # min(1, t / OUTPUT_RESIDUAL_RAMP_S); distinct shares and bounds so that each has its own
    ps = f16_sets["FC1"]
    k = ps.known
    lam, share, cap = 10.0, np.array([0.7, 0.4]), np.radians([1.0, 0.2])
    g = LawConfig(adaptation="ls", ls_output_residual=share, ls_output_residual_wn=lam,
                  ls_output_residual_max_deg_s=np.degrees(cap)).gains[0]
    for fa in (-3.0, -0.5, 0.5, 3.0):              # the gap in units of its bound: beyond it or within
        for fb in (-3.0, -0.5, 0.5, 3.0):
            x = model.trim_state(ps) + rng.normal(0, 0.02, 7)
            xi = initial_state(ps.wu, 0.1, ls_p0=1e8)
            y = np.array([x[3] - k.alpha0, x[4]])
            gap = np.array([fa, fb]) * cap / lam
            xi[LS_ORES:LS_ORES + 2] = y - gap
            xi[LS_T] = rng.uniform(0.0, 2.0 * OUTPUT_RESIDUAL_RAMP_S)
            want = min(1.0, xi[LS_T] / OUTPUT_RESIDUAL_RAMP_S) * share * np.clip(lam * gap, -cap, cap)
            np.testing.assert_allclose(_output_residual(x, xi, k, g), want, rtol=1e-9, atol=1e-15)


def test_z_alpha_moves_inwards_from_its_bounds(f16_sets, rng):
    # _z_alpha_held holds the estimate only against an update out of z_alpha_range: at either bound,
    # or past it, an update back into the range, small or large, is the least squares' own P pg eps / m2
    ps = f16_sets["FC1"]
    lo, hi = -2.0, -0.5
    cfg = LawConfig(adaptation="ls", ls_w1=True, z_alpha_range=(lo, hi))
    kap = cfg.ls_kappa                                # z_alpha's own: none given
    for z, push in [(z, into * p) for z, into in ((hi, -1.0), (hi + 0.05, -1.0), (lo, 1.0), (lo - 0.05, 1.0))
                    for p in (1e-4, 0.1)]:
        x = model.trim_state(ps) + rng.normal(0, 0.03, 7)
        xi = initial_state(ps.wu, 0.3, ls_p0=cfg.ls_p0)
        # pg = phif = 1 and the high-pass states at rest: eps = yf - z_alpha_hat = push
        xi[LS_W1PHI], xi[LS_W1G], xi[LS_W1GPHI], xi[W1H.start] = 1.0, 0.0, 0.0, z
        xi[LS_W1H] = x[3] - (z + push)
        xi[LS_W1P] = P = rng.uniform(10.0, 100.0)
        f0 = model.F0_t(x, ps.known, model.trig_t(x, ps.known))
        out = np.zeros((1, len(xi)))
        got = _z_alpha_held(_ls_w1_into(x, xi, f0, x[3] - ps.known.alpha0, cfg.gains[0], out, 0, 0), xi, cfg.gains[0])
        assert got == pytest.approx(P * push / (1.0 + kap * P), rel=1e-12), (z, push)


def test_the_rule_estimates_the_residuals_at_a_share_of_the_sample_rate_within_their_bandwidths(f16_sets):
    # modular_gains' docstring: ls_residual_wn = min(50, 0.4 rate_hz), ls_output_residual_wn =
    # min(10, 0.1 rate_hz) rad/s
    b = np.abs(f16_sets["FC1"].wu[[0, 3, 6]])
    got = [(modular_gains(f, control_power=b)["ls_residual_wn"], modular_gains(f, control_power=b)["ls_output_residual_wn"])
           for f in (50.0, 100.0, 1000.0)]
    np.testing.assert_allclose(got, [(20.0, 5.0), (40.0, 10.0), (50.0, 10.0)], rtol=1e-12)


def test_each_identification_amplitude_is_its_rate_limits_share_or_its_outputs_bound_whichever_is_less(rng):
    # identification_input's docstring: A_i = min(0.9 R_i / (2 pi f), the amplitude that moves the
    # surface's output by its bound, b_i A_i / (2 pi f)^2 = bound_i): the aileron's phi by roll's
    # power, the rudder's beta by yaw's, the elevator's alpha by pitch's
    w = 2.0 * math.pi * IDENTIFICATION_HZ
    bound = np.array(IDENTIFICATION_RESPONSE_DEG)[[0, 2, 1]]       # aileron, rudder, elevator
    capped = []
    for _ in range(60):
        R = np.exp(rng.uniform(np.log(0.5), np.log(50.0), 3))      # rad/s: aileron, rudder, elevator
        power = np.exp(rng.uniform(np.log(0.05), np.log(60.0), 3)) * rng.choice([-1.0, 1.0], 3)  # l_da, m_de, n_dr
        b = np.abs(power[[0, 2, 1]])
        want = np.minimum(IDENTIFICATION_RATE_SHARE * np.degrees(R) / w, bound * w * w / b)
        np.testing.assert_allclose(identification_input(100.0, R, power)["excitation_deg"], want, rtol=1e-12)
        capped.append(want < IDENTIFICATION_RATE_SHARE * np.degrees(R) / w)
    assert np.all(np.any(capped, axis=0)) and not np.any(np.all(capped, axis=0))   # both branches, each surface


@pytest.mark.parametrize("slack", [0.0, 1e-6, 0.5])
def test_the_least_squares_projection_leaves_an_inward_update_and_one_off_the_constraint(rng, slack):
    # _project_ls_rate acts only on an active constraint (a . wuh <= b) against an update out of the
    # set: on it, an inward update passes, a small one too; off it (slack > 0), any update does;
    # the identifier's filters anywhere (only wuh enters the slack)
    from jsbadapt.law import LS_H, LS_PHI, WUH, XI_LS_SIZE, _project_ls_rate
    for _ in range(10):
        a = np.zeros(7)
        a[rng.integers(7)] = rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 2.0)
        b = rng.normal()
        cfg = LawConfig(adaptation="ls", constraints=np.append(a, b)[None, :])
        xi = initial_state(rng.normal(size=7), ls_p0=1.0)
        xi[WUH] += a * (b + slack - a @ xi[WUH]) / (a @ a)          # a . wuh = b + slack
        xi[LS_H:LS_PHI + 21] = rng.normal(0.0, 10.0, 24)
        d = rng.normal(size=(1, XI_LS_SIZE))
        sign = 1.0 if slack == 0.0 else rng.choice([-1.0, 1.0])     # inward on the boundary, either way off it
        d[0, WUH] += a * (sign * rng.uniform(0.01, 2.0) - a @ d[0, WUH]) / (a @ a)
        raw = d.copy()
        _project_ls_rate(d, 0, 0, xi, cfg.gains[0])
        np.testing.assert_array_equal(d, raw)


@pytest.mark.parametrize("entry", range(7))
def test_the_least_squares_projection_holds_a_bound_on_each_control_estimate(rng, entry):
    # a one-entry row on each wuh entry in turn (n_delta_r's too): its axis (l_, m_, n_ by name)
    # projected in its covariance's metric, as test_law_helpers checks for rows on some of them
    from test_law_helpers import test_remark_1_for_least_squares_projects_the_whole_axis_in_its_covariances_metric \
        as projects
    projects(rng, "lmn".index(WU_NAMES[entry][0]), {entry: rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 2.0)})


def test_the_identification_input_is_nothing_after_its_window():
    # _excited: the input acts for t < T only; after the window the command passes unchanged
    from jsbadapt.law import _excited
    g = LawConfig(adaptation="ls", excitation_deg=[1.0, 2.0, 3.0], excitation_s=2.0).gains[0]
    assert all(_excited((0.1, 0.2, 0.3), t, g) == (0.1, 0.2, 0.3) for t in (2.0, 2.3, 5.1, 100.0))


@pytest.mark.parametrize("power", [None, [20.0, 15.0], [20.0, 15.0, 3.0, 1.0], [[20.0, 15.0, 3.0]]])
def test_the_gain_rule_refuses_a_control_power_not_of_three_channels(power):
    from jsbadapt.errors import InputError
    with pytest.raises(InputError, match="control power of roll, pitch and yaw"):
        modular_gains(100.0, control_power=power)


@pytest.mark.parametrize("noise", [-0.05, float("nan"), float("inf")])
def test_the_gain_rule_refuses_a_design_noise_that_is_not_a_non_negative_number(noise):
    # a negative noise was taken as the calm rule (only case.law_for checked it)
    from jsbadapt.errors import InputError
    with pytest.raises(InputError, match="design noise must be a non-negative number"):
        modular_gains(100.0, noise, [20.0, 15.0, 3.0], [1.4, 2.1, 1.0])


def test_a_rudder_strong_enough_holds_sideslips_large_error_gain_to_its_rate_loop():
    # modular_gains' docstring: beyond the knee c11_large + K0 = min(gearing b / c22, c22) (split
    # 1 : 4): a rudder of b > c22^2 / gearing takes c22 itself
    from jsbadapt.law import GEARING, SIDESLIP_RATE_LOOP
    for b_yaw, total in ((2.0 * SIDESLIP_RATE_LOOP ** 2 / GEARING, SIDESLIP_RATE_LOOP),
                         (0.5 * SIDESLIP_RATE_LOOP ** 2 / GEARING, 0.5 * SIDESLIP_RATE_LOOP)):
        g = modular_gains(1000.0, control_power=[20.0, 15.0, b_yaw])
        np.testing.assert_allclose([g["c11_large"][2], g["K0"][2]], [total / 5.0, 4.0 * total / 5.0], rtol=1e-12)


def test_a_constraint_off_its_bound_leaves_the_next_ones_projection(rng):
    # _project_ls_rate takes the rows one by one: a first row off its constraint, or on it against
    # an inward update, changes nothing of what the second, active against an outward one, makes
    from jsbadapt.law import WUH, XI_LS_SIZE, _project_ls_rate
    for first_slack in (0.5, 0.0):
        a1, a2 = np.eye(7)[0], -np.eye(7)[6]                        # l_delta_a >= b1, -n_delta_r >= b2
        xi = initial_state(rng.normal(size=7), ls_p0=1.0)
        b1, b2 = a1 @ xi[WUH] - first_slack, a2 @ xi[WUH]            # the second active
        d = rng.normal(size=(1, XI_LS_SIZE))
        d[0, WUH.start] = abs(d[0, WUH.start]) + 0.1                 # l_delta_a's update inward
        d[0, WUH.stop - 1] = abs(d[0, WUH.stop - 1]) + 0.1           # n_delta_r's outward of -n_delta_r >= b2
        both, second = d.copy(), d.copy()
        _project_ls_rate(both, 0, 0, xi, LawConfig(adaptation="ls", constraints=[np.append(a1, b1),
                                                                                  np.append(a2, b2)]).gains[0])
        _project_ls_rate(second, 0, 0, xi, LawConfig(adaptation="ls", constraints=[np.append(a2, b2)]).gains[0])
        assert not np.array_equal(second, d)                         # the second row acted
        np.testing.assert_array_equal(both, second)


def test_z_alpha_is_held_against_any_outward_update_at_or_past_its_bounds(f16_sets, rng):
    # z_alpha_range holds the estimate against an update out of it however small, at the bound and
    # past it (where an integration step overshot)
    ps = f16_sets["FC1"]
    lo, hi = -2.0, -0.5
    cfg = LawConfig(adaptation="ls", ls_w1=True, z_alpha_range=(lo, hi))
    for z, out_of in ((hi, 1.0), (hi + 0.05, 1.0), (lo, -1.0), (lo - 0.05, -1.0)):
        for push in (1e-4, 0.1, 3.0):
            x = model.trim_state(ps) + rng.normal(0, 0.03, 7)
            xi = initial_state(ps.wu, 0.3, ls_p0=cfg.ls_p0)
            xi[LS_W1PHI], xi[LS_W1G], xi[LS_W1GPHI], xi[W1H.start] = 1.0, 0.0, 0.0, z
            xi[LS_W1H] = x[3] - (z + out_of * push)                  # eps = out_of x push
            xi[LS_W1P] = rng.uniform(10.0, 100.0)
            f0 = model.F0_t(x, ps.known, model.trig_t(x, ps.known))
            out = np.zeros((1, len(xi)))
            held = _z_alpha_held(_ls_w1_into(x, xi, f0, x[3] - ps.known.alpha0, cfg.gains[0], out, 0, 0), xi, cfg.gains[0])
            assert held == 0.0, (z, push)


def test_no_law_step_carries_z_alpha_past_a_bound(f16_sets, rng):
    # _z_alpha_held: an update that would carry the estimate past a bound in a law step
    # (1 / actuator_wn) lands it on the bound; from above the range (the paper's start, 0) it may
    # fall into the range but not past its lower bound; a smaller update is the least squares' own
    ps = f16_sets["FC1"]
    lo, hi, hz = -2.0, -0.5, 100.0
    cfg = LawConfig(adaptation="ls", ls_w1=True, z_alpha_range=(lo, hi), actuator_wn=hz)
    for z, push, lands in ((hi - 1e-3, 5.0, hi), (lo + 1e-3, -5.0, lo), (0.0, -5.0, lo), (-1.0, 5.0, hi),
                           (-1.0, -5.0, lo), (-1.0, 1e-3, None), (0.0, -1e-3, None)):
        x = model.trim_state(ps) + rng.normal(0, 0.03, 7)
        xi = initial_state(ps.wu, 0.3, ls_p0=cfg.ls_p0)
        xi[LS_W1PHI], xi[LS_W1G], xi[LS_W1GPHI], xi[W1H.start] = 1.0, 0.0, 0.0, z
        xi[LS_W1H] = x[3] - (z + push)                                # eps = push
        xi[LS_W1P] = P = 1e4
        f0 = model.F0_t(x, ps.known, model.trig_t(x, ps.known))
        out = np.zeros((1, len(xi)))
        got = _z_alpha_held(_ls_w1_into(x, xi, f0, x[3] - ps.known.alpha0, cfg.gains[0], out, 0, 0), xi, cfg.gains[0])
        own = P * push / (1.0 + cfg.ls_kappa * P)
        want = own if lands is None else (lands - z) * hz
        assert got == pytest.approx(want, rel=1e-12), (z, push)
        assert lo - 1e-12 <= z + got / hz <= max(hi, z) + 1e-12, (z, push)


def test_the_residual_takes_its_own_filters_at_any_positive_bandwidth(f16_sets, rng):
    # ls_residual_wn > 0 selects the residual's own filters, a slow 0.5 rad/s as well as the rule's
    from test_law_helpers import test_the_residual_cancelled_is_each_axis_own as cancelled
    cancelled(f16_sets, rng, 0.5)


@pytest.mark.parametrize("hedge_rate", [False, True])
def test_the_hedges_shortfall_is_dh_times_what_the_limits_take_of_the_command(rng, hedge_rate):
    # _hedge_into's docstring: chi2_dot = -c22 chi2 + ramp Dh (u_r - u), u_r the command within the
    # travel (with ls_hedge_rate also within u_rate / actuator_wn of the modelled deflection ua),
    # ramp = min(1, t / HEDGE_RAMP_S); chi1_dot the caller's; the command sent held within the travel
    from jsbadapt.law import HEDGE_RAMP_S, LS_CHI1, LS_CHI2, LS_UA, OUT_U, OUT_XID, XI_LS_SIZE, _hedge_into
    lower, upper, rate, wa = np.radians([-20.0, -30.0, -25.0]), np.radians([21.5, 30.0, 10.0]), np.radians(
        [80.0, 120.0, 60.0]), 100.0
    g = LawConfig(adaptation="ls", ls_actuators=True, u_lower=lower, u_upper=upper, u_rate=rate, actuator_wn=wa,
                  ls_hedge_wn=[3.0, 2.0, 1.0], ls_hedge_rate=hedge_rate).gains[0]
    c22 = np.array([12.0, 9.0, 15.0])
    for _ in range(20):
        xi = rng.normal(0.0, 0.1, XI_LS_SIZE)
        xi[LS_UA:LS_UA + 3] = rng.uniform(lower, upper)
        xi[LS_T] = rng.uniform(0.0, 2.0 * HEDGE_RAMP_S)
        u = xi[LS_UA:LS_UA + 3] + rng.normal(0.0, 0.3, 3)         # past the travel, the rate, or within
        Dh, chi1d = rng.normal(size=(3, 3)), rng.normal(size=3)
        out = np.zeros((1, OUT_XID + XI_LS_SIZE))
        _hedge_into(xi, tuple(u), tuple(Dh.ravel()), tuple(chi1d), c22, g, out, 0, OUT_XID)
        lo, hi = lower, upper
        if hedge_rate:
            lo, hi = np.maximum(lo, xi[LS_UA:LS_UA + 3] - rate / wa), np.minimum(hi, xi[LS_UA:LS_UA + 3] + rate / wa)
        ramp = min(1.0, xi[LS_T] / HEDGE_RAMP_S)
        want = -c22 * xi[LS_CHI2:LS_CHI2 + 3] + ramp * Dh @ (np.clip(u, lo, hi) - u)
        np.testing.assert_allclose(out[0, OUT_XID + LS_CHI2:OUT_XID + LS_CHI2 + 3], want, rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(out[0, OUT_XID + LS_CHI1:OUT_XID + LS_CHI1 + 3], chi1d)
        np.testing.assert_array_equal(out[0, OUT_U:OUT_U + 3], np.clip(u, lower, upper))


@pytest.mark.parametrize("noise_deg", [0.0, 0.05])
def test_the_rule_hedges_each_channel_at_a_share_of_its_rate_loop(noise_deg):
    # HEDGE_SHARE: the hedge's decay rate a share of each channel's rate loop c22, under either rule
    from jsbadapt.law import HEDGE_SHARE
    for rate_hz in (50.0, 100.0, 1000.0):
        g = modular_gains(rate_hz, noise_deg, [20.0, 15.0, 3.0], np.radians([80.0, 120.0, 60.0]))
        np.testing.assert_allclose(np.divide(g["ls_hedge_wn"], g["c22"]), HEDGE_SHARE, rtol=1e-12)


@pytest.mark.parametrize("residual_wn, kappa", [(0.0, 0.02), (40.0, 0.02), (0.0, (0.01, 0.04, 0.3))])
def test_the_moments_identifiers_rates_are_normalised_least_squares_with_forgetting_on_the_high_passed_regression(
        f16_sets, rng, residual_wn, kappa):
    # _ls_into's docstring per axis: omega_a through 1 / (s + lambda) (h), Eq. 28's regressor
    # (psi_a, Psi_u,a) likewise (phif), both high-passed s / (s + mu) (their low-pass states G,
    # Gphi: hp = y - mu G), theta_dot = P pg eps / m2, P_dot = beta (1 - tr P / pmax) P - P pg pg' P / m2,
    # m2 = 1 + kappa pg' P pg; the regressor from model.psi_rows_t and model.Psi_u by name; with
    # ``ls_residual_wn`` the residual estimator's own filters of omega_a and of the regressor at that
    # bandwidth (h's and phif's equations); every other entry of the row untouched (no actuator model);
    # ``ls_kappa`` one value, or one an axis (roll, pitch, yaw)
    from jsbadapt.law import LS_G, LS_GPHI, LS_H, LS_PHI, LS_RH, LS_RPHI
    ps = f16_sets["FC1"]
    k = ps.known
    cfg = LawConfig(adaptation="ls", ls_forgetting=0.3, ls_highpass=1.5, ls_p0=10.0, ls_pmax=1000.0,
                    ls_residual_wn=residual_wn, ls_kappa=kappa)
    lam, mu, beta, pmax = cfg.ls_filter, cfg.ls_highpass, cfg.ls_forgetting, cfg.ls_pmax
    kap = np.broadcast_to(kappa, (3,))
    names = W1_NAMES + W2_NAMES + WU_NAMES            # xi[3:26]
    for _ in range(5):
        x = model.trim_state(ps) + rng.normal(0, 0.03, 7)
        u = rng.normal(0, 0.05, 3)                    # da, dr, de
        xi = initial_state(ps.wu, 0.3, ls_p0=cfg.ls_p0)
        xi[3:26] = rng.normal(0, 1.0, 23)
        for i in (LS_H, LS_G, LS_RH):
            xi[i:i + 3] = rng.normal(0, 0.05, 3)
        for i in (LS_PHI, LS_GPHI, LS_RPHI):
            xi[i:i + 21] = rng.normal(0, 0.05, 21)
        Ps = []
        for n, po in zip(LS_SIZES, LS_P_OFF):
            A = rng.normal(0, 1.0, (n, n))
            Ps.append(A @ A.T + 20.0 * np.eye(n))     # trace within pmax, forgetting at work
            xi[po:po + n * n] = Ps[-1].ravel()
        want = np.zeros(len(xi))
        want[LS_T] = 1.0
        rows = model.psi_rows_t(x, k, model.trig_t(x, k))
        pu = model.Psi_u(x, u, k)
        off = 0
        for a, (n, po, P) in enumerate(zip(LS_SIZES, LS_P_OFF, Ps)):
            idx = LS_THETA[off:off + n]
            # psi_a's entries are the axis's w2 names in order, then its control derivatives'
            phi = np.concatenate([rows[a], [pu[a, WU_NAMES.index(names[i - 3])] for i in idx[len(rows[a]):]]])
            s = slice(off, off + n)
            h, G = xi[LS_H + a], xi[LS_G + a]
            phif, gphi = xi[LS_PHI:LS_PHI + 21][s], xi[LS_GPHI:LS_GPHI + 21][s]
            pg = phif - mu * gphi
            eps = (x[a] - h) - mu * G - pg @ xi[idx]
            m2 = 1.0 + kap[a] * pg @ P @ pg
            want[LS_H + a] = -lam * h + lam * x[a] + model.psi0_t(x, k)[a]
            want[LS_G + a] = -mu * G + (x[a] - h)
            want[LS_PHI + off:LS_PHI + off + n] = -lam * phif + phi
            want[LS_GPHI + off:LS_GPHI + off + n] = -mu * gphi + phif
            if residual_wn > 0:
                want[LS_RH + a] = -residual_wn * xi[LS_RH + a] + residual_wn * x[a] + model.psi0_t(x, k)[a]
                want[LS_RPHI + off:LS_RPHI + off + n] = -residual_wn * xi[LS_RPHI + off:LS_RPHI + off + n] + phi
            want[idx] = P @ pg * eps / m2
            want[po:po + n * n] = (beta * (1.0 - np.trace(P) / pmax) * P - np.outer(P @ pg, P @ pg) / m2).ravel()
            off += n
        out = np.zeros((1, len(xi)))
        _ls_into(x, tuple(u), xi, model.psi0_t(x, k), rows, x[3] - k.alpha0, cfg.gains[0], out, 0, 0)
        np.testing.assert_allclose(out[0], want, rtol=1e-11, atol=1e-14)


def test_dh_is_guarded_at_its_own_tolerance_and_b_at_the_laws(f16_sets, rng):
    # LawConfig.guard: dh_singular_tol 0.01 below singular_tol 0.1 inverts a Dh of ratio 0.05 that
    # the plain tolerance refuses, refuses one of 0.005 naming 0.01, and leaves B's guard at 0.1
    # (phi-theta-beta banked 87 deg: B's ratio about cos phi); without its own, Dh's is singular_tol
    from jsbadapt.law import XI_SIZE, SingularityError, hadamard_ratio, law
    from jsbadapt.outputs import output_set
    ps = f16_sets["FC1"]
    k, out = ps.known, output_set("phi-alpha-beta")
    own, plain = LawConfig(dh_singular_tol=0.01), LawConfig()
    assert own.gains[0]["dh_singular_tol"] == 0.01 and plain.gains[0]["dh_singular_tol"] == 0.1
    x = model.trim_state(ps) + rng.normal(0, 0.02, 7)
    command = np.array([x[[5, 3, 4]], np.zeros(3), np.zeros(3)])
    for ratio, flies in ((0.05, True), (0.005, False)):
        xi = initial_state(ps.wu, 1.0)
        wu = np.array([1.0, 0.0, 0.0, ps.wu[3], math.sqrt(1.0 - ratio ** 2), 0.0, ratio])   # yaw row turned from roll's
        xi[XI_SIZE - 7:XI_SIZE] = wu
        assert hadamard_ratio(model.D(x, wu, k)) == pytest.approx(ratio, rel=1e-9)
        with pytest.raises(SingularityError, match=r"Dh is singular \(Hadamard ratio .* < 0.1\)"):
            law(x, xi, command, out, k, plain)
        if flies:
            assert np.all(np.isfinite(law(x, xi, command, out, k, own).u))
        else:
            with pytest.raises(SingularityError, match=r"Dh is singular \(Hadamard ratio .* < 0.01\)"):
                law(x, xi, command, out, k, own)
    banked = x.copy()
    banked[5], banked[6] = math.radians(87.0), 0.0
    xi = initial_state(ps.wu, 1.0)
    with pytest.raises(SingularityError, match=r"B is singular \(Hadamard ratio .* < 0.1\)"):
        law(banked, xi, command, output_set("phi-theta-beta"), k, own)


@pytest.mark.parametrize("option, value", [("ls_p0", 0.5), ("omega_max", 0.5), ("omegadot_max", 0.5),
                                           ("ls_alpha_p0", 0.5), ("ls_fdm_steps", 10), ("c11", 0.5)])
def test_an_option_just_inside_its_range_is_taken(option, value):
    # ls_p0, ls_alpha_p0, omega_max, omegadot_max, c11 > 0 and ls_fdm_steps a whole number >= 1: a
    # covariance start, a bound below one, or ten FDM steps a law step, is a value, not an error
    cfg = LawConfig(adaptation="ls", **{option: value})
    np.testing.assert_array_equal(getattr(cfg, option), value)


@pytest.mark.parametrize("options, field, value", [
    ({"actuator_wn": 1000.0, "ls_latency_s": 0.01}, "latency_steps", 10.0),   # seconds x the loop rate
    ({}, "least_squares", True), ({"ls_damping_bound": True}, "damping_bound", True)])
def test_the_least_squares_laws_options_are_taken_whatever_string_names_the_law(options, field, value):
    # an adaptation read from a file is an equal string, not the literal
    cfg = LawConfig(adaptation="".join(["l", "s"]), **options)
    assert cfg.gains[0][field] == pytest.approx(value)


def test_a_scalar_gain_stays_the_papers_scalar():
    # c11 and c22 are the paper's scalars unless given one a channel (LawConfig's docstring)
    cfg = LawConfig(c11=5.0)
    assert np.ndim(cfg.c11) == 0 and cfg.c11 == 5.0


def test_the_actuators_bandwidth_is_1_khz_where_no_loop_rate_sets_it():
    # LawConfig's docstring: actuator_wn the loop rate where the runner sets it, else 1 kHz
    assert LawConfig().gains[0]["actuator_wn"] == 1000.0
