"""The z_alpha identifier (law._ls_w1_into) against its docstring's equations, computed apart:
alpha_dot = f0_alpha + z_alpha dalpha through 1 / (s + lambda), high-passed, fitted by normalised
least squares with forgetting (Ioannou and Sun 4.3.6, the moments' identifier's), held within
z_alpha_range."""

import numpy as np

from jsbadapt import model
from jsbadapt.law import (LS_W1G, LS_W1GPHI, LS_W1H, LS_W1P, LS_W1PHI, W1H, LawConfig, _ls_w1_into, _z_alpha_held,
                          initial_state)

RANGE = (-2.0, -0.5)


def _setup(ps, rng, cfg):
    k = ps.known
    x = model.trim_state(ps) + rng.normal(0, 0.03, 7)
    xi = initial_state(ps.wu, 0.3, ls_p0=cfg.ls_p0)
    for i in (LS_W1H, LS_W1PHI, LS_W1G, LS_W1GPHI):
        xi[i] = rng.normal(0, 0.05)
    xi[LS_W1P] = rng.uniform(10.0, 100.0)
    xi[W1H.start] = rng.uniform(*RANGE)
    return x, xi, model.F0_t(x, k, model.trig_t(x, k)), x[3] - k.alpha0


def test_the_z_alpha_identifiers_rates_are_normalised_least_squares_on_the_filtered_alpha_equation(f16_sets, rng):
    ps = f16_sets["FC1"]
    cfg = LawConfig(adaptation="ls", ls_w1=True, ls_forgetting=0.3, ls_highpass=1.5, z_alpha_range=RANGE)
    lam, kap, mu, beta, pmax = cfg.ls_filter, cfg.ls_kappa, cfg.ls_highpass, cfg.ls_forgetting, cfg.ls_pmax
    for _ in range(10):
        x, xi, f0, dal = _setup(ps, rng, cfg)
        out = np.zeros((1, len(xi)))
        rate = _ls_w1_into(x, xi, f0, dal, cfg.gains[0], out, 0, 0)
        h, pf, P, gh, gphi, z = (xi[i] for i in (LS_W1H, LS_W1PHI, LS_W1P, LS_W1G, LS_W1GPHI, W1H.start))
        yf = x[3] - h                       # = phif z_alpha from a trimmed start
        pg = pf - mu * gphi                 # the high-passed regressor
        eps = yf - mu * gh - pg * z
        m2 = 1.0 + kap * P * pg ** 2
        want = {LS_W1H: -lam * h + lam * x[3] + f0[0], LS_W1PHI: -lam * pf + dal, LS_W1G: -mu * gh + yf,
                LS_W1GPHI: -mu * gphi + pf, LS_W1P: beta * (1.0 - P / pmax) * P - (P * pg) ** 2 / m2}
        np.testing.assert_allclose([out[0, i] for i in want], list(want.values()), rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(rate, P * pg * eps / m2, rtol=1e-12, atol=1e-15)


def test_the_z_alpha_estimate_is_held_at_a_bound_against_an_outward_update(f16_sets, rng):
    # pg = phif = 1 and the high-pass states at rest: eps = yf - z_alpha_hat, so yf above the
    # estimate pushes it up, below it down; at the bound it points out of, the update is 0
    ps = f16_sets["FC1"]
    cfg = LawConfig(adaptation="ls", ls_w1=True, z_alpha_range=RANGE)
    for bound, push in ((RANGE[1], 0.1), (RANGE[0], -0.1)):
        x, xi, f0, dal = _setup(ps, rng, cfg)
        xi[LS_W1PHI], xi[LS_W1G], xi[LS_W1GPHI], xi[W1H.start] = 1.0, 0.0, 0.0, bound
        xi[LS_W1H] = x[3] - (bound + push)
        out = np.zeros((1, len(xi)))
        assert _z_alpha_held(_ls_w1_into(x, xi, f0, dal, cfg.gains[0], out, 0, 0), xi, cfg.gains[0]) == 0.0
