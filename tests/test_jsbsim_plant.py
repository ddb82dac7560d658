"""The law flying the real JSBSim F-16 through the pass-through FCS."""

import json
import math
import shutil
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from jsbadapt.jsbsim_plant import JSBSimPlant
from jsbadapt.passthrough import derived_xml


def test_no_fly_by_wire_path_is_left(f16):
    fcs = ET.fromstring(derived_xml(f16)).find("flight_control")
    names = [ch.get("name") for ch in fcs.findall("channel")]
    assert not {"Roll", "Pitch", "Yaw"} & set(names)
    assert not fcs.findall(".//pid"), "a PID (roll-rate, g-load or yaw damper) survived"
    outputs = [el.text.strip() for el in fcs.iter("output")]
    for s in f16.surfaces:
        assert outputs.count(s.position_property) == 1, f"{s.position_property} written by more than the actuator"


# sign of the aerodynamic moment a positive deflection makes (jsbadapt/data/aircraft/f16/aircraft.toml)
MOMENT = {"aileron": ("moments/l-aero-lbsft", +1), "rudder": ("moments/n-aero-lbsft", -1),
          "elevator": ("moments/m-aero-lbsft", -1)}


@pytest.mark.parametrize("i,name", list(enumerate(["aileron", "rudder", "elevator"])))
def test_each_surface_reads_the_commanded_deflection(f16, i, name):
    plant = JSBSimPlant(f16, "FC1", 1000.0)
    plant.reset()
    surface = f16.surfaces[i]
    prop, sign = MOMENT[name]
    moment0 = plant.fdm[prop]
    u = np.zeros(3)
    u[i] = math.radians(8.0)
    plant.apply(u)
    for _ in range(300):
        plant.advance(0.001)
    pos = plant.surface_positions()
    np.testing.assert_allclose(pos - plant.trim_u, u, atol=1e-9)
    assert sign * (plant.fdm[prop] - moment0) > 0
    # rate limited on the way: 8 deg takes 8 / rate s
    plant.reset()
    plant.apply(u)
    for _ in range(10):
        plant.advance(0.001)
    moved = plant.surface_positions()[i] - plant.trim_u[i]
    assert moved == pytest.approx(min(0.01 * surface.rate_incr, u[i]), rel=1e-6)
    # beyond the limit: held at the limit
    plant.reset()
    u[i] = 2 * surface.upper
    plant.apply(u)
    for _ in range(int(1000 * 3 * surface.upper / surface.rate_incr)):
        plant.advance(0.001)
    assert plant.surface_positions()[i] == pytest.approx(surface.upper, rel=1e-12)


CASES = [("f16-fig1", "FC1"), ("f16-fig2", "FC2"), ("paper-fig3", "FC2")]


@pytest.mark.parametrize("maneuver,fc", CASES)
def test_the_papers_law_flies_the_f16_maneuvers_with_its_defaults(cli, tmp_path, maneuver, fc):
    rc, out, err = cli("fly", "--adaptation", "lyapunov", "--maneuver", maneuver, "--out", tmp_path, "--no-plots")
    assert rc == 0, err
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["plant"] == "jsbsim" and s["fc"] == fc and not s["diverged"]
    assert s["rate_hz"] == 1000 and s["initial_wu_fraction"] == 0.5
    assert max(s["saturation"]["position"]) == 0 and max(s["saturation"]["rate"]) == 0
    assert max(s["final_error_deg"]) < 0.1
    paper = s["reference"]["e_max_deg"]
    assert all(e <= p for e, p in zip(s["e_max_deg"], paper)), (s["e_max_deg"], paper)
    assert "JSBSim default" in out


def test_papers_exact_fig1_tells_the_truth(cli, tmp_path, f16):
    # the paper's 360 deg roll at its own pace asks the F-16 for about 31 deg of aileron at FC1,
    # beyond its 21.5 (README): no law tracks it. The default law, hedged against the limits, flies
    # it through the saturation and reports the roll it could not make; unhedged, the run must say
    # it diverged, when and why
    rc, out, err = cli("fly", "--maneuver", "paper-fig1", "--initial-wu-fraction", "0.1", "--out", tmp_path / "h",
                       "--no-plots")
    s = json.loads((tmp_path / "h" / "summary.json").read_text())
    assert rc == 0 and not s["diverged"], err
    assert s["e_max_deg"][0] > 100 * s["reference"]["e_max_deg"][0]        # the roll it could not make
    assert s["saturation"]["position"][0] > 0.2                             # the aileron at its stop
    assert s["u_max_deg"][0] == pytest.approx(math.degrees(f16.surfaces[0].upper))   # commanded within it
    (tmp_path / "law.toml").write_text("ls_hedge_wn = 0.0\n")
    rc, out, err = cli("fly", "--maneuver", "paper-fig1", "--initial-wu-fraction", "0.1", "--out", tmp_path / "u",
                       "--no-plots", "--law", tmp_path / "law.toml")
    s = json.loads((tmp_path / "u" / "summary.json").read_text())
    rows = (tmp_path / "u" / "timeseries.csv").read_text().splitlines()
    last_t = float(rows[-1].split(",")[0])
    assert s["diverged"] and rc == 1 and s["reason"] and "diverged" in err, (rc, s["reason"], err)
    assert last_t <= s["diverged_at_s"] < 10.0 and s["sim_time_s"] == pytest.approx(last_t)
    assert s["u_max_deg"][0] > math.degrees(f16.surfaces[0].upper)      # it asked beyond the aileron


def test_untrimmable_flight_condition_is_bad_input(cli, tmp_path, f16):
    ac = tmp_path / "f16-fast"
    shutil.copytree(f16.directory, ac)
    with open(ac / "aircraft.toml", "a") as f:
        f.write("\n[flight_condition.M25]\nmach = 2.5\naltitude_ft = 0.0\nterrain_elevation_ft = -2000.0\n")
    for argv in (("fly", "--adaptation", "lyapunov", "--aircraft", ac, "--fc", "M25", "--out", tmp_path / "r"),
                 ("identify", "--aircraft", ac, "--fc", "M25", "--out", tmp_path / "p.toml")):
        rc, out, err = cli(*argv)
        assert rc == 2, err
        assert err.count("\n") == 1 and "cannot trim" in err and "M 2.5" in err, err


def test_runs_are_deterministic(cli, tmp_path):
    figures = []
    for run in ("a", "b"):
        rc, _, err = cli("fly", "--maneuver", "f16-fig1", "--duration", "3", "--out", tmp_path / run, "--no-plots")
        assert rc == 0, err
        s = json.loads((tmp_path / run / "summary.json").read_text())
        s.pop("wall_time_s"), s.pop("loop_wall_s")
        figures.append(s)
    assert figures[0] == figures[1]
    assert (tmp_path / "a" / "timeseries.csv").read_text() == (tmp_path / "b" / "timeseries.csv").read_text()


def test_the_reading_is_the_fdm_s_state_surfaces_speed_height_and_flight_channels(f16):
    from jsbadapt.jsbsim_plant import FLIGHT_CHANNELS, STATE_PROPERTIES
    from jsbadapt.record import READ_AGL, READ_SURFACES, READ_V, READ_WIDTH, READ_X
    plant = JSBSimPlant(f16, "FC1", 1000.0)
    plant.reset()
    plant.apply(np.radians([3.0, -2.0, 1.0]))
    for _ in range(50):
        reading = plant.advance(0.001)
    fdm = plant.fdm
    assert reading[READ_X:READ_X + 7] == tuple(fdm[p] for p in STATE_PROPERTIES)
    assert reading[READ_SURFACES:READ_SURFACES + 3] == tuple(fdm[s.position_property] for s in f16.surfaces)
    assert reading[READ_V] == fdm["velocities/vt-fps"]
    assert reading[READ_AGL] == pytest.approx(fdm["position/h-agl-ft"], abs=1e-6)
    assert reading[READ_WIDTH:] == tuple(fdm[p] for _, p in FLIGHT_CHANNELS)
    assert reading == plant.reading() and np.array_equal(plant.state(), reading[READ_X:READ_X + 7])


def test_the_plant_reads_the_fdm_now_when_it_was_run_around_advance(f16):
    from jsbadapt.jsbsim_plant import STATE_PROPERTIES
    plant = JSBSimPlant(f16, "FC1", 1000.0)
    plant.reset()
    plant.apply(np.radians([3.0, -2.0, 1.0]))
    plant.advance(0.001)
    fdm = plant.fdm
    for _ in range(50):         # the FDM driven by hand, not by advance()
        fdm.run()
    assert np.array_equal(plant.state(), [fdm[p] for p in STATE_PROPERTIES])
    assert np.array_equal(plant.surface_positions(), [fdm[s.position_property] for s in f16.surfaces])
    assert plant.V_fps() == fdm["velocities/vt-fps"]


def test_a_jsbsim_flight_records_every_reading_s_flight_channels(f16):
    from jsbadapt.case import Case
    from jsbadapt.jsbsim_plant import FLIGHT_CHANNELS
    from jsbadapt.record import READ_WIDTH
    from jsbadapt.runner import start
    flight, _ = start(Case(maneuver="f16-fig1", duration_s=0.05))
    readings = [flight.plant.reading()]
    while flight.step():        # each step but the last advances the plant
        readings.append(flight.plant.reading())
    result = flight.result()
    assert len(readings) == len(result.t) == 51
    assert list(result.flight) == [name for name, _ in FLIGHT_CHANNELS]
    assert np.array_equal(np.column_stack(list(result.flight.values())), np.array(readings)[:, READ_WIDTH:])


def _turbulence_jumps(plant):
    """The turbulence's east velocity's 10 ms differences over its own spread, 4 s at trim's commands."""
    plant.apply(np.zeros(3))
    east = []
    for _ in range(4000):
        plant.advance(0.001)
        east.append(plant.fdm["atmosphere/turb-east-fps"])
    east = np.array(east)
    return np.std(east[10:] - east[:-10]) / np.std(east)


def test_sea_level_air_over_lowered_terrain_meets_the_turbulence_of_its_height_above_the_ground(f16):
    """FC2 is sea-level air 2000 ft above the ground. JSBSim computes its MIL-F-8785C turbulence at
    the altitude above sea level (clipped at 10 ft), so the air is raised with the aircraft: the same
    air, and the turbulence's scale length that of 2000 ft (1750 ft), not of 10 ft (75 ft)."""
    plant = JSBSimPlant(f16, "FC2", 1000.0, turbulence="light", turbulence_seed=3)
    plant.reset()
    fdm = plant.fdm
    assert fdm["position/h-agl-ft"] == pytest.approx(2000.0)
    assert fdm["position/h-sl-ft"] == pytest.approx(2000.0)
    # the air raised is sea level's (ISA: 518.67 R, 2116.22 psf), the speed Mach 0.7 in it
    assert fdm["atmosphere/T-R"] == pytest.approx(518.67, rel=1e-6)
    assert fdm["atmosphere/P-psf"] == pytest.approx(2116.22, rel=1e-5)
    assert plant.trim["V_fps"] == pytest.approx(0.7 * fdm["atmosphere/a-fps"], rel=1e-9)
    # the lateral turbulence relaxes over about L_u / (2 V): its 10 ms differences are a small share
    # of it (measured over these 4 s: 0.21 at 2000 ft, L_u 1750 ft; 0.70 at 10 ft, L_u 75 ft)
    assert _turbulence_jumps(plant) < 0.3


def test_a_conditions_turbulence_height_puts_the_turbulence_of_that_height_in_its_air(f16_low_level):
    """``turbulence_height_ft = 0``: FC2's air and height above the ground as before, its turbulence
    the ground's (JSBSim's floor of 10 ft)."""
    from jsbadapt.aircraft import load_aircraft
    plant = JSBSimPlant(load_aircraft(f16_low_level), "FC2", 1000.0, turbulence="light", turbulence_seed=3)
    plant.reset()
    fdm = plant.fdm
    assert fdm["position/h-sl-ft"] == pytest.approx(0.0) and fdm["position/h-agl-ft"] == pytest.approx(2000.0)
    assert fdm["atmosphere/T-R"] == pytest.approx(518.67, rel=1e-6)
    assert _turbulence_jumps(plant) > 0.5


def test_a_condition_over_sea_level_terrain_is_flown_where_it_was(f16):
    """FC1 (20,000 ft over terrain at sea level) is not raised: JSBSim's own air and altitude."""
    assert f16.flight_condition("FC1").air_raised_ft == 0.0
    plant = JSBSimPlant(f16, "FC1", 1000.0)
    plant.reset()
    assert plant.fdm["position/h-sl-ft"] == 20000.0 and plant.fdm["atmosphere/delta-T"] == 0.0
    assert plant.fdm["atmosphere/P-sl-psf"] == pytest.approx(2116.22, rel=1e-5)


def test_the_air_lowered_for_the_turbulence_of_the_ground_keeps_its_altitudes_air(f16, tmp_path):
    """FC1 with ``turbulence_height_ft = 0``: the aircraft at 0 ft above sea level, 20,000 ft above
    the terrain, in the air of 20,000 ft (ISA: 447.42 R, 973.3 psf)."""
    import aircraft_copies
    from jsbadapt.aircraft import load_aircraft
    ac = load_aircraft(str(aircraft_copies.with_condition_key(f16, tmp_path, "FC1", "turbulence_height_ft = 0.0", "f16-low")))
    plant = JSBSimPlant(ac, "FC1", 1000.0)
    plant.reset()
    fdm = plant.fdm
    assert fdm["position/h-sl-ft"] == pytest.approx(0.0) and fdm["position/h-agl-ft"] == pytest.approx(20000.0)
    assert fdm["atmosphere/T-R"] == pytest.approx(447.415, rel=1e-5)
    assert fdm["atmosphere/P-psf"] == pytest.approx(973.28, rel=1e-4)


@pytest.mark.parametrize("line,message", [
    ("turbulence_height_ft = 36089.0", r"air moves only within the troposphere, with room for the maneuver's "
                                        r"climb \(to 30000 ft\)"),
    ("turbulence_height_ft = -5.0", "turbulence_height_ft"),
])
def test_a_turbulence_height_the_air_cannot_take_is_bad_input(f16, tmp_path, line, message):
    import aircraft_copies
    from jsbadapt.aircraft import load_aircraft
    from jsbadapt.errors import InputError
    folder = aircraft_copies.with_condition_key(f16, tmp_path, "FC1", line, "f16-bad")
    with pytest.raises(InputError, match=message):
        JSBSimPlant(load_aircraft(str(folder)), "FC1", 1000.0).reset()


def test_a_model_that_reads_its_altitude_is_not_flown_in_a_raised_air(f16, tmp_path):
    """A raised air would move what such a model reads (here position/h-sl-ft): refused, with the
    key that keeps the air; FC1, not raised, flies."""
    import aircraft_copies
    from jsbadapt.aircraft import load_aircraft
    from jsbadapt.errors import InputError
    ac = load_aircraft(str(aircraft_copies.reading_altitude(f16, tmp_path)))
    with pytest.raises(InputError, match=r"f16.xml reads position/h-sl-ft, which raising its air 2000 ft .* "
                                         r"set turbulence_height_ft = 0 in \[flight_condition.FC2\]"):
        JSBSimPlant(ac, "FC2", 1000.0).reset()
    JSBSimPlant(ac, "FC1", 1000.0).reset()
