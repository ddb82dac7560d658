"""`jsbadapt margins`: loop-at-a-time margins of the law linearised about trim (python-control)."""

import numpy as np
import pytest

from jsbadapt.law import LawConfig, modular_gains
from jsbadapt.margins import margins, sampled_loop


@pytest.mark.parametrize("rate,steps,law", [(1000.0, 1, "paper"), (1000.0, 1, "ls")])
def test_the_gain_margin_is_where_the_loop_meets_the_unit_circle(f16_sets, rate, steps, law):
    """Scaling one actuator's loop by its gain margin puts a closed-loop pole on the unit circle:
    the margins belong to the loop the law and the sampled aircraft make."""
    truth = f16_sets["FC1"]
    gains = modular_gains(rate, control_power=truth.wu[[0, 3, 6]]) if law == "ls" else {}
    cfg = LawConfig(adapt=False, adaptation="ls" if law == "ls" else "lyapunov", **gains)
    rows, pole = margins(truth, "phi-alpha-beta", cfg, rate, steps)
    assert pole < 1 + 1e-5                              # stable, but for theta's zero dynamics
    A, B, K = sampled_loop(truth, "phi-alpha-beta", cfg, rate, steps)

    def on_circle(K):
        return int(np.sum(np.abs(np.abs(np.linalg.eigvals(A + B @ K)) - 1.0) < 1e-3))
    for i, row in enumerate(rows):
        assert np.isfinite(row["gain_margin_db"]) and 0 < row["phase_margin_deg"] < 180, row
        scaled = K.copy()
        scaled[i] *= 10 ** (row["gain_margin_db"] / 20)
        # beside the zero dynamics' pole, one (or a pair) more on the unit circle
        assert on_circle(scaled) > on_circle(K), row


def test_margins_command(cli):
    rc, out, err = cli("margins", "--fc", "FC2", "--rate", "100", "--adaptation", "ls")
    assert rc == 0, err
    assert out.count("\n") >= 6 and "aileron" in out and "elevator" in out and "100 Hz over JSBSim at 1000 Hz" in out
    assert "stable but for the zero dynamics" in out
    rc, out, err = cli("margins", "--rate", "100", "--fdm-rate", "150")
    assert rc == 2 and err.count("\n") == 1


def test_the_least_squares_law_is_linearised_on_its_whole_state():
    """The default least-squares law (its identification input on) reads its clock and filters
    beyond the estimates: linearised on a state of the estimates alone, compiled code reads past
    the array's end unchecked. With numba's JIT off an index past the end raises, so the margins of
    the default law computed in plain Python show that every read is within the law's state."""
    import os
    import subprocess
    import sys
    code = ("from jsbadapt import params; from jsbadapt.aircraft import load_aircraft; "
            "from jsbadapt.case import law_for; from jsbadapt.margins import sampled_loop; "
            "ac = load_aircraft('f16'); truth = params.load(ac.params_path('FC1')); "
            "cfg = law_for('f16', False, {'adaptation': 'ls'}, adapt=False, rate_hz=100.0); "
            "assert cfg.excitation_deg is not None and max(cfg.excitation_deg) > 0; "
            "A, B, K = sampled_loop(truth, 'phi-alpha-beta', cfg, 100.0, 10); print(K.shape)")
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and "(3, 13)" in done.stdout, done.stderr[-2000:]
