"""The least-squares identifier's regressor deflection with the actuator model (law._ls_into)
against its docstring's formula, computed apart, and the modelled deflection's rate."""

import numpy as np

from jsbadapt import model
from jsbadapt.law import LS_PHI, LS_UA, LawConfig, _ls_into, initial_state


def test_the_regressor_deflection_is_the_mean_position_over_the_laws_step(f16_sets, rng):
    # with the actuator model, the identifier's regressors take ua + ls_ramp (ua_next - ua) for the
    # deflection (ua_next: one law step of the rate limiter towards u); without it, u itself: the
    # identifier without the model, given that deflection, must write the same regressor rates
    ps = f16_sets["FC1"]
    k = ps.known
    x = model.trim_state(ps) + rng.normal(0, 0.03, 7)
    ua, u = np.array([0.01, -0.02, 0.015]), np.array([0.03, -0.01, -0.005])
    ramp, wa, rate = 0.45, 100.0, 1.0                     # the rate limiter passes at most 0.01 rad a step
    ua_next = ua + np.clip(u - ua, -rate / wa, rate / wa)
    rates = {}
    for name, cfg, deflection in (         # u as the law passes it: a tuple
            ("model", LawConfig(adaptation="ls", ls_actuators=True, ls_ramp=ramp, actuator_wn=wa, u_rate=rate), u),
            ("plain", LawConfig(adaptation="ls"), ua + ramp * (ua_next - ua))):
        xi = initial_state(ps.wu, 0.3, ls_p0=cfg.ls_p0)
        xi[LS_UA:LS_UA + 3] = ua
        out = np.zeros((1, len(xi)))
        _ls_into(x, tuple(deflection), xi, model.psi0_t(x, k), model.psi_rows_t(x, k, model.trig_t(x, k)), x[3] - k.alpha0,
                 cfg.gains[0], out, 0, 0)
        rates[name] = out[0, LS_PHI:LS_PHI + 21]
    np.testing.assert_allclose(rates["model"], rates["plain"], rtol=1e-12, atol=1e-15)


def test_the_modelled_deflection_moves_by_the_rate_limiters_step_over_one_law_step(f16_sets, rng):
    # ua_dot = actuator_wn (ua_next - ua): one Euler step of 1 / actuator_wn (the law's step) lands
    # ua on the rate limiter's output, as JSBSim moves the surface; the limiter passes at most
    # u_rate / actuator_wn a step (0.01 rad here), so a large command moves ua by that and no more
    ps = f16_sets["FC1"]
    k = ps.known
    x = model.trim_state(ps) + rng.normal(0, 0.03, 7)
    ua, u = np.array([0.01, -0.02, 0.015]), np.array([0.3, -0.025, -0.2])
    wa, rate = 100.0, 1.0
    cfg = LawConfig(adaptation="ls", ls_actuators=True, ls_ramp=0.45, actuator_wn=wa, u_rate=rate)
    xi = initial_state(ps.wu, 0.3, ls_p0=cfg.ls_p0)
    xi[LS_UA:LS_UA + 3] = ua
    out = np.zeros((1, len(xi)))
    _ls_into(x, tuple(u), xi, model.psi0_t(x, k), model.psi_rows_t(x, k, model.trig_t(x, k)), x[3] - k.alpha0,
             cfg.gains[0], out, 0, 0)
    np.testing.assert_allclose(ua + out[0, LS_UA:LS_UA + 3] / wa, [0.02, -0.025, 0.005], rtol=1e-12)
