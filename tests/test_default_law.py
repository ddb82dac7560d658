"""The law `jsbadapt fly` flies on JSBSim: the least-squares law with the control-power gain rule,
the identifier's residual cancelled in the rate loop and the state predicted over the sensor's
delay. Its input-to-state balance on the design model, and short disturbed JSBSim flights."""

import json

import numpy as np
import pytest

from jsbadapt import command, maneuvers, model
from jsbadapt.law import GEARING, LawConfig, _residual, initial_state, law, modular_gains
from jsbadapt.outputs import output_set
from jsbadapt.surrogate import SurrogatePlant


def test_the_rule_holds_each_channels_gearing_and_the_sample_rate_cap(f16_sets):
    """c22 (c11 + K0) / b is the gearing in every channel, c11 : K0 = 1 : 4, and at 50 Hz no pole
    beyond 0.15 x the rate (the F-16's roll and pitch capped, its sideslip not)."""
    b = np.abs(f16_sets["FC1"].wu[[0, 3, 6]])
    g = modular_gains(100.0, control_power=b)
    c11, K0, c22 = (np.asarray(g[n]) for n in ("c11", "K0", "c22"))
    np.testing.assert_allclose(c22 * (c11 + K0) / b, GEARING, rtol=1e-12)
    np.testing.assert_allclose(K0, 4 * c11, rtol=1e-12)
    slow = np.asarray(modular_gains(50.0, control_power=b)["c22"])
    np.testing.assert_allclose(slow, np.minimum(c22, 7.5), rtol=1e-12)
    assert slow[2] == c22[2] and slow[0] < c22[0]


def test_the_controller_with_the_residual_cancelled_is_input_to_state_stable(f16_sets):
    """With the identifier's residual d_hat subtracted from the rate loop's demand, the
    controller's Uc = (s's + w1t' L1 w1t + omega_t' omega_t) / 2 has
    Uc_dot = -s' C11 s - omega_t' C22 omega_t + omega_t' (d - d_hat), d = psi1 w2t + Psi_u(x, u) wut:
    the parameter error and the residual estimate enter as one bounded input. Integrated by RK4
    on the design model, Uc follows that balance; leaving d_hat out breaks it (so the check can tell)."""
    m = maneuvers.load("paper-fig3").with_duration(1.5)
    truth = f16_sets[m.fc]
    plant = SurrogatePlant(truth, design=True)
    k, out = truth.known, output_set(m.outputs)
    cfg = LawConfig(adaptation="ls", ls_residual=1.0, **modular_gains(1000.0, control_power=f16_sets["FC1"].wu[[0, 3, 6]]))
    c11, c22 = np.asarray(cfg.c11), np.asarray(cfg.c22)
    x = plant.reset()
    xi = initial_state(f16_sets["FC1"].wu, 0.1, ls_p0=cfg.ls_p0)
    z = command.at_rest(out.y(x))
    starts, targets = m.schedule(out.trim_y(k))
    a = m.command_coefficients
    h, rows = 1e-3, []
    for n in range(1500):
        ystar = targets[np.searchsorted(starts, n * h + 0.5 * h, side="right") - 1]

        def f(x, xi, z):
            lo = law(x, xi, z, out, k, cfg)
            return (plant.xdot(x, lo.u), lo.xi_dot, command.derivative(z, ystar, a)), lo
        k1, lo = f(x, xi, z)
        w1t = truth.w1 - xi[3:5]
        d = model.psi1(x, k) @ (truth.w2 - xi[5:19]) + model.Psi_u(x, lo.u, k) @ (truth.wu - xi[19:26])
        dh = np.array(_residual(x, xi, cfg.gains[0]))
        rows.append((0.5 * (lo.s @ lo.s + cfg.L1 @ w1t ** 2 + lo.omega_t @ lo.omega_t),
                     -c11 @ lo.s ** 2 - c22 @ lo.omega_t ** 2, lo.omega_t @ d, lo.omega_t @ dh))
        k2 = f(*(s + 0.5 * h * q for s, q in zip((x, xi, z), k1)))[0]
        k3 = f(*(s + 0.5 * h * q for s, q in zip((x, xi, z), k2)))[0]
        k4 = f(*(s + h * q for s, q in zip((x, xi, z), k3)))[0]
        x, xi, z = (s + h / 6 * (q1 + 2 * q2 + 2 * q3 + q4) for s, q1, q2, q3, q4 in zip((x, xi, z), k1, k2, k3, k4))
    Uc, own, dterm, dhterm = np.array(rows).T

    def integral(rate):
        return np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * h)])
    scale = np.abs(own).sum() * h
    assert np.abs(dhterm).sum() * h > 0.05 * scale             # the residual term is not negligible
    assert np.abs(Uc - Uc[0] - integral(own + dterm - dhterm)).max() < 2e-3 * scale
    assert np.abs(Uc - Uc[0] - integral(own + dterm)).max() > 0.05 * scale


@pytest.mark.parametrize("adaptation,diverges", [("ls", False), ("lyapunov", True)])
def test_a_30_fps_crosswind_at_100_hz_from_ten_percent(cli, tmp_path, adaptation, diverges):
    """The 1.8 deg sideslip step of a 30 ft/s crosswind: the paper's law asks for hundreds of
    degrees of rudder and departs; fly's default law flies it."""
    rc, out, err = cli("fly", "--maneuver", "f16-fig1", "--rate", "100", "--duration", "3", "--wind", "0,-30,0",
                       "--adaptation", adaptation, "--initial-wu-fraction", "0.1", "--out", tmp_path, "--no-plots")
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["diverged"] == diverges and rc == (1 if diverges else 0), (s["diverged_at_s"], s["reason"])


def test_noise_and_delay_the_predictor_spans_the_sensors_delay_and_the_law_flies(cli, tmp_path):
    """0.1 deg/s and 0.05 deg of noise with 10 ms of delay at 100 Hz, paper-fig3 from 10 %."""
    from jsbadapt.case import Case, law_for, prepare
    case = Case(maneuver="paper-fig3", rate_hz=100.0, law=law_for("f16", False, {"adaptation": "ls"}, rate_hz=100.0),
                sensor_noise_deg=(0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05), sensor_delay_s=0.01)
    assert prepare(case).law.predict_s == 0.01
    rc, out, err = cli("fly", "--maneuver", "paper-fig3", "--rate", "100", "--duration", "3",
                       "--sensor-noise", "0.1,0.1,0.1,0.05,0.05,0.05,0.05", "--sensor-delay", "0.01",
                       "--out", tmp_path, "--no-plots")
    s = json.loads((tmp_path / "summary.json").read_text())
    assert rc == 0 and not s["diverged"] and max(s["e_max_deg"]) < 0.5, (s["e_max_deg"], err)


@pytest.mark.parametrize("plant,command_filter,law", [("jsbsim", False, "ls"), ("surrogate", False, "lyapunov"),
                                                      ("jsbsim", True, "lyapunov")])
def test_a_case_that_names_no_law_flies_the_same_one_from_every_door(cli, tmp_path, plant, command_filter, law):
    """The Python API (a Case without a law), a campaign's case and `jsbadapt fly` resolve the law
    alike: the least-squares law on JSBSim, the paper's on the surrogate and with the command filter."""
    from jsbadapt.campaign import make_case
    from jsbadapt.case import Case, prepare
    api = prepare(Case(plant=plant, maneuver="f16-fig1", rate_hz=1000.0, command_filter=command_filter)).law
    campaign = make_case({"plant": plant, "maneuver": "f16-fig1", "rate_hz": 1000.0,
                          "command_filter": command_filter}).law
    argv = ["fly", "--plant", plant, "--maneuver", "f16-fig1", "--rate", "1000", "--duration", "0.05",
            "--out", tmp_path, "--no-plots"] + (["--command-filter"] if command_filter else [])
    rc, out, err = cli(*argv)
    flown = json.loads((tmp_path / "summary.json").read_text())
    assert rc == 0, err
    assert api.adaptation == campaign.adaptation == flown["adaptation"] == law
    np.testing.assert_array_equal(np.asarray(api.c22), np.asarray(campaign.c22))
