"""The law `jsbadapt fly` flies on JSBSim: the least-squares law with the control-power gain rule,
the identifier's residual cancelled in the rate loop and the state predicted over the sensor's
delay. Its input-to-state balance on the design model, and short disturbed JSBSim flights."""

import json
import math

import numpy as np
import pytest

from design_flight import rk4_flight
from jsbadapt import maneuvers, model
from jsbadapt.errors import InputError
from jsbadapt.law import (GEARING, KEEP_DAMPING_SHARE, SIDESLIP_GEARING, SIDESLIP_KNEE_DEG, SIDESLIP_RATE_LOOP,
                          LawConfig, _output_residual, _residual, _sigma, initial_state, modular_gains)
from jsbadapt.outputs import Phi_of, output_set
from jsbadapt.surrogate import SurrogatePlant


def test_the_rule_holds_each_channels_gearing_and_the_sample_rate_cap(f16_sets):
    """Beyond the knee c22 (c11_large + K0) / b is the gearing in every channel, c11_large : K0 = 1 : 4;
    sideslip's rate loop at min(15, sqrt(SIDESLIP_GEARING b)) rad/s with c11 = c22 below its knee (the
    rudder geared there at c22^2 / b), roll and pitch linear; at 50 Hz no pole beyond 0.15 x the rate."""
    b = np.abs(f16_sets["FC1"].wu[[0, 3, 6]])
    g = modular_gains(100.0, control_power=b)
    c11, large, K0, c22 = (np.asarray(g[n]) for n in ("c11", "c11_large", "K0", "c22"))
    np.testing.assert_allclose(c22 * (large + K0) / b, GEARING, rtol=1e-12)
    np.testing.assert_allclose(K0, 4 * large, rtol=1e-12)
    np.testing.assert_array_equal(c11[:2], large[:2])
    assert g["s_knee_deg"] == [0.0, 0.0, SIDESLIP_KNEE_DEG]
    for rudder in (0.5, 1.2, b[2], 5.0, 10.0):       # the F-16's 3.02 among weaker and stronger ones
        w = modular_gains(100.0, control_power=[b[0], b[1], rudder])
        rate, small = w["c22"][2], w["c11"][2]
        assert small == rate == pytest.approx(min(SIDESLIP_RATE_LOOP, math.sqrt(SIDESLIP_GEARING * rudder)), rel=1e-12)
        assert rate * rate / rudder <= SIDESLIP_GEARING * (1 + 1e-12)
        assert rate * (w["c11_large"][2] + w["K0"][2]) / rudder == pytest.approx(GEARING, rel=1e-12)
    slow = modular_gains(50.0, control_power=b)
    np.testing.assert_allclose(slow["c22"], [7.5, 7.5, 7.5], rtol=1e-12)
    assert max(slow["c11"]) == 7.5 and max(np.add(slow["c11_large"], slow["K0"])) <= 7.5


def test_a_channel_without_control_power_is_bad_input_not_nan_gains():
    with pytest.raises(InputError, match="nonzero control power"):
        modular_gains(100.0, control_power=[20.4, 15.7, 0.0])


def test_the_knee_gives_the_paper_gain_below_and_the_large_one_beyond():
    """sigma(s) = c11 s for no knee; with one its slope is c11 at s = 0 and tends to c11_large far
    beyond, it stays between the two linear laws, and s sigma(s) >= c11_large s^2 (the ISS margin)."""
    assert _sigma(0.3, 12.0, 1.0, 0.0) == (12.0 * 0.3, 12.0)
    knee = np.radians(0.1)
    assert _sigma(0.0, 15.0, 0.3, knee)[1] == 15.0
    assert abs(_sigma(100 * knee, 15.0, 0.3, knee)[1] - 0.3) < 1e-12
    for s in np.linspace(-20 * knee, 20 * knee, 81):
        f, slope = _sigma(s, 15.0, 0.3, knee)
        assert 0.3 * s * s - 1e-15 <= s * f <= 15.0 * s * s + 1e-15 and 0.3 <= slope <= 15.0
        h = 1e-7 * knee        # the slope is the derivative the backstepping's omega_d_dot uses
        assert abs((_sigma(s + h, 15.0, 0.3, knee)[0] - _sigma(s - h, 15.0, 0.3, knee)[0]) / (2 * h) - slope) < 1e-5


def test_the_controller_with_the_residual_cancelled_is_input_to_state_stable(f16_sets):
    """With the identifier's residual d_hat subtracted from the rate loop's demand, z_alpha
    from the identifier (y_beta Eq. 21's) and the output equations' residual estimates a_hat
    (alpha's) and b_hat (sideslip's) cancelled in the virtual control, the controller's
    Uc = (s's + L1_y y_beta_t^2 + omega_t' omega_t) / 2 has
    Uc_dot = -s' sigma(s) - g_b s_beta^2 - omega_t' C22 omega_t + omega_t' (d - d_hat) + z_alpha_t (Phi_a' s + psi1d_a' omega_t)
             - a_hat (s_alpha + psi1d_a' omega_t / dalpha) + a_hat_dot omega_t' B^-1 e_alpha
             - b_hat (s_beta + psi1d_b' omega_t / beta) + b_hat_dot omega_t' B^-1 e_beta,
    d = psi1 w2t + Psi_u(x, u) wut (sigma: the output loop's feedback, nonlinear in sideslip beyond
    its knee, s sigma(s) >= c11_large s^2; g_b = max(0, -y_beta_hat), the sideslip's damping given
    back, ``ls_keep_damping``, within its bound (here 10.5 /s, held at 2.6); Phi_a, psi1d_a: z_alpha's columns of Phi and psi1d;
    psi1d_a / dalpha, psi1d_b / beta: how the residuals enter omega_d's derivative, a_hat_dot and
    b_hat_dot the part of it the law takes as zero): the parameter errors and the residual estimates
    enter as bounded inputs (a_hat and b_hat are bounded by construction). Integrated by RK4 on the
    design model, Uc follows that balance; leaving d_hat, z_alpha's, a_hat's or b_hat's input, or
    the damping given back, out breaks it (so the check can tell; the damping, which holds the
    sideslip small, by less)."""
    m = maneuvers.load("paper-fig1").with_duration(1.5)
    truth = f16_sets[m.fc]
    plant = SurrogatePlant(truth, design=True)
    k, out = truth.known, output_set(m.outputs)
    # the sideslip knee at 0.0005 deg: the design model's 1.5 s of paper-fig1 runs past it
    # and the output residuals unbounded: on the design model they are z_alpha's and y_beta's errors
    # times dalpha and beta, small
    gains = {**modular_gains(1000.0, control_power=f16_sets["FC1"].wu[[0, 3, 6]]), "s_knee_deg": [0.0, 0.0, 0.0005],
             "ls_output_residual_max_deg_s": np.inf}
    cfg = LawConfig(adaptation="ls", ls_residual=1.0, ls_w1=True, ls_output_residual=(1.0, 1.0), **gains)
    g = cfg.gains[0]
    assert g["keep_damping"]                # the rule's
    c22 = np.asarray(cfg.c22)

    def s_sigma(s):
        return sum(si * _sigma(si, g["c11"][i], g["c11_large"][i], g["s_knee"][i])[0] for i, si in enumerate(s))
    x = plant.reset()
    xi = initial_state(f16_sets["FC1"].wu, 0.1, ls_p0=cfg.ls_p0)
    xi[4] = truth.w1[1] - 10.0      # y_beta_hat 10 /s off: beta's equation then has a residual to cancel
    h, rows = 1e-3, []

    def on_step(x, xi, lo):
        w1t = truth.w1 - xi[3:5]
        d = model.psi1(x, k) @ (truth.w2 - xi[5:19]) + model.Psi_u(x, lo.u, k) @ (truth.wu - xi[19:26])
        dh = np.array(_residual(x, xi, cfg.gains[0]))
        za = w1t[0] * (Phi_of(out.id, x, k)[:, 0] @ lo.s + lo.psi1d[:, 0] @ lo.omega_t)
        ah, bh = _output_residual(x, xi, k, cfg.gains[0])
        dalpha = x[3] - k.alpha0
        aterm = -ah * (lo.s[1] + (lo.psi1d[:, 0] @ lo.omega_t / dalpha if dalpha else 0.0))
        bterm = -bh * (lo.s[2] + (lo.psi1d[:, 1] @ lo.omega_t / x[4] if x[4] else 0.0))
        Binv = np.linalg.inv(out.B(x, k))
        kept = -min(max(0.0, -xi[4]), KEEP_DAMPING_SHARE * c22[2]) * lo.s[2] ** 2
        rows.append((0.5 * (lo.s @ lo.s + cfg.L1[1] * w1t[1] ** 2 + lo.omega_t @ lo.omega_t),
                     -s_sigma(lo.s) - c22 @ lo.omega_t ** 2, lo.s[2], lo.omega_t @ d + za, lo.omega_t @ dh, za,
                     ah, aterm, lo.omega_t @ Binv[:, 1], bh, bterm, lo.omega_t @ Binv[:, 2], kept))
    rk4_flight(plant, m, out, k, cfg, x, xi, on_step, steps=1500, h=h)
    Uc, own, s_beta, dterm, dhterm, zaterm, ah, aterm, ainv, bh, bterm, binv, kept = np.array(rows).T
    assert np.abs(s_beta).max() > 2 * g["s_knee"][2]          # sideslip's loop runs past its knee
    aterm = aterm + np.gradient(ah, h) * ainv
    bterm = bterm + np.gradient(bh, h) * binv

    def integral(rate):
        return np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * h)])
    scale = np.abs(own).sum() * h
    assert np.abs(dhterm).sum() * h > 0.05 * scale             # the residual term is not negligible
    balance = np.abs(Uc - Uc[0] - integral(own + kept + dterm - dhterm + aterm + bterm)).max()
    assert balance < 2e-3 * scale
    assert np.abs(Uc - Uc[0] - integral(own + kept + dterm + aterm + bterm)).max() > 0.05 * scale
    assert np.abs(Uc - Uc[0] - integral(own + kept + dterm - dhterm + bterm)).max() > 0.05 * scale   # a_hat's
    assert np.abs(Uc - Uc[0] - integral(own + kept + dterm - zaterm - dhterm + aterm + bterm)).max() > 0.05 * scale
    assert np.abs(Uc - Uc[0] - integral(own + kept + dterm - dhterm + aterm)).max() > 5e-3 * scale   # b_hat's
    assert np.abs(Uc - Uc[0] - integral(own + dterm - dhterm + aterm + bterm)).max() > 1.5 * balance  # kept


@pytest.mark.parametrize("adaptation,diverges", [("ls", False), ("lyapunov", True)])
def test_a_30_fps_crosswind_at_100_hz_from_ten_percent(cli, tmp_path, adaptation, diverges):
    """The 1.8 deg sideslip step of a 30 ft/s crosswind: the paper's law asks for hundreds of
    degrees of rudder and departs; fly's default law flies it."""
    rc, out, err = cli("fly", "--maneuver", "f16-fig1", "--rate", "100", "--duration", "3", "--wind", "0,-30,0",
                       "--adaptation", adaptation, "--initial-wu-fraction", "0.1", "--out", tmp_path, "--no-plots")
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["diverged"] == diverges and rc == (1 if diverges else 0), (s["diverged_at_s"], s["reason"])


def test_the_model_is_known_only_from_an_estimate_of_every_parameter_the_identifier_learns():
    # knows_the_model: every w2 and wu name given (z_alpha and y_beta are not the moments'
    # identifier's); one of them missing, whichever, and the identifier has something to learn
    from jsbadapt.case import knows_the_model
    from jsbadapt.params import W1_NAMES, W2_NAMES, WU_NAMES
    learnt = dict.fromkeys(W2_NAMES + WU_NAMES, 1.0)
    assert knows_the_model(learnt) and not knows_the_model(dict.fromkeys(W1_NAMES, 1.0))
    for name in learnt:
        assert not knows_the_model({n: v for n, v in learnt.items() if n != name}), name


def test_a_known_models_identifier_starts_at_the_known_models_covariance_below_the_10_percent_starts(f16_sets):
    # law_for without the identification input (whose own P0 the start would take): initial estimates
    # of every learnt parameter start the covariances at KNOWN_MODEL_P0; all but one of them (l_p
    # missing), at LawConfig's ls_p0, the 10 % start's
    from jsbadapt.case import KNOWN_MODEL_P0, law_for
    from jsbadapt.law import LawConfig
    from jsbadapt.params import W2_NAMES, WU_NAMES
    ps = f16_sets["FC1"]
    learnt = dict(zip(W2_NAMES + WU_NAMES, map(float, np.concatenate([ps.w2, ps.wu]))))
    partial = {n: v for n, v in learnt.items() if n != "l_p"}
    values = {"adaptation": "ls", "identification_input": False}
    known, unknown = (law_for("f16", False, values, rate_hz=100.0, initial_estimates=e).ls_p0
                      for e in (learnt, partial))
    assert (known, unknown) == (KNOWN_MODEL_P0, LawConfig.ls_p0) and known < unknown


def test_a_known_model_probed_on_request_starts_at_the_identification_inputs_covariance(f16_sets):
    # identification_input named for a known model: the input's own start (IDENTIFICATION_P0, so
    # that its data can move the estimates), not the known model's
    from jsbadapt.case import law_for
    from jsbadapt.law import IDENTIFICATION_P0
    from jsbadapt.params import W2_NAMES, WU_NAMES
    ps = f16_sets["FC1"]
    learnt = dict(zip(W2_NAMES + WU_NAMES, map(float, np.concatenate([ps.w2, ps.wu]))))
    probed = law_for("f16", False, {"adaptation": "ls", "identification_input": True}, rate_hz=100.0,
                     initial_estimates=learnt)
    assert probed.ls_p0 == IDENTIFICATION_P0


def test_every_door_takes_a_known_model_as_one(f16_sets):
    """A Case without a law (the Python API's prepare) and a campaign's case resolve the
    identification input alike: off for initial estimates of every learnt parameter, on for all but
    one of them (the law-file door: the identified-model flight test below)."""
    from jsbadapt.campaign import make_case
    from jsbadapt.case import Case, prepare
    from jsbadapt.params import W2_NAMES, WU_NAMES
    ps = f16_sets["FC1"]
    learnt = dict(zip(W2_NAMES + WU_NAMES, map(float, np.concatenate([ps.w2, ps.wu]))))
    for estimates, probing in ((learnt, False), ({n: v for n, v in learnt.items() if n != "l_p"}, True)):
        api = prepare(Case(maneuver="f16-fig1", rate_hz=100.0, initial_estimates=estimates)).law
        campaign = make_case({"maneuver": "f16-fig1", "rate_hz": 100.0, "law": {"initial_estimates": estimates}}).law
        for law in (api, campaign):
            assert bool(np.any(np.asarray(law.excitation_deg) > 0)) == probing


def test_the_oracle_on_jsbsim_starts_from_the_set_identified_at_the_cases_condition(f16_sets):
    """``oracle`` on JSBSim: every estimate at the Eq. 28 set of the case's condition (paper-fig3's
    FC2, not the reference FC1 the 10 % start scales), a known model to the law (no identification
    input, covariances from KNOWN_MODEL_P0), the same from a Case and from a campaign's settings."""
    from jsbadapt.campaign import make_case
    from jsbadapt.case import KNOWN_MODEL_P0, Case, prepare
    fc2, fc1 = f16_sets["FC2"].w, f16_sets["FC1"].w
    api = prepare(Case(maneuver="paper-fig3", rate_hz=100.0, oracle=True))
    campaign = prepare(make_case({"maneuver": "paper-fig3", "rate_hz": 100.0, "oracle": True}))
    ten = prepare(Case(maneuver="paper-fig3", rate_hz=100.0))
    for p in (api, campaign):
        assert np.allclose(p.xi0[3:26], fc2) and not np.allclose(p.xi0[3:26], fc1)
        assert p.law.ls_p0 == KNOWN_MODEL_P0 and not np.any(p.law.excitation_deg)
    assert ten.law.ls_p0 != KNOWN_MODEL_P0 and np.all(np.asarray(ten.law.excitation_deg) > 0)


def test_a_law_that_starts_from_the_identified_model_probes_for_nothing_and_tracks_better(f16_sets, tmp_path):
    """paper-fig3 at FC2, 100 Hz, calm air: initial estimates for every parameter the identifier
    learns turn the identification input off by default (``identification_input = true`` turns it
    back on), and from the identified set every output tracks better than from the paper's 10 %
    (measured: 0.0076, 0.0100, 0.0033 deg against 0.022, 0.016, 0.0063)."""
    import jsbadapt
    from jsbadapt.case import knows_the_model, law_for
    from jsbadapt.params import W1_NAMES, W2_NAMES, WU_NAMES
    ps = f16_sets["FC2"]
    estimates = dict(zip(W1_NAMES + W2_NAMES + WU_NAMES, map(float, np.concatenate([ps.w1, ps.w2, ps.wu]))))
    assert knows_the_model(estimates) and not knows_the_model({k: v for k, v in estimates.items() if k != "n_q"})
    off = law_for("f16", False, {"adaptation": "ls"}, rate_hz=100.0, initial_estimates=estimates)
    on = law_for("f16", False, {"adaptation": "ls", "identification_input": True}, rate_hz=100.0, initial_estimates=estimates)
    assert not np.any(off.excitation_deg) and np.all(np.asarray(on.excitation_deg) > 0)
    law = tmp_path / "identified.toml"
    law.write_text("[initial_estimates]\n" + "".join(f"{k} = {v!r}\n" for k, v in estimates.items()))
    known = jsbadapt.fly(maneuver="paper-fig3", fc="FC2", rate=100.0, plots=False, law=str(law)).summary["e_max_deg"]
    start = jsbadapt.fly(maneuver="paper-fig3", fc="FC2", rate=100.0, plots=False).summary["e_max_deg"]
    assert np.all(np.array(known) < np.array(start)), (known, start)


def test_a_known_model_is_not_torn_down_by_the_first_gusts(f16_sets, tmp_path, f16_low_level):
    """From the identified set, paper-fig3 at FC2, 100 Hz, light turbulence of the ground (seed 5;
    the turbulence FC2 met before its air was raised) with the issue's noise and 10 ms delay: the
    identifier's covariances start at KNOWN_MODEL_P0, and the aileron's estimate stays within 10 %
    of the identified value over the first 3 s. At the 10 % start's 1e8 the first samples, where
    the gust's moment and the aileron answering it are correlated, took it to 0.34 of it (measured:
    0.98 at least at 1e5; at FC2's own height, 2000 ft, 0.97 and 0.74)."""
    import jsbadapt
    from jsbadapt.params import W1_NAMES, W2_NAMES, WU_NAMES
    ps = f16_sets["FC2"]
    estimates = dict(zip(W1_NAMES + W2_NAMES + WU_NAMES, map(float, np.concatenate([ps.w1, ps.w2, ps.wu]))))
    table = "[initial_estimates]\n" + "".join(f"{k} = {v!r}\n" for k, v in estimates.items())
    disturbed = dict(aircraft=f16_low_level, maneuver="paper-fig3", fc="FC2", rate=100.0, duration=3.0, plots=False,
                     turbulence="light",
                     turbulence_seed=5, sensor_noise=(0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05), sensor_delay=0.01,
                     sensor_seed=1)
    lowest = {}
    for p0 in (None, 1e8):
        law = tmp_path / f"identified-{p0}.toml"
        law.write_text(("" if p0 is None else f"ls_p0 = {p0!r}\n") + table)
        f = jsbadapt.fly(law=str(law), **disturbed)
        lowest[p0] = f.columns["l_delta_a_hat"].min() / ps.wu[WU_NAMES.index("l_delta_a")]
    assert lowest[None] > 0.9 and lowest[1e8] < 0.5, lowest


def test_the_identifier_learns_through_the_sensors_delay_as_without_it(tmp_path):
    """paper-fig3 at 100 Hz in calm air from 10 %, a 10 ms sensor delay: the cross derivatives the
    identification input's aileron sine and rudder cosine tell apart, at 3 s, within 5 % of the
    flight without the delay; paired with the deflection of the step it is measured in (no
    latency known) the 9 Hz input's 32 deg of lag moves them by far more."""
    import jsbadapt
    names = ("l_delta_r_hat", "n_delta_a_hat", "l_delta_a_hat", "n_delta_r_hat")

    def at_3s(**kw):
        c = jsbadapt.fly(maneuver="paper-fig3", rate=100.0, duration=3.0, plots=False, **kw).columns
        return np.array([c[n][-1] for n in names])
    base = at_3s()
    np.testing.assert_allclose(at_3s(sensor_delay=0.01), base, rtol=0.05)
    law = tmp_path / "law.toml"
    law.write_text("ls_latency_s = 0.0\n")
    unaligned = at_3s(sensor_delay=0.01, law=str(law))
    assert np.all(np.abs(unaligned[:2] / base[:2] - 1) > 0.5), (unaligned, base)


def test_noise_and_delay_the_predictor_spans_the_sensors_delay_and_the_law_flies(cli, tmp_path):
    """0.1 deg/s and 0.05 deg of noise with 10 ms of delay at 100 Hz, paper-fig3 from 10 %."""
    from jsbadapt.case import Case, law_for, prepare
    case = Case(maneuver="paper-fig3", rate_hz=100.0, law=law_for("f16", False, {"adaptation": "ls"}, rate_hz=100.0),
                sensor_noise_deg=(0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05), sensor_delay_s=0.01)
    assert prepare(case).law.predict_s == 0.01 and prepare(case).law.ls_latency_s == 0.01
    rc, out, err = cli("fly", "--maneuver", "paper-fig3", "--rate", "100", "--duration", "3",
                       "--sensor-noise", "0.1,0.1,0.1,0.05,0.05,0.05,0.05", "--sensor-delay", "0.01",
                       "--out", tmp_path, "--no-plots")
    s = json.loads((tmp_path / "summary.json").read_text())
    # the bound for this noise (with light turbulence besides): (1, 0.5, 0.5) deg
    assert rc == 0 and not s["diverged"] and np.all(np.array(s["e_max_deg"]) < [1.0, 0.5, 0.5]), (s["e_max_deg"], err)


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


@pytest.mark.parametrize("maneuver,fc", [("f16-fig1", "FC1"), ("paper-fig3", "FC2")])
def test_calm_air_at_1_khz_from_ten_percent_tracks_within_the_papers_errors(maneuver, fc):
    """Issue 12's goal: e_max within e_m (the paper's published errors) in all three outputs at
    1 kHz from the paper's 10 % estimates. The sideslip needs
    its equation's residual cancelled (``ls_output_residual``): without it 0.015 and 0.011 deg
    against 0.013 and 0.0074 (measured at the commit that set it: with it f16-fig1 0.021, 0.041,
    0.0044 deg, paper-fig3 0.023, 0.015, 0.0042; paper-fig3's roll and pitch are within 10 % of
    their e_m 0.026 and 0.016)."""
    from jsbadapt.case import Case, prepare
    from jsbadapt.runner import fly
    case = Case(maneuver=maneuver, fc=fc, rate_hz=1000.0)
    s = fly(case, prepare(case))[1]
    assert not s["diverged"] and np.all(np.array(s["e_max_deg"]) <= np.array(s["reference"]["e_max_deg"])), \
        s["e_max_deg"]


@pytest.mark.parametrize("identification", [False, True])
@pytest.mark.parametrize("maneuver", ["f16-fig1", "paper-fig3"])
def test_calm_air_at_100_hz_from_ten_percent_tracks_within_three_times_the_papers_errors(maneuver, identification):
    """Issue 12's target at a 100 Hz flight computer: e_max within 3 e_m (the paper's published
    errors) in every output, from the paper's 10 % estimates (measured at the commit that set it:
    f16-fig1 0.031, 0.051, 0.015 deg against 0.78, 0.33, 0.039; paper-fig3 0.055, 0.019, 0.011
    against 0.078, 0.048, 0.022; with the sideslip residual cancelled 0.029, 0.049, 0.0043 and
    0.050, 0.019, 0.0041), with the identification input too (0.018, 0.046, 0.0049 and 0.027, 0.015, 0.0072)."""
    from jsbadapt.case import Case, law_for, prepare
    from jsbadapt.runner import fly
    case = Case(maneuver=maneuver, rate_hz=100.0,
                law=law_for("f16", False, {"identification_input": identification}, rate_hz=100.0))
    s = fly(case, prepare(case))[1]
    assert not s["diverged"] and np.all(np.array(s["e_max_deg"]) <= 3 * np.array(s["reference"]["e_max_deg"])), \
        s["e_max_deg"]


def test_z_alpha_is_learnt_in_the_first_seconds_of_f16_fig1(f16_sets):
    """The identifier's z_alpha (ls_w1) from 0 to within 25 % of the identified FC1 value by 3 s
    of f16-fig1 at 100 Hz (the alpha ramp excites it; Eq. 21 alone leaves it near 0). 25 %: the
    flight's own data settle it 15 % from the identified set (measured: -1.21 at 3 s, -1.14 at
    10 s, against -0.997), which the identification fitted over a wider envelope."""
    from jsbadapt.case import Case, prepare
    from jsbadapt.runner import fly
    case = Case(maneuver="f16-fig1", rate_hz=100.0, duration_s=3.0)
    res = fly(case, prepare(case))[0]
    z = res.columns()["z_alpha_hat"][-1]
    assert abs(z - f16_sets["FC1"].w1[0]) < 0.25 * abs(f16_sets["FC1"].w1[0]), z


@pytest.mark.parametrize("bounded", [True, False])
def test_z_alpha_held_to_its_sign_flies_moderate_turbulence(bounded):
    """f16-fig1 at 100 Hz in moderate turbulence (seed 8): unbounded, a vertical gust drives
    z_alpha's estimate to +8 (an unstable lift slope) in the first half second (the pitch loop
    departed at 6.3 s while Remark 1's projection stopped only wuh's updates; with the identifier's
    own projection it flies, alpha e_max 1.76 deg against 0.77 bounded); held within z_alpha_range
    (the rule's) it keeps its sign and flies, and no law step carries it past the range's lower
    bound (held by its sign alone, a step had taken it to -2.17 at 0.71 s against -1.99)."""
    import math
    from jsbadapt.case import Case, law_for, prepare
    from jsbadapt.runner import fly
    values = {} if bounded else {"z_alpha_range": (-math.inf, math.inf)}
    case = Case(maneuver="f16-fig1", rate_hz=100.0, duration_s=7.0, turbulence="moderate", turbulence_seed=8,
                law=law_for("f16", False, values, rate_hz=100.0))
    res, s = fly(case, prepare(case))
    z = res.columns()["z_alpha_hat"]
    assert (z.max() > 0.0) != bounded
    assert not (bounded and s["diverged"]), (s["diverged_at_s"], s["reason"])
    assert z.min() >= case.law.z_alpha_range[0], z.min()


# l_delta_a, l_delta_r, m_delta_e, n_delta_a, n_delta_r: the control derivatives the maneuvers and
# the identification input excite (l_alpha_delta_a and n_alpha_delta_a need aileron at a changed
# alpha, which 3 s of these maneuvers hardly give: the README's learning paragraphs)
EXCITED_WU = [0, 2, 3, 4, 6]


@pytest.mark.parametrize("maneuver,rate,identification", [("f16-fig1", 100.0, True), ("paper-fig3", 100.0, True),
                                                        ("f16-fig1", 1000.0, True), ("paper-fig3", 1000.0, True),
                                                        ("f16-fig1", 100.0, False), ("paper-fig3", 100.0, False)])
def test_the_identification_input_teaches_the_control_derivatives_by_3_s(f16_sets, maneuver, rate, identification):
    """Issue 12's bound: from the paper's 10 %, within 20 % of the identified set by 3 s. With the
    rule's identification input (law.identification_input) the five excited control derivatives
    meet it at 100 Hz and 1 kHz (measured at 3 s: f16-fig1 -1, +9, +9, +4, +5 % and +0, +10, +10,
    +1, +1 %; paper-fig3 -10, -1, -7, -18, -2 % and -9, +1, -15, -20, -1 %); without it m_delta_e
    and n_delta_a stay 43-67 % off (f16-fig1 -43, -67 %; paper-fig3 -57, -53 %)."""
    from jsbadapt.case import Case, law_for, prepare
    from jsbadapt.params import WU_NAMES
    from jsbadapt.runner import fly
    case = Case(maneuver=maneuver, rate_hz=rate, duration_s=3.0,
                law=law_for("f16", False, {"identification_input": identification}, rate_hz=rate))
    res, s = fly(case, prepare(case))
    truth = f16_sets[prepare(case).fc].wu
    wu = np.array([res.columns()[n + "_hat"][-1] for n in WU_NAMES])
    rel = np.abs(wu[EXCITED_WU] / truth[EXCITED_WU] - 1.0)
    assert (rel.max() < 0.2) == identification, rel



@pytest.mark.parametrize("own_prior", [True, False])
def test_the_alpha_scaled_aileron_derivatives_prior_keeps_n_delta_a_learnt(f16_sets, own_prior):
    """With the identification input the moments' identifier starts at P0 1e10, but l_alpha_delta_a
    and n_alpha_delta_a, which the input does not excite, at the law's 1e8 (``ls_alpha_p0``): at 1e10
    the misfit drove n_alpha_delta_a to +2.2 (the identified value -1.2) and,
    correlated with it, n_delta_a to -37 % at 3 s in paper-fig3 at 1 kHz; -20 % with the prior."""
    from jsbadapt.case import Case, law_for, prepare
    from jsbadapt.law import IDENTIFICATION_P0
    from jsbadapt.runner import fly
    values = {} if own_prior else {"ls_alpha_p0": IDENTIFICATION_P0}
    case = Case(maneuver="paper-fig3", rate_hz=1000.0, duration_s=3.0, law=law_for("f16", False, values))
    res = fly(case, prepare(case))[0]
    n_delta_a = res.columns()["n_delta_a_hat"][-1]
    assert (abs(n_delta_a / f16_sets["FC2"].wu[4] - 1.0) < 0.2) == own_prior, n_delta_a


@pytest.mark.parametrize("own_prior", [True, False])
def test_the_sideslip_derivatives_prior_keeps_the_first_samples_from_deciding_the_rudders_roll(f16_sets, own_prior,
                                                                                                f16_low_level):
    """paper-fig3 at sea level, 100 Hz, light turbulence (seed 5) of the ground (the
    turbulence the campaign's FC2 met before its air was raised) with the issue's noise (sensor
    seed 1) and 10 ms of delay: with l_beta, l_delta_r and n_beta at the
    rule's 1e9, l_delta_r's estimate in the first 0.5 s is at most 11.8 (identified 7.7); at the
    others' 1e10 the first samples split the gust's rolling moment between sideslip and rudder at
    random and it reaches 26.5, near Remark 1's ceiling (measured). Since the yaw control
    derivatives' own prior the roll e_max this costs is a per-flight lottery (0.39 against 0.50
    here; roll p95 over sensor seeds 0-3 0.79 with the prior, 0.82 without)."""
    from jsbadapt.case import Case, law_for, prepare
    from jsbadapt.law import IDENTIFICATION_P0
    from jsbadapt.names import WU_NAMES
    from jsbadapt.runner import fly
    values = {} if own_prior else {"ls_beta_p0": IDENTIFICATION_P0}
    case = Case(aircraft=f16_low_level, maneuver="paper-fig3", rate_hz=100.0, turbulence="light", turbulence_seed=5,
                sensor_noise_deg=(0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05), sensor_delay_s=0.01, sensor_seed=1,
                law=law_for(f16_low_level, False, values, rate_hz=100.0))
    res, s = fly(case, prepare(case))
    c = res.columns()
    early = np.abs(c["l_delta_r_hat"][c["t"] < 0.5]).max()
    identified = f16_sets["FC2"].wu[WU_NAMES.index("l_delta_r")]
    assert not s["diverged"] and (early < 2.0 * identified) == own_prior and (early > 3.0 * identified) != own_prior, early


@pytest.mark.parametrize("own_prior", [True, False])
def test_the_yaw_control_derivatives_prior_keeps_a_crosswinds_first_samples_from_swapping_the_surfaces(own_prior):
    """f16-fig1 at FC1, 100 Hz, every disturbance together (turbulence seed 16, the issue's noise at
    sensor seed 0, 10 ms of delay): with n_delta_a and n_delta_r at the rule's 3e9 roll e_max 0.32
    deg; at the others' 1e10 the crosswind's first samples put n_delta_r at Remark 1's floor and
    n_delta_a at 4 times its value, the law yaws with the aileron and rolls with the rudder, and
    roll reaches 3.1 deg (measured)."""
    from jsbadapt.case import Case, law_for, prepare
    from jsbadapt.law import IDENTIFICATION_P0
    from jsbadapt.runner import fly
    values = {} if own_prior else {"ls_yaw_control_p0": IDENTIFICATION_P0}
    case = Case(maneuver="f16-fig1", rate_hz=100.0, turbulence="moderate", turbulence_seed=16,
                wind_ned_fps=(0.0, -30.0, 0.0), gust_fps=30.0,
                sensor_noise_deg=(0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05), sensor_delay_s=0.01, sensor_seed=0,
                law=law_for("f16", False, values, rate_hz=100.0))
    s = fly(case, prepare(case))[1]
    assert not s["diverged"] and (s["e_max_deg"][0] < 1.0) == own_prior, s["e_max_deg"]


@pytest.mark.parametrize("own_kappa", [True, False])
def test_the_roll_axis_slower_normalisation_keeps_turbulence_from_deciding_its_first_estimates(own_kappa, f16_low_level):
    """paper-fig3 at sea level, 100 Hz, light turbulence (seed 1) of the ground with the
    issue's noise (sensor seed 1) and 10 ms of delay: with the rule's normalisation (0.04 s in roll) roll e_max 0.26 deg; at
    0.02 s in every axis the first samples fit the turbulence's moment and roll reaches 0.85
    (measured)."""
    from jsbadapt.case import Case, law_for, prepare
    from jsbadapt.runner import fly
    values = {} if own_kappa else {"ls_kappa": 0.02}
    case = Case(aircraft=f16_low_level, maneuver="paper-fig3", rate_hz=100.0, turbulence="light", turbulence_seed=1,
                sensor_noise_deg=(0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05), sensor_delay_s=0.01, sensor_seed=1,
                law=law_for(f16_low_level, False, values, rate_hz=100.0))
    s = fly(case, prepare(case))[1]
    assert not s["diverged"] and (s["e_max_deg"][0] < 0.5) == own_kappa, s["e_max_deg"]


@pytest.mark.parametrize("own_settings", [True, False])
def test_with_the_identification_input_z_alpha_keeps_its_identifiers_settings_in_turbulence(own_settings):
    """The input's fast identifier (P0 1e10, the pitch axis's 0.02 s, 20 rad/s) on z_alpha too reads
    vertical gusts as lift: f16-fig1 at 100 Hz in light turbulence (seed 5) with the issue's noise and 10 ms of
    delay, alpha e_max 0.61 deg, over the issue's 0.5; with z_alpha's identifier at the law's
    defaults (the rule's) 0.30 (measured)."""
    from jsbadapt.case import Case, law_for, prepare
    from jsbadapt.law import IDENTIFICATION_HIGHPASS, IDENTIFICATION_KAPPA, IDENTIFICATION_P0
    from jsbadapt.runner import fly
    values = {"identification_input": True} | ({} if own_settings else {
        "ls_w1_p0": IDENTIFICATION_P0, "ls_w1_kappa": IDENTIFICATION_KAPPA[1], "ls_w1_highpass": IDENTIFICATION_HIGHPASS})
    case = Case(maneuver="f16-fig1", rate_hz=100.0, turbulence="light", turbulence_seed=5,
                sensor_noise_deg=(0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05), sensor_delay_s=0.01, sensor_seed=1,
                law=law_for("f16", False, values, rate_hz=100.0))
    s = fly(case, prepare(case))[1]
    assert not s["diverged"] and (s["e_max_deg"][1] < 0.5) == own_settings, s["e_max_deg"]


@pytest.mark.parametrize("rate, named, excited", [(100.0, None, True), (1000.0, None, True), (50.0, None, False),
                                                  (100.0, False, False), (50.0, True, True)])
def test_the_default_law_carries_the_identification_input_where_the_rate_allows(rate, named, excited):
    """`jsbadapt fly`'s least-squares law flies the rule's identification input unless a law file
    turns it off (``identification_input = false``) or the loop is slower than 99 Hz; named, it flies
    down to 50 Hz, at the rate's eleventh, and is refused below."""
    from jsbadapt.case import law_for
    values = {} if named is None else {"identification_input": named}
    law_ = law_for("f16", False, {"adaptation": "ls", **values}, rate_hz=rate)
    assert bool(np.any(np.asarray(law_.excitation_deg) > 0)) == excited
    if excited:
        assert law_.excitation_hz[0] == pytest.approx(min(9.0, rate / 11))


def test_the_summary_names_the_identification_input_flown(cli, tmp_path):
    (tmp_path / "law.toml").write_text("identification_input = true\n")
    for rate, want in (("50", [50.0 / 11] * 3), ("100", [9.0] * 3)):
        extra = ["--law", tmp_path / "law.toml"] if rate == "50" else ["--oracle"]
        rc, out, err = cli("fly", "--rate", rate, "--duration", "0.2", "--no-plots", "--out", tmp_path / rate, *extra)
        assert rc == 0, err
        s = json.loads((tmp_path / rate / "summary.json").read_text())
        if rate == "50":
            assert s["identification_input"]["hz"] == pytest.approx(want)
        else:                   # from the identified set the law has nothing to probe for
            assert s["identification_input"] is None


def test_an_identification_input_too_fast_for_the_loop_is_refused(cli, tmp_path):
    (tmp_path / "law.toml").write_text("identification_input = true\n")
    rc, out, err = cli("fly", "--rate", "40", "--law", tmp_path / "law.toml", "--out", tmp_path / "run")
    assert rc == 2 and err.count("\n") == 1 and err.rstrip().endswith(
        f"{tmp_path / 'law.toml'}: identification_input: a 40 Hz loop is too slow for it (at least 50 Hz)"), err


def test_turbulence_does_not_carry_the_roll_damping_estimate_past_zero(tmp_path):
    """paper-fig3 at FC2, 100 Hz, from 10 %, moderate turbulence, seed 19, the first second:
    ``ls_damping_bound = true`` holds l_p at or below zero; without it (the default) the first
    samples take it to +14.8, a destabilising roll damping (measured)."""
    import jsbadapt
    case = dict(maneuver="paper-fig3", fc="FC2", rate=100.0, turbulence="moderate", turbulence_seed=19, duration=1.0,
                plots=False)
    (tmp_path / "law.toml").write_text("ls_damping_bound = true\n")
    bounded = jsbadapt.fly(law=str(tmp_path / "law.toml"), **case).columns["l_p_hat"]
    free = jsbadapt.fly(**case).columns["l_p_hat"]
    assert bounded.max() <= 0.0 and free.max() > 5.0, (bounded.max(), free.max())


def test_the_oracle_on_jsbsim_says_where_its_estimates_start(cli, tmp_path):
    # fly's heading and the report's estimates column name the identified set, not "the truth":
    # JSBSim's truth is its own, not Eq. 28's
    out_dir = tmp_path / "oracle"
    rc, out, err = cli("fly", "--oracle", "--rate", "100", "--duration", "0.3", "--no-plots", "--out", out_dir)
    assert rc == 0, err
    assert "the identified set (--oracle)" in out.splitlines()[0]
    rc, out, err = cli("report", out_dir, "--out", tmp_path / "report")
    assert rc == 0, err
    assert "identified set (oracle)" in out and "truth" not in out


def _noise_estimate(y_deg, knee_deg=(0.0, 0.0, 0.1), rate_hz=100.0):
    """law._noise_into stepped by forward Euler over the rows of ``y_deg`` (n, 3: the measured
    outputs phi, alpha, beta, deg; the other states 0), as the sampled loop steps the law: the
    estimated noise standard deviations (deg) of phi, alpha, beta after each, and of the four
    other states."""
    from jsbadapt.law import LS_NVAR, XI_LS_SIZE, _noise_into
    g = LawConfig(adaptation="ls", s_knee_deg=list(knee_deg), s_knee_noise_sigmas=1.0, actuator_wn=rate_hz).gains[0]
    xi, out, dt, sigma, others = np.zeros(XI_LS_SIZE), np.zeros((1, XI_LS_SIZE)), 1.0 / rate_hz, [], []
    for y in np.radians(y_deg):
        x = np.zeros(7)
        x[[5, 3, 4]] = y
        out[:] = 0.0
        _noise_into(x, xi, g, out, 0, 0)          # on its own clock: the identifier's is not advanced
        xi += dt * out[0]
        sd = np.degrees(np.sqrt(xi[LS_NVAR:LS_NVAR + 7]))
        sigma.append(sd[[5, 3, 4]])
        others.append(sd[[0, 1, 2, 6]])
    return np.array(sigma), np.array(others)


def test_the_noise_estimate_reads_the_measured_noise_and_not_the_motion(rng):
    """law._noise_into: the mean square of the third difference over 20, followed over NOISE_TAU_S
    (0.5 s), on every state: white noise of 0.05 deg on the sideslip is read within 15 % (the mean
    of the last 2 s of 4 s at 100 Hz, and at 1 kHz), on a 3 Hz swing of 1 deg (a gust's sideslip)
    too, and on alpha; the swing alone (phi's) reads under 0.002 deg, a 9 Hz one of 0.002 deg (the
    identification input's sideslip bound) under 1e-4; a state held still reads nothing, and the
    first three samples fill the taps (a step from 0 to trim is not noise)."""
    for rate in (100.0, 1000.0):
        t = np.arange(0.0, 4.0, 1.0 / rate)
        swing = np.sin(2 * np.pi * 3.0 * t)
        white = rng.normal(0.0, 0.05, t.size)
        for beta, want in ((white, 0.05), (white + swing, 0.05)):
            got, others = _noise_estimate(np.column_stack([0.3 + swing, 2.0 + white, beta]), rate_hz=rate)
            assert np.mean(got[t >= 2.0, 2]) == pytest.approx(want, rel=0.15), rate
            assert np.mean(got[t >= 2.0, 1]) == pytest.approx(0.05, rel=0.15), rate
            assert got[:, 0].max() < 0.002 and np.all(others == 0.0)
        assert _noise_estimate(np.column_stack([0 * t, 0 * t, swing]), rate_hz=rate)[0][:, 2].max() < 0.002
        small = 0.002 * np.cos(2 * np.pi * 9.0 * t)
        assert _noise_estimate(np.column_stack([0 * t, 0 * t, small]), rate_hz=rate)[0][:, 2].max() < 1e-4
    trim = _noise_estimate(np.column_stack([0.2 + 0 * t, 2.0 + 0 * t, 0.31 + 0 * t]))
    assert np.all(trim[0] < 1e-12) and np.all(trim[1] < 1e-12)       # the third difference's rounding


def test_a_knee_narrowed_by_the_noise_keeps_the_output_loops_sector(rng):
    """law._output_loop: the knee less s_knee_noise_sigmas standard deviations of the estimated
    noise, _sigma's feedback there; a knee the noise takes whole leaves the linear loop at
    c11_large; without the estimate (s_knee_noise_sigmas 0) the knee as given. Each keeps the ISS
    balance's sector, s sigma(s) >= min(c11, c11_large) s^2."""
    from jsbadapt.law import LS_NVAR, XI_LS_SIZE, _output_loop
    c11, large, knee = [3.0, 4.0, 12.9], [3.0, 4.0, 0.37], 0.1
    for sigmas in (2.0, 0.0):
        g = LawConfig(adaptation="ls", c11=c11, c11_large=large, s_knee_deg=[0.0, 0.0, knee],
                      s_knee_noise_sigmas=sigmas).gains[0]
        for sigma_deg in (0.0, 0.01, 0.03, 0.049, 0.05, 0.2):
            xi = np.zeros(XI_LS_SIZE)
            xi[LS_NVAR + 4] = math.radians(sigma_deg) ** 2          # the sideslip's: x[4]
            narrowed = knee - sigmas * sigma_deg
            for s in rng.normal(0.0, math.radians(0.3), 20):
                got = _output_loop(2, s, xi, g, 4)
                want = _sigma(s, c11[2], large[2], math.radians(narrowed)) if narrowed > 0 else (large[2] * s, large[2])
                np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
                assert s * got[0] >= min(c11[2], large[2]) * s * s * (1 - 1e-12)
                assert _output_loop(0, s, xi, g, 5) == (c11[0] * s, c11[0])        # no knee: the paper's loop


@pytest.mark.parametrize("noisy", [True, False])
def test_the_sideslip_knee_gives_way_to_the_measured_noise_and_only_to_it(noisy):
    """f16-fig1 at 100 Hz, 10 ms of delay, with and without the issue's noise (0.05 deg on the
    angles, 0.1 deg/s on the rates; sensor seed 1). Under the noise the law reads the sideslip's
    after 2 s within 10 % on average and 30 % at any step (measured: 0.038-0.060 deg), the knee
    (0.1 deg, less one sigma) is halved, and against the knee kept (s_knee_noise_sigmas 0) the
    rudder sits at its rate limit in 69 % of the steps against 71 % and roll e_max is 0.093 deg
    against 0.104 (measured with the rule's state estimator, which took much of the noise the knee
    met: before it 80 against 83 % and 0.12 against 0.21, over sensor seeds 1-4 the rudder's share
    2.8-5.2 points lower, roll 0.57-0.76 of the knee kept's); in calm air it reads under 0.001 deg and the flight is the knee kept's to
    1e-3 deg."""
    from jsbadapt.case import Case, law_for, prepare
    from jsbadapt.law import LS_NVAR
    from jsbadapt.runner import fly, start
    noise = {"sensor_noise_deg": (0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05), "sensor_seed": 1} if noisy else {}
    cases = {sigmas: Case(maneuver="f16-fig1", rate_hz=100.0, sensor_delay_s=0.01, **noise,
                          law=law_for("f16", False, {} if sigmas is None else {"s_knee_noise_sigmas": sigmas},
                                      rate_hz=100.0)) for sigmas in (None, 0.0)}
    flights = {sigmas: fly(case, prepare(case))[1] for sigmas, case in cases.items()}
    flight, _ = start(cases[None])
    read = []
    while flight.step():
        read.append(math.degrees(math.sqrt(flight.xi[LS_NVAR + 4])))
    read = np.array(read)
    rule, kept = flights[None], flights[0.0]
    assert not rule["diverged"] and not kept["diverged"]
    if noisy:
        assert abs(read[200:].mean() / 0.05 - 1.0) < 0.1 and np.all(np.abs(read[200:] / 0.05 - 1.0) < 0.3), (
            read[200:].min(), read[200:].mean(), read[200:].max())
        assert rule["saturation"]["rate"][1] < kept["saturation"]["rate"][1] - 0.01, (rule["saturation"], kept["saturation"])
        assert rule["e_max_deg"][0] < 0.95 * kept["e_max_deg"][0], (rule["e_max_deg"], kept["e_max_deg"])
    else:
        assert read.max() < 0.001, read.max()
        np.testing.assert_allclose(rule["e_max_deg"], kept["e_max_deg"], atol=1e-3)


def test_the_noise_estimate_reads_the_measured_outputs_not_the_predicted_ones(f16_sets, rng):
    """law_into hands _noise_into the measured state: with the sensors' delay predicted (predict_s),
    the taps' rates are the loop rate times the measured sideslip's step, not the predicted one's."""
    from jsbadapt.law import LS_XP, law_kernel
    ps = f16_sets["FC1"]
    g = LawConfig(adaptation="ls", s_knee_deg=[0.0, 0.0, 0.1], s_knee_noise_sigmas=1.0, actuator_wn=100.0,
                  predict_s=0.05)
    x = model.trim_state(ps) + np.array([0.3, -0.2, 0.4, 0.01, 0.02, 0.1, 0.05])
    xi = initial_state(ps.wu, 0.5, ls_p0=1e8)
    xi[LS_XP + 4] = 0.01            # the sideslip's newest tap
    command = np.zeros((3, 3))
    status, _, _, xi_dot, *_ = law_kernel(x, xi, command, output_set("phi-alpha-beta").id, ps.known, g.gains)
    assert status == 0
    assert xi_dot[LS_XP + 4] == pytest.approx(100.0 * (x[4] - 0.01), rel=1e-12)


@pytest.mark.parametrize("sigma_deg", [0.05, 0.2])
def test_omega_d_derivative_holds_at_a_knee_the_noise_narrowed(sigma_deg, rng, f16_sets):
    """The law's omega_d_dot = psi0d - psi1d w1 against a central difference (as
    tests/test_jacobians.py) with the sideslip knee narrowed by the noise read (0.05 deg: halved) and
    taken whole (0.2 deg): the output loop's slope c1d is the narrowed knee's. The estimate is held
    still over the difference: its own rate enters as zero (law._output_loop)."""
    from jsbadapt.law import LS_NVAR, LS_XP, law
    ps = f16_sets["FC1"].design_model()
    k, out = ps.known, output_set("phi-alpha-beta")
    cfg = LawConfig(adaptation="ls", singular_tol=1e-9, c11=[3.0, 4.0, 12.9], c11_large=[3.0, 4.0, 0.37],
                    s_knee_deg=[0.0, 0.0, 0.1], s_knee_noise_sigmas=1.0, actuator_wn=100.0)
    a = np.array([5.0604, 7.8736, 4.5])
    for _ in range(10):
        x = model.trim_state(ps) + rng.normal(scale=[0.2, 0.2, 0.2, 0.02, 0.01, 0.2, 0.05])
        xi = initial_state(ps.wu, rng.uniform(0.3, 1.5), ls_p0=1e8)
        xi[3:19] = rng.normal(scale=0.5, size=16)
        xi[LS_NVAR + 4] = math.radians(sigma_deg) ** 2
        zc = rng.normal(scale=0.2, size=(3, 3))
        zc[0, 2] = x[4] - math.radians(rng.uniform(-0.08, 0.08))     # the sideslip error about the knee
        ystar = rng.normal(scale=0.3, size=3)
        lo = law(x, xi, zc, out, k, cfg)
        xi_dot = lo.xi_dot.copy()
        xi_dot[LS_XP:LS_NVAR + 7] = 0.0
        xdot = model.xdot(x, lo.u, ps, k)
        zdot = np.array([zc[1], zc[2], -a[2] * zc[2] - a[1] * zc[1] - a[0] * (zc[0] - ystar)])
        h = 1e-6
        od = [law(x + s * h * xdot, xi + s * h * xi_dot, zc + s * h * zdot, out, k, cfg).omega_d for s in (1, -1)]
        numeric = (od[0] - od[1]) / (2 * h)
        np.testing.assert_allclose(lo.psi0d - lo.psi1d @ ps.w1, numeric, rtol=1e-5, atol=1e-7 * np.abs(numeric).max())


def test_z_alpha_stays_in_its_range_under_the_sigma_leak():
    """f16-fig1 at 100 Hz in the 30 ft/s lateral gust, 6 s, with sigma 1: the leak pulls z_alpha's
    estimate towards its start, 0, above the range; held after the leak, once in the range it stays
    (with the leak added after the hold it rose to -0.156 against the range's -0.498, measured)."""
    from jsbadapt.case import Case, law_for, prepare
    from jsbadapt.runner import fly
    case = Case(maneuver="f16-fig1", rate_hz=100.0, duration_s=6.0, gust_fps=30.0,
                law=law_for("f16", False, {"sigma": 1.0}, rate_hz=100.0))
    res, s = fly(case, prepare(case))
    z, hi = res.columns()["z_alpha_hat"], case.law.z_alpha_range[1]
    entered = int(np.argmax(z <= hi))
    assert z[entered] <= hi and z[entered:].max() <= hi + 1e-12, (z[entered:].max(), hi)


def test_a_least_squares_law_refuses_an_actuator_model_off_the_loop_rate(cli, tmp_path):
    """actuator_wn is the least-squares law's loop rate (its actuators' model, z_alpha's hold, the
    noise estimate's taps): a law file's other value is refused in one line, and the error of a law
    file's value names the file and the command line's gains beside it."""
    (tmp_path / "law.toml").write_text("actuator_wn = 1000\n")
    rc, out, err = cli("fly", "--rate", "100", "--law", tmp_path / "law.toml", "--out", tmp_path / "run")
    assert rc == 2 and err.count("\n") == 1 and "the least-squares law steps at the loop rate (100 Hz" in err, err
    (tmp_path / "ok.toml").write_text("ls_kappa = 0.05\n")
    rc, out, err = cli("fly", "--rate", "100", "--law", tmp_path / "ok.toml", "--c11", "20000", "--out", tmp_path / "r2")
    assert rc == 2 and err.rstrip().endswith(f"(the law file {tmp_path / 'ok.toml'} with the command line's c11)"), err


def test_the_state_estimators_gain_is_the_kalman_filters_steady_one_read_from_the_flight():
    """law._observer_gain and _posterior: the gain on state i's innovation is 1 - R / S (R its noise
    variance, S its innovations'), at least ls_observer_k_min, 1 until five samples are in and where
    S is 0; the posterior is the prior corrected by it, the measurement itself at the first sample."""
    from jsbadapt.law import LS_INNOV, LS_NT, LS_NVAR, LS_XPRIOR, XI_LS_SIZE, _observer_gain, _posterior
    g = LawConfig(adaptation="ls", ls_observer_k_min=0.2, actuator_wn=100.0).gains[0]
    xi = np.zeros(XI_LS_SIZE)
    xm = np.arange(1.0, 8.0)
    np.testing.assert_array_equal(_posterior(xm, xi, g), xm)               # no prior yet
    xi[LS_XPRIOR:LS_XPRIOR + 7] = 0.5
    xi[LS_NT] = 0.03                                                       # three samples in: not warm
    xi[LS_INNOV:LS_INNOV + 7] = 4.0
    xi[LS_NVAR:LS_NVAR + 7] = [1.0, 2.0, 3.0, 3.9, 8.0, 0.0, 1.0]
    assert [_observer_gain(i, xi, g) for i in range(7)] == [1.0] * 7
    xi[LS_NT] = 0.05
    gains = [_observer_gain(i, xi, g) for i in range(7)]
    np.testing.assert_allclose(gains, [0.75, 0.5, 0.25, 0.2, 0.2, 1.0, 0.75])
    np.testing.assert_allclose(_posterior(xm, xi, g), 0.5 + np.array(gains) * (xm - 0.5))
    xi[LS_INNOV] = 0.0
    assert _observer_gain(0, xi, g) == 1.0


@pytest.mark.parametrize("noisy", [True, False])
def test_the_state_estimator_takes_the_sensors_noise_off_the_surfaces_and_leaves_clean_air_alone(noisy):
    """f16-fig1 at 100 Hz from 10 %, 4 s, 10 ms of delay: against the same law without the
    estimator (ls_observer_k_min 0), in light turbulence (seed 5) with the issue's noise (sensor
    seed 1) every surface sits at its rate limit in fewer of the steps (measured over 10 s and
    turbulence seeds 1-10: the aileron 12-17 points, the rudder 4-8, the elevator 9-11 fewer) and
    roll is no worse; in calm air with clean sensors the estimator's gain is near 1 (the smooth
    motion's third difference is a small share of what the model misses) and e_max within 3 %
    (measured: 0.2, 0.2 and 1.7 % lower). In turbulence without noise the gain falls: the
    turbulence's fast part reads as noise (roll e_max there 0.069 deg against 0.084)."""
    from jsbadapt.case import Case, law_for, prepare
    from jsbadapt.runner import fly
    noise = {"sensor_noise_deg": (0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05), "sensor_seed": 1, "turbulence": "light",
             "turbulence_seed": 5} if noisy else {}
    flights = {}
    for k_min in (None, 0.0):
        case = Case(maneuver="f16-fig1", rate_hz=100.0, duration_s=4.0, sensor_delay_s=0.01, **noise,
                    law=law_for("f16", False, {} if k_min is None else {"ls_observer_k_min": k_min}, rate_hz=100.0))
        flights[k_min] = fly(case, prepare(case))[1]
    rule, raw = flights[None], flights[0.0]
    assert rule["gains"]["ls_observer_k_min"] == 0.2 and not rule["diverged"] and not raw["diverged"]
    if noisy:
        assert np.all(np.array(rule["saturation"]["rate"]) < np.array(raw["saturation"]["rate"]) - 0.03), (
            rule["saturation"], raw["saturation"])
        assert rule["e_max_deg"][0] <= raw["e_max_deg"][0], (rule["e_max_deg"], raw["e_max_deg"])
    else:
        np.testing.assert_allclose(rule["e_max_deg"], raw["e_max_deg"], rtol=0.03)


@pytest.mark.parametrize("seed", [3, 8])
def test_the_identified_start_tracks_turbulence_better_with_the_sideslips_damping_kept(tmp_path, seed):
    """paper-fig3 at FC2, 100 Hz, light turbulence: from the identified set the law knows y_beta, and
    its Phi w1h cancels the airframe's own sideslip damping, which the 10 % start (y_beta_hat 0)
    leaves in place. Given back (``ls_keep_damping``, the rule's), the identified start's sideslip
    falls (measured: seed 3 0.782 -> 0.750 deg, seed 8 1.021 -> 0.964; the 10 % start's 0.736 and
    0.979; before, 18 of the 20 seeds flew worse from the identified set)."""
    import jsbadapt
    case = dict(maneuver="paper-fig3", rate=100.0, turbulence="light", turbulence_seed=seed, oracle=True, plots=False)
    (tmp_path / "law.toml").write_text("ls_keep_damping = false\n")
    kept = jsbadapt.fly(**case).summary["e_max_deg"][2]
    cancelled = jsbadapt.fly(law=str(tmp_path / "law.toml"), **case).summary["e_max_deg"][2]
    assert kept < 0.98 * cancelled, (kept, cancelled)
