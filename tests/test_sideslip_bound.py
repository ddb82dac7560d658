"""scripts/gust_sideslip_bound.py's bound, checked on sideslips whose answer is known in closed form."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "gust_sideslip_bound.py"
spec = importlib.util.spec_from_file_location("gust_sideslip_bound", SCRIPT)
gsb = importlib.util.module_from_spec(spec)
spec.loader.exec_module(gsb)

N_R, N_DELTA_R = -0.713, -4.10


def sine(f_hz: float, amplitude_deg: float) -> np.ndarray:
    t = np.arange(0.0, 10.0, 1.0 / gsb.RATE_HZ)
    return amplitude_deg * np.sin(2 * math.pi * f_hz * t)[None, :]


def test_a_gust_below_the_bandwidth_is_cancelled_by_the_rudder_its_yaw_equation_needs():
    # beta_g = A sin(w t): r = A w cos(w t), dr = (r_dot - n_r r) / n_delta_r of amplitude A w sqrt(w^2 + n_r^2) / |n_delta_r|
    A, f = 0.5, 0.3
    w = 2 * math.pi * f
    row = gsb.bound(sine(f, A), N_R, N_DELTA_R, 3.0)
    assert row["left_deg"][0] < 0.02 * A
    assert row["dr_deg"][0] == pytest.approx(A * w * math.hypot(w, N_R) / abs(N_DELTA_R), rel=0.02)
    assert row["dr_rate_deg_s"][0] == pytest.approx(A * w * w * math.hypot(w, N_R) / abs(N_DELTA_R), rel=0.02)


def test_a_gust_above_the_bandwidth_is_left_whole_and_asks_nothing_of_the_rudder():
    A = 0.5
    row = gsb.bound(sine(12.5, A), N_R, N_DELTA_R, 1.0)     # 8 samples a period: the peaks sampled
    assert row["left_deg"][0] == pytest.approx(A, rel=0.03)
    assert row["dr_deg"][0] < 0.01 * (2 * math.pi * 12.5) ** 2 * A / abs(N_DELTA_R)
