"""`jsbadapt onboard`: stock JSBSim models onboarded from scratch, flown on the real FDM."""

import json
import math
import re
import shutil
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from jsbadapt import params, tuning
from jsbadapt.aircraft import CONTROL_SIGN_NAMES, load_aircraft
from jsbadapt.case import law_config, law_for
from jsbadapt.errors import InputError
from jsbadapt.jsbsim_plant import JSBSimPlant
from jsbadapt.onboarding import aircraft_text, control_signs, read_model
from jsbadapt.plots import Run, surface_panels
from jsbadapt.runner import Case, fly, prepare

from test_cli import one_line


def _surface(ac, name):
    return next(s for s in ac.surfaces if s.name == name)


@pytest.fixture(scope="module")
def f16_onboarded(readme_onboarding):
    """The F-16 onboarded at FC1 with the rate limits its hand-written file takes from the literature
    (the stock model has none on the aileron's path): the README's example of ``jsbadapt.onboard``."""
    namespace, folder = readme_onboarding
    return load_aircraft(str(folder / namespace["f16"].dir))


def test_onboard_f16_finds_the_hand_written_surfaces(f16, f16_onboarded):
    got = f16_onboarded
    assert set(got.remove_channels) == set(f16.remove_channels) and got.derived_properties == f16.derived_properties
    for a, b in zip(got.surfaces, f16.surfaces):
        assert (a.name, a.outputs, a.units, a.trim_inputs[0]) == (b.name, b.outputs, b.units, b.trim_inputs[0])
        assert (a.lower, a.upper, a.rate_decr, a.rate_incr) == pytest.approx((b.lower, b.upper, b.rate_decr,
                                                                              b.rate_incr), rel=1e-4)


def test_onboard_f16_says_what_each_positive_deflection_does(f16_onboarded):
    # the F-16's: right-wing-down roll, nose-left yaw, nose-down pitch (its hand-written file's signs)
    assert [s.sign for s in f16_onboarded.surfaces] == [
        "positive da: a positive rolling moment (right wing down) (l_delta_a > 0)",
        "positive dr: a negative yawing moment (nose right) (n_delta_r < 0)",
        "positive de: a negative pitching moment (nose up) (m_delta_e < 0)"]


def test_onboard_f16_identifies_the_shipped_set_within_5_percent(f16_onboarded, f16_sets):
    got, shipped = params.load(f16_onboarded.params_path("FC1")), f16_sets["FC1"]
    np.testing.assert_allclose(got.w, shipped.w, rtol=0.05)
    np.testing.assert_allclose(got.plant_only, shipped.plant_only, rtol=0.05)
    hand = load_aircraft("f16").control_signs
    assert {k: f16_onboarded.control_signs[k] for k in CONTROL_SIGN_NAMES} == {k: hand[k] for k in CONTROL_SIGN_NAMES}


def test_onboard_f16_flies_f16_fig1_within_10_percent_of_the_shipped_f16(f16_onboarded):
    shipped = fly(Case(maneuver="f16-fig1"))[1]
    got = fly(Case(aircraft=str(f16_onboarded.directory), maneuver="f16-fig1"))[1]
    assert not got["diverged"]
    np.testing.assert_allclose(got["e_max_deg"], shipped["e_max_deg"], rtol=0.10)
    np.testing.assert_allclose(got["u_max_deg"], shipped["u_max_deg"], rtol=0.10)


def test_onboard_f16_sizes_fig1_as_f16_fig1(f16_onboarded):
    """f16-fig1's poles, -0.8, were scaled to the F-16's roll authority by hand; the onboarding's rule gives them."""
    m = tomllib.loads((f16_onboarded.directory / "maneuvers" / "fig1-FC1.toml").read_text())
    hand = tomllib.loads((Path(load_aircraft("f16").directory).parent.parent / "maneuvers" / "f16-fig1.toml").read_text())
    np.testing.assert_allclose(m["command_poles"], hand["command_poles"], rtol=0.01, atol=0.01)
    assert [s["target_deg"] for s in m["segment"]] == [s["target_deg"] for s in hand["segment"]]


@pytest.fixture(scope="module")
def t38(tmp_path_factory):
    """The T-38 onboarded at FC2 only, from a small sample (its aerodynamics reads normalised
    surfaces, the right aileron a negated copy; two engines), with the constraint-aware law's
    search given no time: the start's table written, the F-16's, where it flies every maneuver."""
    from jsbadapt.cli import main
    out = tmp_path_factory.mktemp("onboard") / "T38"
    assert main(["onboard", "T38", "--fc", "FC2=0.7@0", "--samples", "600", "--tune-command-filter", "0",
                 "--out", str(out)]) == 0
    return load_aircraft(str(out))


def test_onboard_writes_the_constraint_aware_table_law_for_flies(t38, f16):
    text = (t38.directory / "aircraft.toml").read_text()
    assert "by: jsbadapt onboard T38 --fc FC2=0.7@0 --samples 600 --tune-command-filter 0" in text
    assert t38.command_filtered_law == f16.command_filtered_law
    law = law_for(str(t38.directory), True)
    for name, value in t38.command_filtered_law.items():
        np.testing.assert_array_equal(getattr(law, name), value)


def _cf_flight(aircraft, maneuver, law=None):
    _, s = fly(Case(aircraft=str(aircraft), maneuver=str(maneuver), rate_hz=100.0, command_filter=True, law=law))
    return s


def test_the_written_table_flies_fig1_at_fc2_where_the_papers_gains_do_not(t38):
    maneuver = t38.directory / "maneuvers" / "fig1-FC2.toml"
    tuned = _cf_flight(t38.directory, maneuver)
    paper = _cf_flight(t38.directory, maneuver, law_config({}))
    assert not tuned["diverged"] and (paper["diverged"] or max(paper["e_max_deg"]) > 10 * max(tuned["e_max_deg"])), \
        (tuned["e_max_deg"], paper["e_max_deg"], paper["reason"])


TABLE_HEAD = "\n# The constraint-aware law's gains"


def test_a_searched_table_flies_its_case_to_the_score_the_search_found(t38, tmp_path):
    d = tmp_path / "T38"
    shutil.copytree(t38.directory, d)
    text = (d / "aircraft.toml").read_text()
    (d / "aircraft.toml").write_text(text[:text.index(TABLE_HEAD)])
    case = dict(maneuver=str(d / "maneuvers" / "fig3-FC2.toml"), fc="FC2", rate_hz=100.0, duration_s=3.0)
    result = tuning.search(str(d), [case], budget_s=math.inf, max_configs=4, seed=0)
    with open(d / "aircraft.toml", "a") as f:
        f.write(tuning.table_text(result, "a test"))
    _, again = fly(Case(aircraft=str(d), command_filter=True, **case))
    assert result.configs == 4 and max(again["e_max_deg"]) == result.best.score <= result.start.score


# the stock T38.xml's aerosurface_scale ranges of each aileron (the right one reads -roll)
T38_LEFT, T38_RIGHT = (-1.0, 0.75), (-1.0, 0.65)


def test_t38_ailerons_are_one_normalised_surface_within_both_ranges(t38):
    ail = _surface(t38, "aileron")
    assert ail.units == "norm" and [p for p, _ in ail.outputs] == ["fcs/left-aileron-pos-norm",
                                                                   "fcs/right-aileron-pos-norm"]
    (_, g_left), (_, g_right) = ail.outputs
    assert g_left == 1.0 and g_right < 0
    for pos in (ail.lower, ail.upper):
        assert T38_LEFT[0] - 1e-9 <= g_left * pos <= T38_LEFT[1] + 1e-9
        assert T38_RIGHT[0] - 1e-9 <= g_right * pos <= T38_RIGHT[1] + 1e-9


def test_t38_pass_through_drives_both_ailerons_and_every_engine(t38):
    plant = JSBSimPlant(t38, "FC2", 100.0)
    plant.reset()
    ail = _surface(t38, "aileron")
    (left, _), (right, g_right) = ail.outputs
    plant.apply(np.array([0.2, 0.0, 0.0]))
    throttles = []
    for _ in range(300):          # 3 s: the roll slows the aircraft, the autothrottle answers
        plant.advance(0.01)
        throttles.append([plant.fdm[f"fcs/throttle-cmd-norm[{i}]"] for i in range(2)])
    assert plant.fdm[left] == pytest.approx(plant.trim_u[0] + 0.2, abs=1e-9)
    assert plant.fdm[right] == pytest.approx(g_right * plant.fdm[left], abs=1e-9)
    throttles = np.array(throttles)
    np.testing.assert_array_equal(throttles[:, 0], throttles[:, 1])
    assert np.ptp(throttles[:, 1]) > 1e-3


def test_t38_flies_its_fig1_at_fc2_within_the_papers_e_m_under_the_default_law(t38, cli, tmp_path):
    rc, out, err = cli("fly", "--aircraft", t38.directory, "--maneuver", t38.directory / "maneuvers" / "fig1-FC2.toml",
                       "--no-plots", "--out", tmp_path / "r")
    assert rc == 0, err
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["surface_units"] == ["norm", "norm", "norm"]
    assert all(e <= m for e, m in zip(s["e_max_deg"], (0.26, 0.11, 0.013))), s["e_max_deg"]
    # the printed u_max and the controls figure in the surfaces' own units, not degrees of them
    printed = re.search(r"u_max da \(norm\)\s+(\S+)", out)
    assert printed and float(printed.group(1)) == pytest.approx(math.radians(s["u_max_deg"][0]), abs=1e-4)
    run = Run(tmp_path / "r")
    # the time series holds a normalised surface in its own units, named so; the positions stay within
    # the limits the summary gives in degrees of those units
    for (command, position, label, factor), (lower, upper) in zip(surface_panels(run), s["surface_limit_deg"]):
        assert command.endswith("_norm") and position.endswith("_pos_norm") and label.endswith("(normalised)")
        assert factor == pytest.approx(math.pi / 180.0)
        assert lower * factor - 1e-9 <= run[position].min() and run[position].max() <= upper * factor + 1e-9
    assert not any(c in run.columns for c in ("da_deg", "da_pos_deg", "de_deg"))
    # the column is the law's u in norm (sampled at 100 Hz: its peak within 5 % of the summary's)
    assert np.max(np.abs(run["da_norm"])) == pytest.approx(math.radians(s["u_max_deg"][0]), rel=0.05)


@pytest.fixture(scope="module")
def t38_both(tmp_path_factory):
    """The T-38 onboarded at the default FC1 and FC2, from a small sample: the law starts from FC1's set."""
    from jsbadapt.cli import main
    out = tmp_path_factory.mktemp("onboard") / "T38"
    assert main(["onboard", "T38", "--samples", "600", "--out", str(out)]) == 0
    return load_aircraft(str(out))


def test_t38_fig3_at_fc2_tracks_under_the_default_law_as_its_estimates_meet_their_ceilings(t38_both, cli, tmp_path):
    # from 10 % of FC1's set, l_delta_r's estimate reaches its projection ceiling within 0.5 s; the
    # identifier's update projected for wuh alone let l_p's run away (measured: e_max 3.0, 0.22,
    # 0.72 deg in the first 1.5 s, B singular at 3.1 s on the 3,000-sample set; 0.023, 0.023, 0.021 now)
    rc, out, err = cli("fly", "--aircraft", t38_both.directory, "--fc", "FC2", "--maneuver",
                       t38_both.directory / "maneuvers" / "fig3-FC2.toml", "--duration", "1.5", "--no-plots",
                       "--out", tmp_path / "r")
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert rc == 0 and s["adaptation"] == "ls" and max(s["e_max_deg"]) < 0.05, (err, s["e_max_deg"])


def test_t38_s_weak_rudder_geared_within_the_cap_flies_turbulence_without_rolling(t38_both, monkeypatch):
    # the T-38's rudder (0.51 per unit, normalised) under the sideslip loop's fixed 15 rad/s was
    # geared at about 440 rad per rad below the knee: turbulence held it at its rate limit and its roll
    # coupling rolled the aircraft (measured with the knee kept, seeds 1-6: roll 0.58-0.99 deg without
    # the cap, 0.06-0.17 with). The knee the noise narrows (the rule's) takes part of the noise off
    # that gearing too: uncapped, roll 0.25 deg against 0.97 with the knee kept (measured)
    import jsbadapt
    from jsbadapt import law

    def roll(cap, sigmas=0.0):
        monkeypatch.setattr(law, "SIDESLIP_GEARING", cap)
        monkeypatch.setattr(law, "KNEE_NOISE_SIGMAS", sigmas)
        f = jsbadapt.fly(aircraft=str(t38_both.directory), maneuver="fig1-FC1", rate=100.0, plots=False,
                         turbulence="light", turbulence_seed=1, sensor_noise=(0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05),
                         sensor_delay=0.01)
        assert not f.diverged and f.case.law.c22[2] == pytest.approx(min(15.0, math.sqrt(cap * 0.51)), rel=0.05)
        return f.summary["e_max_deg"][0]

    rule, gearing = law.KNEE_NOISE_SIGMAS, law.SIDESLIP_GEARING
    flown = {"capped": roll(gearing), "uncapped": roll(math.inf), "the rule's": roll(gearing, rule),
             "uncapped, the rule's knee": roll(math.inf, rule)}
    assert flown["capped"] < 0.25 and flown["uncapped"] > 0.5 and flown["the rule's"] < 0.25, flown
    assert flown["uncapped, the rule's knee"] < 0.5 * flown["uncapped"], flown


def test_a_rad_aircraft_is_drawn_in_degrees(cli, tmp_path):
    rc, out, err = cli("fly", "--plant", "surrogate", "--duration", "0.5", "--no-plots", "--out", tmp_path / "r")
    assert rc == 0, err
    assert [(command, position, label, factor) for command, position, label, factor
            in surface_panels(Run(tmp_path / "r"))] == \
        [("da_deg", "da_pos_deg", "aileron da (deg)", 1.0), ("dr_deg", "dr_pos_deg", "rudder dr (deg)", 1.0),
         ("de_deg", "de_pos_deg", "elevator de (deg)", 1.0)]


@pytest.fixture(scope="module")
def f15_aircraft(tmp_path_factory):
    """The F-15's aircraft file as the onboarding reads the model (no trim or identification)."""
    r = read_model("f15")
    d = tmp_path_factory.mktemp("f15") / "f15"
    d.mkdir()
    (d / "aircraft.toml").write_text(aircraft_text(r, "f15", {"FC1": (0.9, 20000.0)}, "test"))
    return load_aircraft(str(d))


@pytest.mark.parametrize("model,tag", [("737", "input"), ("global5000", "output")])
def test_the_pass_through_drops_the_stock_models_sockets_and_logs(tmp_path, model, tag):
    # the stock 737 listens on TCP and UDP ports 5137 and 5139, the Global 5000 logs a CSV at 60 Hz
    import xml.etree.ElementTree as ET
    from jsbadapt.passthrough import _source_model_file, derived_xml
    d = tmp_path / model
    d.mkdir()
    (d / "aircraft.toml").write_text(aircraft_text(read_model(model), model, {"FC1": (0.9, 20000.0)}, "test"))
    ac = load_aircraft(str(d))
    assert ET.parse(_source_model_file(ac)).getroot().find(tag) is not None
    root = ET.fromstring(derived_xml(ac))
    assert root.find("input") is None and root.find("output") is None


def test_a_constant_the_model_declares_already_takes_the_aircraft_files_value(tmp_path):
    # the Concorde's FCS declares fcs/aileron-surface, the property its aerodynamics reads: a second
    # declaration would be ignored by JSBSim, its value with it
    from jsbadapt.passthrough import new_fdm
    d = tmp_path / "Concorde"
    d.mkdir()
    text = aircraft_text(read_model("Concorde"), "Concorde", {"FC1": (0.9, 20000.0)}, "test")
    assert '"fcs/aileron-surface" = 0.0' in text
    (d / "aircraft.toml").write_text(text.replace('"fcs/aileron-surface" = 0.0', '"fcs/aileron-surface" = 0.25'))
    assert new_fdm(load_aircraft(str(d)), 0.001)["fcs/aileron-surface"] == 0.25


def test_f15_elevator_limits_and_rates_are_asymmetric_as_the_model(f15_aircraft):
    de = _surface(f15_aircraft, "elevator")
    # f15.xml: aerosurface_scale range -26 to 15 deg (gain 0.01745), after a kinematic of 0.6 s full travel
    assert (de.lower, de.upper) == pytest.approx((-26 * 0.01745, 15 * 0.01745), rel=1e-9)
    assert (de.rate_decr, de.rate_incr) == pytest.approx((26 * 0.01745 / 0.3, 15 * 0.01745 / 0.3), rel=1e-9)


@pytest.mark.parametrize("direction", [-1, 1])
def test_f15_pass_through_elevator_moves_at_its_rate_to_its_limit(f15_aircraft, direction):
    plant = JSBSimPlant(f15_aircraft, "FC1", 1000.0)
    plant.reset()
    de = _surface(f15_aircraft, "elevator")
    start = plant.surface_positions()[2]
    plant.apply(np.array([0.0, 0.0, direction * 2.0]))
    plant.advance(0.001)
    for _ in range(9):
        plant.advance(0.001)
    rate = de.rate_incr if direction > 0 else de.rate_decr
    assert plant.surface_positions()[2] - start == pytest.approx(direction * 0.01 * rate, rel=1e-6)
    for _ in range(1000):
        plant.advance(0.001)
    assert plant.surface_positions()[2] == pytest.approx(de.upper if direction > 0 else de.lower, rel=1e-12)


def test_signs_the_sets_disagree_on_are_refused(f16_sets):
    flipped = f16_sets["FC2"].wu.copy()
    flipped[6] = -flipped[6]            # n_delta_r
    signs, why = control_signs({"FC1": f16_sets["FC1"], "FC2": replace(f16_sets["FC2"], wu=flipped)})
    assert signs is None and "disagree on the sign of n_delta_r" in why


def test_a_cross_derivatives_sign_the_sets_disagree_on_is_left_out_and_the_rest_kept(f16_sets, f16):
    flipped = f16_sets["FC2"].wu.copy()
    flipped[4] = -flipped[4]            # n_delta_a
    signs, why = control_signs({"FC1": f16_sets["FC1"], "FC2": replace(f16_sets["FC2"], wu=flipped)})
    assert signs == {k: f16.control_signs[k] for k in CONTROL_SIGN_NAMES if k != "n_delta_a"}
    assert "disagree on the sign of n_delta_a" in why


def test_signs_of_the_sets_are_kept(f16_sets, f16):
    signs, why = control_signs(f16_sets)
    assert why == "" and signs == {k: f16.control_signs[k] for k in CONTROL_SIGN_NAMES}


def test_control_signs_the_reference_set_contradicts_are_bad_input(f16, tmp_path, cli):
    d = tmp_path / "f16-wrong"
    shutil.copytree(f16.directory, d)
    text = (d / "aircraft.toml").read_text()
    (d / "aircraft.toml").write_text(text.replace("m_delta_e = -1", "m_delta_e = 1"))
    rc, out, err = cli("fly", "--aircraft", d, "--no-plots", "--out", tmp_path / "r")
    assert rc == 2 and one_line(err) and "[control_signs] m_delta_e = +1 but the identified m_delta_e is -15.7" in err


def test_an_aircraft_without_fc1_starts_from_its_first_condition(f16, tmp_path):
    d = tmp_path / "f16-renamed"
    shutil.copytree(f16.directory, d)
    text = (d / "aircraft.toml").read_text().replace("[flight_condition.FC1]", "[flight_condition.HIGH]")
    (d / "aircraft.toml").write_text(text)
    (d / "FC1.toml").rename(d / "HIGH.toml")
    p = prepare(Case(aircraft=str(d), fc="FC2", maneuver="f16-fig2"))
    assert p.extra["initial_wu_reference"] == "f16 HIGH"
    assert load_aircraft(str(d)).reference_fc == "HIGH"


def test_a_derived_property_with_a_gain(f16, tmp_path):
    d = tmp_path / "f16-gain"
    shutil.copytree(f16.directory, d)
    text = (d / "aircraft.toml").read_text().replace(
        '"fcs/flaperon-mix-rad" = 0.0', '"fcs/flaperon-mix-rad" = { source = "fcs/aileron-pos-rad", gain = -2.5 }')
    (d / "aircraft.toml").write_text(text)
    plant = JSBSimPlant(load_aircraft(str(d)), "FC1", 1000.0)
    plant.reset()
    plant.apply(np.array([math.radians(3.0), 0.0, 0.0]))
    for _ in range(100):
        plant.advance(0.001)
    assert plant.fdm["fcs/flaperon-mix-rad"] == pytest.approx(-2.5 * plant.fdm["fcs/aileron-pos-rad"], abs=1e-12)
    assert abs(plant.fdm["fcs/aileron-pos-rad"]) > 0.04


@pytest.mark.parametrize("argv, message", [
    (["onboard", "no-such-model"], "unknown JSBSim model 'no-such-model'"),
    (["onboard", "f16", "--fc", "FC1=fast"], "--fc 'FC1=fast': NAME=MACH@ALT_FT"),
    (["onboard", "f16", "--rate-limits", "80,120"], "--rate-limits: three rates"),
    (["onboard", "f16", "--tune-command-filter", "-1"], "--tune-command-filter: a non-negative number of seconds"),
])
def test_onboard_bad_input_is_one_line(cli, tmp_path, argv, message):
    rc, out, err = cli(*argv, "--out", tmp_path / "ac")
    assert rc == 2 and one_line(err) and message in err, err
    assert not (tmp_path / "ac").exists()


def test_a_model_jsbsim_itself_cannot_initialise_is_bad_input(cli, tmp_path):
    rc, out, err = cli("onboard", "f104", "--out", tmp_path / "ac")
    # JSBSim writes its own complaint to stderr before it: the last line is ours
    assert rc == 2 and "aircraft 'ac': JSBSim fails to initialise the model" in err.splitlines()[-1], err


def test_read_model_refuses_a_model_without_a_roll_control(tmp_path):
    d = tmp_path / "noroll"
    d.mkdir()
    text = (Path(read_model("A4").path)).read_text().replace("left-aileron-pos-rad", "left-flap-pos-rad")
    (d / "noroll.xml").write_text(text)
    with pytest.raises(InputError, match="noroll: its aerodynamics reads no aileron position the FCS writes"):
        read_model(str(d))


def test_f4n_whose_fcs_lives_in_system_files_flies_through_the_pass_through(tmp_path):
    """The F-4N's Roll, Pitch and Yaw channels live in the stock systems/FCS-*.xml: they are inlined
    without those channels, the actuators in their place."""
    import xml.etree.ElementTree as ET
    from jsbadapt.passthrough import derived_xml
    r = read_model("F4N")
    assert r.remove_channels == ["Pitch", "Roll", "Yaw"]
    d = tmp_path / "F4N"
    d.mkdir()
    (d / "aircraft.toml").write_text(aircraft_text(r, "F4N", {"FC1": (0.9, 20000.0)}, "test"))
    ac = load_aircraft(str(d))
    root = ET.fromstring(derived_xml(ac))
    names = [ch.get("name") for el in root if el.tag in ("system", "flight_control") for ch in el.findall("channel")]
    assert not {"Roll", "Pitch", "Yaw"} & set(names) and "jsbadapt pass-through" in names
    assert {el.get("name") for el in root.findall("system") if not el.get("file")} == {"FCS-roll", "FCS-pitch", "FCS-yaw"}
    plant = JSBSimPlant(ac, "FC1", 1000.0)
    plant.reset()
    plant.apply(np.array([math.radians(5.0), 0.0, 0.0]))
    for _ in range(200):
        plant.advance(0.001)
    assert plant.fdm["fcs/left-aileron-pos-rad"] == pytest.approx(plant.trim_u[0] + math.radians(5.0), abs=1e-9)


def test_an_aircraft_names_where_identification_samples(f16, tmp_path):
    from jsbadapt.identification import JSBSimEvaluator, sample_states
    d = tmp_path / "f16-slow"
    shutil.copytree(f16.directory, d)
    with open(d / "aircraft.toml", "a") as f:
        f.write("\n[identification]\np_deg_s = 90.0\ntheta_deg = [-10.0, 20.0]\n")
    ev = JSBSimEvaluator(load_aircraft(str(d)), "FC1")
    x, _ = sample_states(500, ev.k, ev.limits, ev.trim_u, 0, ev.envelope)
    assert np.max(np.abs(x[:, 0])) <= math.radians(90.0) < 1.05 * np.max(np.abs(x[:, 0]))
    assert math.radians(-10.0) <= x[:, 6].min() and x[:, 6].max() <= math.radians(20.0)


def _scripted_sizing(f16, tmp_path, monkeypatch, flights):
    """size_maneuver on a copy of the F-16 with the sizing flights scripted: ``flights`` a function
    of the flight's number, its pitch target (deg) and poles' scale, giving (e_max over e_m, the
    elevator's share at its travel, ground contact). Returns what it sized and each flight's
    (pitch target, poles' scale)."""
    import jsbadapt.runner
    from jsbadapt.maneuvers import aircraft_maneuver_dir, load
    from jsbadapt.onboarding import FIG_REFERENCE, PAPER_POLES, size_maneuver
    aircraft = tmp_path / "f16"
    shutil.copytree(f16.directory, aircraft)
    aircraft_maneuver_dir(aircraft).mkdir(exist_ok=True)
    flown = []

    def fly(case):
        m = load(case.maneuver)
        pitch, scale = m.segments[0][1][1], m.command_poles[0].real / PAPER_POLES[0].real
        over, held, ground = flights(len(flown), pitch, scale)
        flown.append((pitch, scale))
        return None, {"diverged": ground, "reason": "ground contact" if ground else "",
                      "e_max_deg": [over * e for e in FIG_REFERENCE["fig1"]["e_max_deg"]],
                      "saturation": {"position": [0.0, 0.0, held], "rate": [0.0] * 3}}
    monkeypatch.setattr(jsbadapt.runner, "fly", fly)
    return size_maneuver(aircraft, "fig3", "FC1", 1.0, "f16", "test"), flown


def test_the_sizing_shrinks_a_held_pitch_target_only_once_slower_poles_are_spent(f16, tmp_path, monkeypatch):
    from jsbadapt.onboarding import SHRINKS, SLOWDOWNS, SLOWER, SMALLER
    # never within e_m, the elevator held throughout: five slowdowns, then five shrinks at the
    # nearest flight's poles (the third: 1.5 x e_m, the others 2 x), and the nearest kept
    sized, flown = _scripted_sizing(f16, tmp_path, monkeypatch, lambda n, pitch, scale: (1.5 if n == 2 else 2.0, 0.3, False))
    assert len(flown) == 1 + SLOWDOWNS + SHRINKS
    assert [p for p, _ in flown[:SLOWDOWNS + 1]] == [40.0] * (SLOWDOWNS + 1)
    assert [s for _, s in flown[SLOWDOWNS + 1:]] == pytest.approx([SLOWER ** 2] * SHRINKS, rel=1e-3)
    assert [p for p, _ in flown[SLOWDOWNS + 1:]] == pytest.approx([40.0 * SMALLER ** k for k in range(1, SHRINKS + 1)], rel=1e-3)
    assert sized.pitch_scale == 1.0 and sized.pole_scale == pytest.approx(SLOWER ** 2) and not sized.ground_cut
    # the elevator not held at the nearest: no shrink
    sized, flown = _scripted_sizing(f16, tmp_path / "b", monkeypatch, lambda n, pitch, scale: (2.0, 0.005, False))
    assert len(flown) == 1 + SLOWDOWNS and sized.pitch_scale == 1.0
    # the first shrink frees the elevator but does not fly: it stops there, the shrunk flight kept as the nearest
    sized, flown = _scripted_sizing(f16, tmp_path / "c", monkeypatch,
                                    lambda n, pitch, scale: (2.0 if pitch == 40.0 else 1.2, 0.3 if pitch == 40.0 else 0.0, False))
    assert len(flown) == 2 + SLOWDOWNS and sized.pitch_scale == pytest.approx(SMALLER)
    text = (tmp_path / "c" / "f16" / "maneuvers" / "fig3-FC1.toml").read_text()
    assert "at the paper's the elevator sat at its travel" in text and "not this one's" in text
    # a ground contact while shrinking ends the search, and says so
    sized, flown = _scripted_sizing(f16, tmp_path / "d", monkeypatch,
                                    lambda n, pitch, scale: (2.0, 0.3, n == SLOWDOWNS + 2))
    assert len(flown) == SLOWDOWNS + 3 and sized.ground_cut


def test_a_pitch_target_the_elevator_cannot_hold_is_made_smaller_until_it_flies(tmp_path):
    # the A320 at M 0.9, 20,000 ft: Fig. 3's 40 deg climb holds its elevator at its travel whatever
    # the poles (measured at the paper's target, poles slowed five times: theta e_max 3.6 deg); the
    # sizing shrinks the target instead, and writes what it did into the maneuver
    import jsbadapt
    from jsbadapt.maneuvers import aircraft_maneuvers
    from jsbadapt.onboarding import FIG_TARGETS, flies
    got = jsbadapt.onboard("A320", out=tmp_path / "A320", fc=["FC1=0.9@20000"], samples=600)
    sized = got.maneuvers[("fig3", "FC1")]
    assert sized.pitch_scale < 1.0 and flies(sized.flight)
    maneuver = tomllib.loads(aircraft_maneuvers(tmp_path / "A320")["fig3-FC1"].read_text())
    theta = maneuver["segment"][0]["target_deg"][1]
    assert theta == pytest.approx(FIG_TARGETS["fig3"][1][1] * sized.pitch_scale, rel=1e-3)
    assert "its pitch target" in maneuver["description"] and "the elevator sat at its travel" in maneuver["description"]
    assert "pitch target x" in got.table()


def test_a_sea_level_condition_whose_fig1_meets_the_ground_is_trimmed_higher(tmp_path):
    # the F-15 rolls slowly (full aileron holds 76 deg/s at M 0.7): at sea level fig1's 10 deg pull,
    # held through the roll, dives it into the ground at the poles its authority allows
    import jsbadapt
    from jsbadapt.onboarding import grounded
    got = jsbadapt.onboard("f15", out=tmp_path / "f15", fc=["FC2=0.7@0"], samples=600)
    fc = got.aircraft.flight_conditions["FC2"]
    assert fc.altitude_ft > 0.0
    flown = got.maneuvers[("fig1", "FC2")].flight
    assert not grounded(flown) and got.sets["FC2"].fc.altitude_ft == fc.altitude_ft
    text = (tmp_path / "f15" / "aircraft.toml").read_text()
    assert "met the ground at 0" in text


def test_a_stock_name_is_the_stock_model_beside_a_folder_of_that_name_without_one(tmp_path, monkeypatch):
    # an onboarded aircraft's folder named as the model holds aircraft.toml, not T38.xml
    from jsbadapt.onboarding import model_file
    (tmp_path / "T38").mkdir()
    (tmp_path / "T38" / "aircraft.toml").write_text("name = 'T38'\n")
    monkeypatch.chdir(tmp_path)
    path, name, folder = model_file("T38")
    assert name == "T38" and folder is None and path.is_file() and path.parent.parent.name == "aircraft"


def test_a_model_that_reads_its_altitude_keeps_its_sea_level_air_unraised(f16, tmp_path):
    """A model that reads position/h-sl-ft (the F-16 copy of tests/aircraft_copies.py) is written a
    sea-level condition whose air stays where it is (turbulence_height_ft = its altitude); the
    stock F-16, which reads none, gets no such key."""
    import aircraft_copies
    folder = aircraft_copies.reading_altitude(f16, tmp_path)
    r = read_model(str(folder / "f16"))
    assert r.reads_altitude == ("f16.xml reads position/h-sl-ft",)
    text = aircraft_text(r, "f16-altitude", {"FC1": (0.9, 20000.0), "FC2": (0.7, 0.0)}, "test")
    fc2 = tomllib.loads(text)["flight_condition"]["FC2"]
    assert fc2["terrain_elevation_ft"] == -2000.0 and fc2["turbulence_height_ft"] == 0.0
    assert "turbulence_height_ft" not in tomllib.loads(text)["flight_condition"]["FC1"]
    assert "turbulence_height_ft" not in aircraft_text(read_model("f16"), "f16", {"FC2": (0.7, 0.0)}, "test")
