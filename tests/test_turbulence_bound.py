"""scripts/turbulence_bound.py's bounds, checked on disturbances whose answer is known in closed form."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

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
