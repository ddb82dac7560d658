"""The least-squares (modular) adaptation: its identifier's Lyapunov function, the controller's
input-to-state balance on the design model, and what it learns on the JSBSim F-16."""

import json
import math

import numpy as np
import pytest

from jsbadapt import command, maneuvers, model
from jsbadapt.law import (LS_P_OFF, LS_SIZES, LS_THETA, EXCITATION_HZ, LawConfig, identification_input,
                          initial_state, law, modular_gains)
from jsbadapt.outputs import output_set
from jsbadapt.loop import RunOptions, simulate
from jsbadapt.surrogate import SurrogatePlant


def _power(f16_sets):
    """The F-16's roll, pitch and yaw control power at FC1 (|l_delta_a|, |m_delta_e|, |n_delta_r|)."""
    return f16_sets["FC1"].wu[[0, 3, 6]]


def _identifier_V(xi, w_true):
    """sum over the axes of theta_t' P^-1 theta_t, theta_t = theta - theta_hat (the identifier's
    Lyapunov function); w_true (23,) as xi[3:26]."""
    V, off = 0.0, 0
    for n, po in zip(LS_SIZES, LS_P_OFF):
        idx = LS_THETA[off:off + n]
        tt = w_true[idx - 3] - xi[idx]
        V += tt @ np.linalg.solve(xi[po:po + n * n].reshape(n, n), tt)
        off += n
    return V


@pytest.mark.parametrize("identification", [False, True])
def test_the_identifiers_lyapunov_function_never_rises_on_the_design_model(f16, f16_sets, identification):
    """On Eq. 28 itself (no plant-only terms) the filtered regression is exact, so
    V = sum theta_t' P^-1 theta_t has V_dot = -eps^2 / m2 <= 0: integrated by RK4 with plant, law and
    command generator, V may not rise, and the identifier learns the truth; with the rule's
    identification input (its high-pass is linear too, so the regression stays exact) as without."""
    m = maneuvers.load("paper-fig1").with_duration(2.0)
    truth = f16_sets[m.fc]
    plant = SurrogatePlant(truth, design=True)
    k, out = truth.known, output_set(m.outputs)
    rule = identification_input(1000.0, f16.rate_limits().min(axis=0)) if identification else {}
    assert bool(rule) == identification
    cfg = LawConfig(adaptation="ls", **modular_gains(1000.0, control_power=_power(f16_sets)), **rule)
    x = plant.reset()
    xi = initial_state(f16_sets["FC1"].wu, 0.1, ls_p0=cfg.ls_p0)
    z = command.at_rest(out.y(x))
    starts, targets = m.schedule(out.trim_y(k))
    a = m.command_coefficients
    h, V = 1e-3, [_identifier_V(xi, truth.w)]
    for n in range(3000):
        ystar = targets[np.searchsorted(starts, n * h + 0.5 * h, side="right") - 1]

        def f(x, xi, z):
            lo = law(x, xi, z, out, k, cfg)
            return plant.xdot(x, lo.u), lo.xi_dot, command.derivative(z, ystar, a)
        k1 = f(x, xi, z)
        k2 = f(*(s + 0.5 * h * d for s, d in zip((x, xi, z), k1)))
        k3 = f(*(s + 0.5 * h * d for s, d in zip((x, xi, z), k2)))
        k4 = f(*(s + h * d for s, d in zip((x, xi, z), k3)))
        x, xi, z = (s + h / 6 * (d1 + 2 * d2 + 2 * d3 + d4) for s, d1, d2, d3, d4 in zip((x, xi, z), k1, k2, k3, k4))
        V.append(_identifier_V(xi, truth.w))
    V = np.array(V)
    assert np.all(np.diff(V) <= 1e-9 * V[0]), np.diff(V).max() / V[0]
    assert V[-1] < V[0]
    # it learns: the five control derivatives the maneuver excites from 90 % off to under 20 % in
    # 2 s (measured 3-16 %: the prior P0 still weighs; l_alpha_delta_a and n_alpha_delta_a need
    # aileron at a changed alpha, which the roll only starts to give)
    main = [0, 2, 3, 4, 6]
    rel = np.abs(xi[19:26][main] - truth.wu[main]) / np.abs(truth.wu[main])
    assert rel.max() < 0.2, rel


def test_the_controller_is_input_to_state_stable_in_the_parameter_error(f16_sets):
    """With the estimates moved by the identifier instead of Eq. 25, the paper's controller has
    Uc = (s's + w1t' L1 w1t + omega_t' omega_t) / 2 with
    Uc_dot = -c11 s's - c22 omega_t' omega_t + omega_t' d,  d = psi1 w2t + Psi_u(x, u) wut:
    the parameter error enters as an input, and with d = 0 Uc cannot rise (ISS). The test checks
    that balance along a flight on the design model: a sign or term wrong breaks it."""
    m = maneuvers.load("paper-fig3").with_duration(4.0)
    truth = f16_sets[m.fc]
    cfg = LawConfig(adaptation="ls", **modular_gains(1000.0, control_power=_power(f16_sets)))
    r = simulate(SurrogatePlant(truth, design=True), m,
                 RunOptions(xi0=initial_state(f16_sets["FC1"].wu, 0.1, ls_p0=cfg.ls_p0), law=cfg))
    assert not r.diverged, r.reason
    k = truth.known
    w1t = truth.w[0:2] - r.xi[:, 3:5]
    Uc = 0.5 * (np.sum(r.s ** 2, 1) + np.sum(cfg.L1 * w1t ** 2, 1) + np.sum(r.omega_t ** 2, 1))
    d = np.array([model.psi1(x, k) @ (truth.w2 - xi[5:19]) + model.Psi_u(x, u, k) @ (truth.wu - xi[19:26])
                  for x, u, xi in zip(r.x, r.u, r.xi)])
    c11, c22 = np.asarray(cfg.c11), np.asarray(cfg.c22)      # by channel
    rate = -np.sum(c11 * r.s ** 2, 1) - np.sum(c22 * r.omega_t ** 2, 1) + np.sum(r.omega_t * d, 1)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(r.t))])
    scale = np.abs(rate).sum() * (r.t[1] - r.t[0])
    assert np.abs(Uc - Uc[0] - integral).max() < 2e-3 * scale
    # the input matters: without it the balance fails (so the check can tell)
    no_input = -np.sum(c11 * r.s ** 2, 1) - np.sum(c22 * r.omega_t ** 2, 1)
    integral0 = np.concatenate([[0.0], np.cumsum(0.5 * (no_input[1:] + no_input[:-1]) * np.diff(r.t))])
    assert np.abs(Uc - Uc[0] - integral0).max() > 0.1 * scale


@pytest.mark.parametrize("rate", ["1000", "100"])
def test_learns_the_f16_from_the_papers_ten_percent(cli, tmp_path, f16_sets, rate):
    rc, out, err = cli("fly", "--maneuver", "f16-fig1", "--rate", rate, "--duration", "4",
                       "--out", tmp_path, "--no-plots")            # the least-squares law: fly's default
    assert rc == 0, err
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["adaptation"] == "ls" and s["initial_wu_fraction"] == 0.1 and "least-squares" in out
    assert s["identification_input"]["hz"] == [9.0] * 3 and s["identification_input"]["s"] == 3.0
    rows = (tmp_path / "timeseries.csv").read_text().splitlines()
    head = rows[0].split(",")
    at3 = next(r.split(",") for r in rows[1:] if float(r.split(",")[0]) >= 3.0 - 1e-9)
    truth = f16_sets["FC1"]
    l_da = float(at3[head.index("l_delta_a_hat")])
    assert abs(l_da - truth.value("l_delta_a")) < 0.2 * abs(truth.value("l_delta_a"))   # from 10 %


def test_the_identification_input_is_added_to_the_command(f16):
    """At the second sample the two runs share state and estimates, so their commands differ by
    exactly the identification input a_i sin(2 pi f_i t) sin^2(pi t / T) (the rudder's cos)."""
    from jsbadapt.case import Case, law_for
    from jsbadapt.runner import fly
    runs = []
    for amp in (0.0, 1.0):
        law_ = law_for("f16", False, {"adaptation": "ls", "excitation_deg": amp, "excitation_s": 2.0}, rate_hz=100.0)
        runs.append(fly(Case(maneuver="f16-fig1", rate_hz=100.0, duration_s=0.1, law=law_))[0])
    t = 0.01
    wave = np.sin(2 * np.pi * np.array(EXCITATION_HZ) * t)
    wave[1] = math.cos(2 * math.pi * EXCITATION_HZ[1] * t)          # the rudder's: a cosine
    expect = np.radians(1.0) * wave * math.sin(math.pi * t / 2.0) ** 2
    np.testing.assert_allclose(runs[1].u[1] - runs[0].u[1], expect, rtol=1e-9, atol=1e-15)
    np.testing.assert_array_equal(runs[1].u[0], runs[0].u[0])


@pytest.mark.parametrize("argv", [("--adaptation", "ls", "--command-filter"), ("--adaptation", "kalman")])
def test_bad_adaptation_options(cli, tmp_path, argv):
    rc, out, err = cli("fly", *argv, "--out", tmp_path)
    assert rc == 2 and err.count("\n") == 1, err


@pytest.mark.parametrize("line", ["excitation_deg = 1.0", "identification_input = true"])
def test_excitation_without_least_squares_is_bad_input(cli, tmp_path, line):
    law_file = tmp_path / "law.toml"
    law_file.write_text("adaptation = \"lyapunov\"\n" + line + "\n")
    rc, out, err = cli("fly", "--law", law_file, "--out", tmp_path / "r")
    assert rc == 2 and "least-squares" in err and err.count("\n") == 1, err


def test_per_channel_gains_are_the_papers_when_equal_and_act_by_channel(f16_sets):
    """c11 and c22 as three equal values fly the paper's law to the bit; a lower c11 in one
    channel changes that channel's response."""
    m = maneuvers.load("paper-fig3").with_duration(1.0)
    truth = f16_sets[m.fc]
    xi0 = initial_state(f16_sets["FC1"].wu, 0.1)
    runs = [simulate(SurrogatePlant(truth), m, RunOptions(xi0=xi0, law=cfg))
            for cfg in (LawConfig(), LawConfig(c11=[12.726] * 3, c22=[5.0] * 3), LawConfig(c11=[12.726, 12.726, 2.0]))]
    np.testing.assert_array_equal(runs[0].u, runs[1].u)
    assert np.abs(runs[2].u - runs[0].u).max() > 1e-6
    with pytest.raises(Exception, match="one c11"):
        LawConfig(c11=[1.0, 2.0, 3.0], command_filter=True)


def test_the_predictor_is_one_euler_step_of_the_design_model_at_the_estimates(f16_sets, rng):
    from jsbadapt.law import LS_UA, _predicted
    ps = f16_sets["FC1"]
    cfg = LawConfig(adaptation="ls", predict_s=0.016)
    x = model.trim_state(ps) + rng.normal(0, 0.05, 7)
    xi = initial_state(ps.wu, 0.3, ls_p0=cfg.ls_p0)
    xi[3:26] += rng.normal(0, 0.5, 23)
    xi[LS_UA:LS_UA + 3] = rng.normal(0, 0.05, 3)
    est = ps.__class__(**{**ps.__dict__, "w1": xi[3:5], "w2": xi[5:19], "wu": xi[19:26], "plant_only": np.zeros(3)})
    expect = x + 0.016 * model.xdot(x, xi[LS_UA:LS_UA + 3], est, ps.known)
    np.testing.assert_allclose(_predicted(x, xi, ps.known, cfg.gains[0], model.trig_t(x, ps.known)), expect, rtol=1e-12)
    with pytest.raises(Exception, match="least-squares"):
        LawConfig(predict_s=0.01)


def test_the_high_pass_lets_the_law_fly_from_the_identified_estimates(f16_sets):
    """f16-fig1 on JSBSim at 100 Hz from the identified estimates, under the high gains the
    identifier first flew with (c11 5, K0 20, c22 15, kappa 0.02 s, no residual compensation, no
    identification input, no hedge, no sideslip damping given back): without the
    identifier's high-pass its pitch estimates fall (m_delta_e from -16 to -1.2 per rad near 6 s,
    fitting what Eq. 28 does not model) and the run diverged while Remark 1's projection stopped only
    wuh's updates; with the identifier's own projection it flies, but outside the paper's e_m (alpha
    e_max 0.134 deg against 0.11); with the high-pass the run flies within it (0.048 deg)."""
    from jsbadapt.params import W1_NAMES, W2_NAMES, WU_NAMES
    from jsbadapt.case import Case, law_for
    from jsbadapt.runner import fly
    truth = f16_sets["FC1"]
    est = dict(zip(W1_NAMES + W2_NAMES + WU_NAMES, map(float, truth.w)))
    runs = {}
    for mu in (1.0, 0.0):
        law_ = law_for("f16", False, {"adaptation": "ls", "ls_highpass": mu, "c11": 5.0, "K0": 20.0, "c22": 15.0,
                                      "ls_residual": 0.0, "ls_output_residual": 0.0, "ls_kappa": 0.02,
                                      "ls_filter": 10.0, "identification_input": False, "ls_hedge_wn": 0.0,
                                      "ls_keep_damping": False},
                        rate_hz=100.0)
        runs[mu] = fly(Case(maneuver="f16-fig1", rate_hz=100.0, law=law_, initial_estimates=est))[1]
    paper = runs[1.0]["reference"]["e_max_deg"]
    within = {mu: not r["diverged"] and all(e <= p for e, p in zip(r["e_max_deg"], paper)) for mu, r in runs.items()}
    assert within == {1.0: True, 0.0: False}, {mu: r["e_max_deg"] for mu, r in runs.items()}


def test_gains_designed_for_the_sensor_noise_keep_its_commands_within_half_a_samples_travel():
    """0.05 deg of angle noise on JSBSim at 100 Hz: the gains modular_gains designs for that noise
    keep each channel's noise-driven command within half a sample's actuator travel, and fly."""
    from jsbadapt import params
    from jsbadapt.aircraft import load_aircraft
    from jsbadapt.case import Case, law_for
    from jsbadapt.runner import fly
    noise = (0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05)
    law_ = law_for("f16", False, {"adaptation": "ls", "design_noise_deg": 0.05}, rate_hz=100.0)
    ac = load_aircraft("f16")
    R = ac.rate_limits()[1][[0, 2, 1]]
    b = np.abs(params.load(ac.params_path("FC1")).wu[[0, 3, 6]])
    per_sample = (np.asarray(law_.c11) + law_.K0) * law_.c22 * math.radians(0.05) / b
    np.testing.assert_allclose(per_sample, 0.5 * R / 100.0, rtol=1e-9)
    flown = fly(Case(maneuver="paper-fig3", rate_hz=100.0, law=law_, sensor_noise_deg=noise))[1]
    assert not flown["diverged"] and max(flown["e_max_deg"]) < 0.5, flown


def test_design_noise_is_the_least_squares_laws(cli, tmp_path):
    rc, out, err = cli("fly", "--adaptation", "lyapunov", "--design-noise", "0.05", "--out", tmp_path)
    assert rc == 2 and "least-squares" in err and err.count("\n") == 1, err
    rc, out, err = cli("fly", "--adaptation", "ls", "--design-noise", "-1", "--out", tmp_path)
    assert rc == 2 and err.count("\n") == 1, err
