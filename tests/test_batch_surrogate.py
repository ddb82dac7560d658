"""N surrogate cases in one compiled program give each case's own single-run figures."""

from dataclasses import replace

import numpy as np

from jsbadapt import maneuvers, metrics
from jsbadapt.law import LawConfig, initial_state
from jsbadapt.runner import RunOptions, simulate, simulate_surrogate_batch
from jsbadapt.surrogate import SurrogatePlant


def test_batch_equals_single_runs(f16_sets, rng):
    m = maneuvers.load("paper-fig3").with_duration(3.0)
    base = f16_sets["FC2"]
    truths = [replace(base, w2=base.w2 * rng.uniform(0.5, 1.5, 14), wu=base.wu * rng.uniform(0.5, 1.5, 7))
              for _ in range(4)]
    truths.append(replace(base, wu=base.wu * 0.05))   # a case that may blow up: must match too
    cfg = LawConfig()
    xi0 = np.array([initial_state(f16_sets["FC1"].wu, f) for f in (0.1, 0.3, 0.5, 1.0, 0.1)])
    batch = simulate_surrogate_batch(truths, m, xi0, cfg)
    for i, truth in enumerate(truths):
        r = simulate(SurrogatePlant(truth), m, RunOptions(xi0=xi0[i], law=cfg))
        s = metrics.summary(r)
        assert batch["diverged"][i] == s["diverged"]
        np.testing.assert_allclose(batch["e_max_deg"][i], s["e_max_deg"], rtol=1e-12)
        np.testing.assert_allclose(batch["u_max_deg"][i], s["u_max_deg"], rtol=1e-12)
        np.testing.assert_allclose(batch["p_max_deg_s"][i], s["p_max_deg_s"], rtol=1e-12)
        if not s["diverged"]:
            np.testing.assert_allclose(batch["final_error_deg"][i], s["final_error_deg"], rtol=1e-12)
