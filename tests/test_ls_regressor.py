"""The least-squares identifier's regressor deflection with the actuator model (law._ls_into)
against a rate limiter stepped apart and against JSBSim's, the modelled deflection's rate, and the
deflection paired with a measurement the sensors' latency old."""

import math

import numpy as np
import pytest

from jsbadapt import model
from jsbadapt.law import LS_LATENCY_STEPS, LS_PHI, LS_UA, LS_URP, LawConfig, _ls_into, initial_state


def _seen_over_a_law_step(ua, u, travel, n):
    """The positions the aircraft meets over the n FDM steps of a law step holding ``u``: a rate
    limiter moving at most ``travel`` an FDM step, whose first step the aerodynamics fly at the
    old position (JSBSim's frame order), stepped one FDM step at a time."""
    pos, seen = np.array(ua, float), []
    for _ in range(n):
        seen.append(pos.copy())
        pos = pos + np.clip(u - pos, -travel, travel)
    return np.mean(seen, axis=0)


@pytest.mark.parametrize("rate", [1.0, 0.5, 2.0])
def test_the_regressor_deflection_is_the_mean_position_over_the_laws_step(f16_sets, rng, rate):
    # with the actuator model at 10 FDM steps a law step the identifier's regressors take the mean
    # position the aircraft meets over the step, for a small move (the first update completes it),
    # a part-rate and a full-rate one (at 1 rad/s; the other rates move them into other parts); without
    # it, u itself: the identifier without the model, given that deflection (stepped apart, FDM step
    # by FDM step), must write the same regressor rates
    ps = f16_sets["FC1"]
    k = ps.known
    x = model.trim_state(ps) + rng.normal(0, 0.03, 7)
    n, wa = 10, 100.0                            # at 1 rad/s the rate limiter passes 0.001 rad an FDM step
    ua, u = np.array([0.01, -0.02, 0.015]), np.array([0.0104, -0.0255, -0.005])
    seen = _seen_over_a_law_step(ua, u, rate / (wa * n), n)
    rates = {}
    for name, cfg, deflection in (         # u as the law passes it: a tuple
            ("model", LawConfig(adaptation="ls", ls_actuators=True, ls_fdm_steps=n, actuator_wn=wa, u_rate=rate), u),
            ("plain", LawConfig(adaptation="ls"), seen)):
        xi = initial_state(ps.wu, 0.3, ls_p0=cfg.ls_p0)
        xi[LS_UA:LS_UA + 3] = ua
        out = np.zeros((1, len(xi)))
        _ls_into(x, tuple(deflection), xi, model.psi0_t(x, k), model.psi_rows_t(x, k, model.trig_t(x, k)), x[3] - k.alpha0,
                 cfg.gains[0], out, 0, 0)
        rates[name] = out[0, LS_PHI:LS_PHI + 21]
    np.testing.assert_allclose(rates["model"], rates["plain"], rtol=1e-12, atol=1e-15)


def test_the_held_share_is_what_jsbsims_aileron_gives_the_roll_rate():
    # the F-16 trimmed at FC2 in JSBSim at 1 kHz, the aileron commanded 0.06 and 0.5 deg (one and 6.25
    # FDM steps of its 80 deg/s) and held
    # for 10 FDM steps (a 100 Hz law step): the roll rate those steps build, against what the mean
    # position of the identifier's model predicts (l_delta_a from the first FDM step's increment, so
    # only the share is tested): the full-rate share 0.45 of the rule before is 2 times off for the
    # small move (the surface is there after one update)
    from jsbadapt import api
    from jsbadapt.case import make_plant, prepare
    from jsbadapt.law import _held_share
    from jsbadapt.record import READ_X
    c = api.case(maneuver="paper-fig3", fc="FC2", rate=1000)
    p = prepare(c)
    rate_step = p.law.u_rate[0] / 1000.0                # rad an FDM step
    for move_deg in (0.06, 0.5):
        plant = make_plant(c, p.aircraft, p.fc, p.truth)
        plant.reset()
        u = np.radians([move_deg, 0.0, 0.0])
        dp = []
        for _ in range(10):
            plant.apply(u)
            dp.append(plant.advance(0.001)[READ_X])
        gain = dp[1] / min(u[0], rate_step)              # the first FDM step flies the old position
        share = _held_share(u[0] / rate_step, 10.0)
        np.testing.assert_allclose(dp[-1], gain * share * u[0] * 10, rtol=0.04)   # 0.884 and 0.628 of 0.9 and 0.636: the roll damping


def test_the_modelled_deflection_moves_by_the_rate_limiters_step_over_one_law_step(f16_sets, rng):
    # ua_dot = actuator_wn (ua_next - ua): one Euler step of 1 / actuator_wn (the law's step) lands
    # ua on the rate limiter's output, as JSBSim moves the surface; the limiter passes at most
    # u_rate / actuator_wn a step (0.01 rad here), so a large command moves ua by that and no more
    ps = f16_sets["FC1"]
    k = ps.known
    x = model.trim_state(ps) + rng.normal(0, 0.03, 7)
    ua, u = np.array([0.01, -0.02, 0.015]), np.array([0.3, -0.025, -0.2])
    wa, rate = 100.0, 1.0
    cfg = LawConfig(adaptation="ls", ls_actuators=True, ls_fdm_steps=10, actuator_wn=wa, u_rate=rate)
    xi = initial_state(ps.wu, 0.3, ls_p0=cfg.ls_p0)
    xi[LS_UA:LS_UA + 3] = ua
    out = np.zeros((1, len(xi)))
    _ls_into(x, tuple(u), xi, model.psi0_t(x, k), model.psi_rows_t(x, k, model.trig_t(x, k)), x[3] - k.alpha0,
             cfg.gains[0], out, 0, 0)
    np.testing.assert_allclose(ua + out[0, LS_UA:LS_UA + 3] / wa, [0.02, -0.025, 0.005], rtol=1e-12)


@pytest.mark.parametrize("actuators", [True, False])
@pytest.mark.parametrize("steps", [0.0, 0.375, 1.0, 2.5, 99.5, 100.0])
def test_the_regressor_deflection_is_the_history_interpolated_at_the_latency(f16_sets, rng, steps, actuators):
    # this step's deflection and the register's taps (newest first) as a history sampled once a
    # law step: the regressor takes it linearly interpolated ``steps`` back, from this step's own
    # (no latency) to the register's last tap (its longest latency, 100 steps), with the actuator
    # model or without; the taps it reads shift by a step, those past them rest (all of them
    # without a latency; the loop rate 1024 Hz makes the latency a whole number of steps exactly)
    ps = f16_sets["FC1"]
    k = ps.known
    x = model.trim_state(ps) + rng.normal(0, 0.03, 7)
    wa, u = 1024.0, rng.normal(0, 0.02, 3)
    past = rng.normal(0, 0.02, (LS_LATENCY_STEPS, 3))
    history = np.vstack([u, past])
    old = [np.interp(steps, np.arange(LS_LATENCY_STEPS + 1), history[:, c]) for c in range(3)]
    rates = {}
    for name, cfg, deflection in (
            ("late", LawConfig(adaptation="ls", ls_actuators=actuators, actuator_wn=wa, u_rate=1.0,
                               ls_latency_s=steps / wa), u),
            ("plain", LawConfig(adaptation="ls"), old)):
        xi = initial_state(ps.wu, 0.3, ls_p0=cfg.ls_p0)
        xi[LS_UA:LS_UA + 3] = u
        xi[LS_URP:LS_URP + 3 * LS_LATENCY_STEPS] = past.ravel()
        out = np.zeros((1, len(xi)))
        _ls_into(x, tuple(deflection), xi, model.psi0_t(x, k), model.psi_rows_t(x, k, model.trig_t(x, k)),
                 x[3] - k.alpha0, cfg.gains[0], out, 0, 0)
        rates[name] = out[0]
    np.testing.assert_allclose(rates["late"][LS_PHI:LS_PHI + 21], rates["plain"][LS_PHI:LS_PHI + 21], rtol=1e-12)
    shifted = (past.ravel() + rates["late"][LS_URP:LS_URP + 3 * LS_LATENCY_STEPS] / wa).reshape(LS_LATENCY_STEPS, 3)
    read, rest = math.ceil(steps), 0 if steps == 0 else int(steps) + 1     # a whole latency may shift its next tap
    np.testing.assert_allclose(shifted[:read], history[:read], rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(shifted[rest:], past[rest:])
