"""The least-squares law's hedge against its actuators' limits (law._hedge_into): on the design
model, with the surfaces held within limits the demand runs past, the law's Lyapunov function of
the compensated errors falls by exactly its dissipation; and on JSBSim at sea level in moderate
turbulence the hedged law flies a case the unhedged one loses."""

import numpy as np
import pytest

from design_flight import rk4_flight
from jsbadapt import maneuvers
from jsbadapt.law import HEDGE_RAMP_S, LS_CHI2, LS_T, LawConfig, initial_state, modular_gains
from jsbadapt.outputs import output_set
from jsbadapt.surrogate import SurrogatePlant

LIMIT_RAD = np.radians([1.0, 1.0, 1.0])      # aileron, rudder, elevator from trim: the demand runs past


def _balance(f16_sets, hedge_wn):
    """1.5 s of paper-fig1 on the design model at the true estimates (frozen), from body rates and
    angles off trim (p, q, r 0.2, -0.05, 0.1 rad/s; alpha, beta 0.01 rad), the deflections held
    within LIMIT_RAD, integrated by RK4: ``(V, its dissipation, the command over the limits (the
    largest of the three; the hedged law's is held within them))`` per step, ``V = (s's + z2'z2) / 2`` of the law's compensated errors (``z2 = omega_t - chi2``)."""
    m = maneuvers.load("paper-fig1").with_duration(1.5)
    truth = f16_sets[m.fc]
    plant = SurrogatePlant(truth, design=True)
    k, out = truth.known, output_set(m.outputs)
    gains = {**modular_gains(1000.0, control_power=f16_sets["FC1"].wu[[0, 3, 6]]), "s_knee_deg": 0.0,
             "c11_large": None, "ls_hedge_wn": hedge_wn}
    cfg = LawConfig(adaptation="ls", adapt=False, ls_actuators=True, u_lower=-LIMIT_RAD, u_upper=LIMIT_RAD,
                    **gains)
    c11, c22 = np.asarray(cfg.c11), np.asarray(cfg.c22)
    x = plant.reset() + np.array([0.2, -0.05, 0.1, 0.01, 0.01, 0.0, 0.0])   # rates and angles off: V(0) > 0
    xi = initial_state(truth.wu, 1.0, ls_p0=cfg.ls_p0)
    xi[3:5], xi[5:19] = truth.w1, truth.w2
    xi[LS_T] = HEDGE_RAMP_S             # the law's clock past the hedge's ramp (frozen, it stays there)
    rows = []

    def on_step(x, xi, lo):
        z2 = lo.omega_t - xi[LS_CHI2:LS_CHI2 + 3]
        rows.append((0.5 * (lo.s @ lo.s + z2 @ z2), -c11 @ lo.s ** 2 - c22 @ z2 ** 2,
                     np.max(np.abs(lo.u) / LIMIT_RAD)))
    rk4_flight(plant, m, out, k, cfg, x, xi, on_step, held=lambda u: np.clip(u, -LIMIT_RAD, LIMIT_RAD))
    V, own, over = np.array(rows).T
    dissipated = np.concatenate([[0.0], np.cumsum(0.5 * (own[1:] + own[:-1]) * 1e-3)])
    return V, dissipated, over


def test_the_hedged_laws_lyapunov_function_falls_by_its_dissipation_while_the_surfaces_are_held(f16_sets):
    """V_dot = -s' C11 s - z2' C22 z2 whatever the limits take of the demand: the hedge's chi2
    carries what the held deflections miss, chi1 what that made of the outputs, and the law tracks
    the errors less them. Without the hedge (chi = 0, so V is the plain law's) the same limits break
    the balance: the check can tell."""
    V, dissipated, over = _balance(f16_sets, 3.0)
    assert over.max() <= 1.0 + 1e-12 and np.mean(over > 1.0 - 1e-9) > 0.2     # held at a limit a fifth of the time
    scale = -dissipated[-1]
    assert np.abs(V - V[0] - dissipated).max() < 1e-3 * scale   # (measured: 6e-5)
    assert np.diff(V).max() < 1e-9 * V[0]                       # never rises
    V0, dissipated0, over0 = _balance(f16_sets, 0.0)
    assert over0.max() > 3.0                                  # unhedged, the command runs past the limits
    assert np.abs(V0 - V0[0] - dissipated0).max() > 0.05 * -dissipated0[-1]


@pytest.mark.parametrize("hedged", [True, False])
def test_the_hedge_flies_sea_level_moderate_turbulence_the_unhedged_law_loses(tmp_path, hedged, f16_low_level):
    """paper-fig3 at FC2 (sea level) at 100 Hz from 10 %, moderate turbulence of the ground (the
    turbulence FC2 met before its air was raised), seed 16: the
    unhedged law asks the 21.5 deg aileron for -48 then +78 deg, the rate-limited surface falls
    behind and the roll oscillation grows until B is singular (2.3 s); hedged it flies the 10 s
    (roll e_max 0.76 deg measured with the aileron's rate limit hedged, the rule's; 4.6 with the
    travel alone)."""
    import jsbadapt
    options = {}
    if not hedged:
        (tmp_path / "law.toml").write_text("ls_hedge_wn = 0.0\n")
        options["law"] = str(tmp_path / "law.toml")
    f = jsbadapt.fly(aircraft=f16_low_level, maneuver="paper-fig3", fc="FC2", rate=100.0, turbulence="moderate",
                     turbulence_seed=16, plots=False, **options)
    assert f.diverged != hedged
    if hedged:
        assert max(f.summary["e_max_deg"]) < 6.0


def test_the_ailerons_rate_hedge_stops_the_rate_limited_roll_oscillation(tmp_path, f16_low_level):
    """paper-fig3 at FC2 at 100 Hz from 10 %, moderate turbulence of the ground, seed
    16, 5 s: hedging the travel
    alone, the roll loop asks the aileron for more than its 80 deg/s, the surface moves as a
    triangle behind the command and roll swings by 1.9 deg (without the state estimator; with it
    1.4 and 0.80); with the aileron's rate limit counted
    (the rule's ``ls_hedge_rate``, the default) 0.79 deg (measured; with the sideslip knee kept,
    ``s_knee_noise_sigmas = 0``, whose high gain read the turbulence's fast sideslip, 4.6 and 0.76)."""
    import jsbadapt
    case = dict(aircraft=f16_low_level, maneuver="paper-fig3", fc="FC2", rate=100.0, turbulence="moderate",
                turbulence_seed=16, duration=5.0, plots=False)
    # measured without the state estimator, which takes the ground's turbulence's fast part as noise
    (tmp_path / "law.toml").write_text("ls_hedge_rate = false\nls_observer_k_min = 0.0\n")
    (tmp_path / "rule.toml").write_text("ls_observer_k_min = 0.0\n")
    travel_only = jsbadapt.fly(law=str(tmp_path / "law.toml"), **case).summary["e_max_deg"][0]
    default = jsbadapt.fly(law=str(tmp_path / "rule.toml"), **case).summary["e_max_deg"][0]
    assert default < 1.0 and travel_only > 1.5, (default, travel_only)


def test_the_rate_hedge_is_named_for_all_surfaces_or_each():
    from jsbadapt.errors import InputError
    cfg = LawConfig(adaptation="ls", ls_hedge_rate=(True, False, True))
    np.testing.assert_array_equal(cfg.gains[0]["hedge_rate"], [1.0, 0.0, 1.0])
    np.testing.assert_array_equal(LawConfig(adaptation="ls", ls_hedge_rate=True).gains[0]["hedge_rate"], [1.0] * 3)
    with pytest.raises(InputError, match="ls_hedge_rate: true or false, or one a surface"):
        LawConfig(adaptation="ls", ls_hedge_rate=(True, False))
