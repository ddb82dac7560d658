"""The plants' surface path: what the law commands reaches the surfaces through actuators with
the aircraft's limits, and what the plants tell the law (state, trim constants) is the FDM's."""

import math

import numpy as np
import pytest

from jsbadapt import model
from jsbadapt.jsbsim_plant import STATE_PROPERTIES, Autothrottle, JSBSimPlant
from jsbadapt.surrogate import SurrogatePlant

DT = 1e-3
# an actuator unlike the F-16's symmetric ones: each surface's lower and upper limits (rad, from
# trim's side of zero) and decreasing and increasing rates (rad/s) all differ
LIMITS = np.array([[-0.30, -0.20, -0.40], [0.25, 0.35, 0.15]])
RATES = np.array([[0.5, 0.8, 0.3], [1.0, 0.4, 0.6]])


def limited(f16_sets, limits=LIMITS, rates=RATES):
    plant = SurrogatePlant(f16_sets["FC1"], limits_rad=limits, rate_limits_rad_s=rates)
    plant.reset()
    return plant


def test_the_limited_surrogates_surfaces_rise_at_their_increasing_rates(f16_sets):
    plant = limited(f16_sets)
    plant.apply(np.full(3, 1.0))             # beyond every upper limit: the rate limit binds first
    for _ in range(10):
        plant.advance(DT)
    # JSBSim's actuator: at most rate x dt a step towards the command
    np.testing.assert_allclose(plant.surface_positions() - plant.trim_u, 10 * DT * RATES[1], rtol=1e-9)


def test_the_limited_surrogates_surfaces_fall_at_their_decreasing_rates(f16_sets):
    plant = limited(f16_sets)
    plant.apply(np.full(3, -1.0))
    for _ in range(10):
        plant.advance(DT)
    np.testing.assert_allclose(plant.surface_positions() - plant.trim_u, -10 * DT * RATES[0], rtol=1e-9)


def test_the_limited_surrogates_surfaces_stop_at_their_upper_limits(f16_sets):
    plant = limited(f16_sets)
    plant.apply(np.full(3, 1.0))
    for _ in range(2000):                    # 2 s: every surface reaches its limit (0.35 / 0.4 s at most)
        plant.advance(DT)
    # the limits are absolute positions, trim included, as JSBSim's <clipto>
    np.testing.assert_allclose(plant.surface_positions(), LIMITS[1], rtol=1e-12)


def test_the_limited_surrogates_surfaces_stop_at_their_lower_limits(f16_sets):
    plant = limited(f16_sets)
    plant.apply(np.full(3, -1.0))
    for _ in range(3000):                    # 3 s: the slowest, 0.4 + 0.02 rad at 0.3 rad/s, takes 1.4 s
        plant.advance(DT)
    np.testing.assert_allclose(plant.surface_positions(), LIMITS[0], rtol=1e-12)


def test_symmetric_limits_are_the_same_both_ways(f16_sets):
    plant = limited(f16_sets, limits=LIMITS[1], rates=RATES[1])
    plant.apply(np.full(3, -1.0))
    for _ in range(3000):
        plant.advance(DT)
    np.testing.assert_allclose(plant.surface_positions(), -LIMITS[1], rtol=1e-12)


def test_a_limited_surrogate_within_its_limits_follows_its_command(f16_sets):
    plant = limited(f16_sets)
    u = np.array([3e-4, -2e-4, 1e-4])       # less than one step of travel on every surface
    plant.apply(u)
    plant.advance(DT)
    np.testing.assert_allclose(plant.surface_positions() - plant.trim_u, u, rtol=1e-12)


def test_reset_brings_the_limited_surrogate_back_to_trim(f16_sets):
    plant = limited(f16_sets)
    plant.apply(np.full(3, 1.0))
    for _ in range(50):
        plant.advance(DT)
    x = plant.reset()
    plant.advance(DT)                        # a command left over from before the reset would move a surface
    assert np.array_equal(plant.surface_positions(), plant.trim_u)
    np.testing.assert_allclose(x, model.trim_state(f16_sets["FC1"]), rtol=0, atol=0)


def test_the_ideal_surrogates_long_step_is_its_substeps(f16_sets):
    # advance(dt) integrates in substeps of max_step_s: one call of 10 ms is ten of 1 ms
    one, ten = SurrogatePlant(f16_sets["FC1"]), SurrogatePlant(f16_sets["FC1"])
    for p in (one, ten):
        p.reset()
        p.apply(np.array([0.05, -0.02, -0.03]))
    one.advance(10 * DT)
    for _ in range(10):
        ten.advance(DT)
    np.testing.assert_allclose(one.state(), ten.state(), rtol=1e-12, atol=1e-15)


@pytest.fixture(scope="module")
def jsbsim_f16(f16):
    plant = JSBSimPlant(f16, "FC1", 1000.0)
    plant.reset()
    return plant


def test_the_jsbsim_plants_state_is_the_fdms_in_the_papers_order(jsbsim_f16):
    # x = (p, q, r, alpha, beta, phi, theta), rad and rad/s (Eq. 28)
    names = ("velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec", "aero/alpha-rad",
             "aero/beta-rad", "attitude/phi-rad", "attitude/theta-rad")
    assert STATE_PROPERTIES == names
    jsbsim_f16.apply(np.array([0.02, 0.01, -0.01]))     # every state off zero
    for _ in range(200):
        jsbsim_f16.advance(DT)
    np.testing.assert_array_equal(jsbsim_f16.state(), [jsbsim_f16.fdm[n] for n in names])


def test_the_jsbsim_plants_inertia_ratios_are_the_papers(f16):
    # Eq. 28: i1 = (Iz - Iy) / Ix, i2 = (Iz - Ix) / Iy, i3 = (Iy - Ix) / Iz, of JSBSim's own inertia
    # at trim (the fuel burnt in flight changes it)
    plant = JSBSimPlant(f16, "FC1", 1000.0)
    plant.reset()
    ix, iy, iz = (plant.fdm[f"inertia/i{a}{a}-slugs_ft2"] for a in "xyz")
    k = plant.known()
    np.testing.assert_allclose([k.i1, k.i2, k.i3], [(iz - iy) / ix, (iz - ix) / iy, (iy - ix) / iz], rtol=1e-12)


def test_the_jsbsim_plants_trim_constants_are_the_trims(f16):
    plant = JSBSimPlant(f16, "FC1", 1000.0)
    plant.reset()
    k = plant.known()
    fdm = plant.fdm
    assert (k.alpha0, k.theta0) == (fdm["aero/alpha-rad"], fdm["attitude/theta-rad"])
    assert k.g0_V == pytest.approx(fdm["accelerations/gravity-ft_sec2"] / fdm["velocities/vt-fps"], rel=1e-12)
    # FC1 is Mach 0.9 at 20,000 ft (the paper's): 933 ft/s in the standard atmosphere
    assert fdm["velocities/vt-fps"] == pytest.approx(0.9 * 1036.9, rel=2e-3)


def test_the_jsbsim_plant_refuses_a_step_that_is_not_the_laws(jsbsim_f16):
    with pytest.raises(ValueError, match="1000 Hz"):
        jsbsim_f16.advance(2 * DT)


def test_the_jsbsim_plant_holds_level_flight_at_trim(f16):
    # trimmed: with the surfaces at their trim and the autothrottle on, half a second changes the
    # angles by less than a hundredth of a degree
    plant = JSBSimPlant(f16, "FC1", 1000.0)
    x0 = plant.reset()
    plant.apply(np.zeros(3))
    for _ in range(500):
        plant.advance(DT)
    assert np.max(np.abs(plant.state()[3:] - x0[3:])) < math.radians(0.01)


def test_the_jsbsim_plants_trim_is_straight_and_level(f16):
    # level: the flight path angle theta - alpha is 0 with the wings level and no sideslip; straight:
    # no rate about any axis
    plant = JSBSimPlant(f16, "FC1", 1000.0)
    p, q, r, alpha, beta, phi, theta = plant.reset()
    np.testing.assert_allclose([p, q, r, beta, phi, theta - alpha], 0.0, atol=math.radians(1e-3))


def test_the_jsbsim_plant_takes_the_laws_step_to_rounding(f16):
    # a step summed from its parts (the runner's t + dt - t) is the law's within rounding
    plant = JSBSimPlant(f16, "FC1", 1000.0)
    plant.reset()
    t0 = plant.fdm["simulation/sim-time-sec"]
    plant.advance(DT * (1 + 1e-12))
    assert plant.fdm["simulation/sim-time-sec"] - t0 == pytest.approx(DT, rel=1e-9)


def test_the_jsbsim_plant_refuses_half_the_laws_step(jsbsim_f16):
    with pytest.raises(ValueError, match="1000 Hz"):
        jsbsim_f16.advance(0.5 * DT)


@pytest.mark.parametrize("dt", [2 * DT, 0.5 * DT])
def test_the_jsbsim_plants_stepper_refuses_a_step_that_is_not_the_laws(jsbsim_f16, dt):
    # the loop's one call into the plant a step checks the step as advance() does
    with pytest.raises(ValueError, match="1000 Hz"):
        jsbsim_f16.stepper(dt)


def test_the_autothrottle_acts_at_its_own_rate(f16):
    # Autothrottle.RATE_HZ = 100: at a 1 kHz law the throttle command changes at most every tenth step
    plant = JSBSimPlant(f16, "FC1", 1000.0)
    plant.reset()
    plant.apply(np.array([0.0, 0.0, -0.02]))       # nose up: the aircraft slows, the autothrottle answers
    throttle = []
    for _ in range(200):
        plant.advance(DT)
        throttle.append(plant.fdm["fcs/throttle-cmd-norm"])
    changed = np.flatnonzero(np.diff(throttle)) + 1
    assert len(changed) > 5 and np.all(changed % 10 == changed[0] % 10)


def test_the_autothrottle_integrates_at_a_law_slower_than_its_rate(f16):
    # at a 40 Hz law (slower than the autothrottle's 100 Hz) it acts every law step, over the step
    plant = JSBSimPlant(f16, "FC1", 40.0)
    plant.reset()
    plant.apply(np.array([0.0, 0.0, -0.02]))
    for _ in range(20):
        plant.advance(1 / 40.0)
    assert plant.autothrottle.integral != 0.0


def test_a_late_gust_reaches_the_aircraft(f16):
    # the gust fires on the FDM step of its start, however many steps into the flight (500 here)
    from jsbadapt.jsbsim_plant import Gust
    plant = JSBSimPlant(f16, "FC1", 100.0, gust=Gust(30.0, start_s=0.5, rise_s=0.1, steady_s=0.1, fall_s=0.1))
    plant.reset()
    east = []
    for _ in range(70):
        plant.advance(0.01)
        east.append(plant.fdm["atmosphere/total-wind-east-fps"])
    assert max(east) == pytest.approx(30.0, rel=1e-6)


def test_a_realtime_flight_keeps_to_the_wall_clock(f16):
    # 0.3 s of flight paced to the wall clock: no sooner than 0.3 s, and without falling behind by
    # more than a loaded machine's second (JSBSim flies 0.3 s of the F-16 in about 0.05 s)
    import time
    plant = JSBSimPlant(f16, "FC1", 100.0, realtime=True)
    plant.reset()
    t0 = time.perf_counter()
    for _ in range(30):
        plant.advance(0.01)
    assert 0.3 <= time.perf_counter() - t0 < 1.3


def test_an_elevator_that_falls_slower_than_it_rises_falls_at_its_decreasing_rate(f16, tmp_path):
    import shutil

    from jsbadapt.aircraft import load_aircraft
    copy = tmp_path / "f16-slow-down"
    shutil.copytree(f16.directory, copy)
    toml = copy / "aircraft.toml"
    text = toml.read_text()
    assert text.count("rate_limit_deg_s = 60.0") == 1
    toml.write_text(text.replace("rate_limit_deg_s = 60.0", "rate_limit_deg_s = [30.0, 60.0]"))   # decreasing, increasing
    plant = JSBSimPlant(load_aircraft(copy), "FC1", 1000.0)
    plant.reset()
    plant.apply(np.array([0.0, 0.0, -0.2]))
    for _ in range(10):
        plant.advance(DT)
    assert plant.surface_positions()[2] - plant.trim_u[2] == pytest.approx(-10 * DT * math.radians(30.0), rel=1e-6)


@pytest.mark.parametrize("wind", [(1.0, 2.0), (1.0, 2.0, 3.0, 4.0)])
def test_a_wind_of_other_than_three_numbers_is_bad_input(f16, wind):
    from jsbadapt.errors import InputError
    with pytest.raises(InputError, match="three finite numbers"):
        JSBSimPlant(f16, "FC1", 1000.0, wind_ned_fps=wind)


def test_each_surface_is_commanded_from_its_own_trim(f16, monkeypatch):
    # the F-16 trims with aileron and rudder at zero, so a plant that added one surface's trim to
    # another's command would fly it unchanged: give the trim three distinct offsets
    from jsbadapt import jsbsim_plant
    trim_level = jsbsim_plant.trim_level
    offsets = np.radians([2.0, -3.0, 1.0])

    def offset_trim(fdm, aircraft, fc):
        trim = trim_level(fdm, aircraft, fc)
        return {**trim, "u0_rad": tuple(np.asarray(trim["u0_rad"]) + offsets)}

    monkeypatch.setattr(jsbsim_plant, "trim_level", offset_trim)
    plant = JSBSimPlant(f16, "FC1", 1000.0)
    plant.reset()
    u = np.radians([1.0, 0.5, -0.5])
    plant.apply(u)
    for _ in range(200):                     # 0.2 s: every surface is there at its rate limit
        plant.advance(DT)
    np.testing.assert_allclose(plant.surface_positions(), plant.trim_u + u, atol=1e-9)


def test_moderate_turbulence_is_twice_as_strong_as_light(f16):
    # MIL-F-8785C's Dryden model (JSBSim's turbulence type 3, "milspec"): above 2,000 ft its
    # intensities follow the exceedance probability, about twice for moderate (1e-3) what they are
    # for light (1e-2), and from one seed the same white noise drives both. Another of JSBSim's
    # models (Culp's, type 2) ignores the severity and gives both the same.
    light, moderate = _turbulence_rms(f16, "FC1", "light"), _turbulence_rms(f16, "FC1", "moderate")
    assert np.all(light > 0.5)               # ft/s: light turbulence at 20,000 ft is several ft/s
    assert np.all(moderate / light > 1.5) and np.all(moderate / light < 3.0)


def test_sea_level_turbulence_is_that_of_its_height_above_the_ground(f16):
    # the F-16's FC2 is sea-level air 2,000 ft above the ground: MIL-F-8785C's intensities there come
    # from its probability-of-exceedance table (JSBSim's FGWinds), light (1e-2) 6.96 ft/s and moderate
    # (1e-3) 9.73 at 2,000 ft, a ratio of 1.40; 10 ft above the ground, where JSBSim met it before the
    # air was raised, they scale with the wind at 20 ft (25.3 and 50.6 ft/s), a ratio of 2
    light, moderate = _turbulence_rms(f16, "FC2", "light"), _turbulence_rms(f16, "FC2", "moderate")
    assert np.all(light > 1.0)
    np.testing.assert_allclose(moderate / light, 9.725 / 6.9625, rtol=0.03)


def test_a_property_jsbsim_does_not_have_is_not_written(jsbsim_f16):
    from jsbadapt.jsbsim_plant import write_property
    with pytest.raises(RuntimeError, match="no property 'atmosphere/turbulence/milspec/windspeed_at_20ft_fps'"):
        write_property(jsbsim_f16.fdm, "atmosphere/turbulence/milspec/windspeed_at_20ft_fps", 25.3)


def _turbulence_rms(f16, fc, severity):
    """The rms of JSBSim's turbulence velocities (north, east, down; ft/s) over 5 s at ``fc``."""
    plant = JSBSimPlant(f16, fc, 1000.0, turbulence=severity, turbulence_seed=1)
    plant.reset()
    v = []
    for _ in range(5000):
        plant.advance(DT)
        v.append([plant.fdm[f"atmosphere/turb-{a}-fps"] for a in ("north", "east", "down")])
    return np.sqrt(np.mean(np.square(v), axis=0))


def test_a_gust_starts_on_its_fdm_step_whatever_the_laws_rate(f16):
    # a start in the middle of a 100 Hz law step (FDM step 206 of 1 kHz): the wind a law step later
    # is the one of a 1 kHz law, which fires it on that FDM step by itself
    from jsbadapt.jsbsim_plant import Gust
    wind = {}
    for rate, n in ((100.0, 21), (1000.0, 210)):
        plant = JSBSimPlant(f16, "FC1", rate, fdm_rate_hz=1000.0, gust=Gust(30.0, start_s=0.206, rise_s=0.1))
        plant.reset()
        for _ in range(n):
            plant.advance(1 / rate)
        wind[rate] = plant.fdm["atmosphere/total-wind-east-fps"]
    assert wind[100.0] > 0 and wind[100.0] == pytest.approx(wind[1000.0], rel=1e-9)


def test_each_autothrottle_update_integrates_the_speed_error_over_its_10_ms(f16):
    plant = JSBSimPlant(f16, "FC1", 1000.0)
    plant.reset()
    at = plant.autothrottle
    plant.apply(np.array([0.0, 0.0, -0.02]))
    updates = []
    for _ in range(100):
        V, before = plant.V_fps(), at.integral
        plant.advance(DT)
        if at.integral != before:
            updates.append((at.integral - before, (at.V_ref - V) / Autothrottle.RATE_HZ))
    assert len(updates) >= 5           # every tenth step, less the first (at trim: no error)
    np.testing.assert_allclose(*zip(*updates), rtol=1e-9)


def test_the_surrogates_step_is_the_ode_solution(f16_sets):
    # RK4 in 1 ms substeps against scipy's adaptive Runge-Kutta at a tolerance far below RK4's error
    from scipy.integrate import solve_ivp
    ps = f16_sets["FC1"]
    u = np.array([0.05, -0.03, -0.04])
    plant = SurrogatePlant(ps)
    x0 = plant.reset()
    plant.apply(u)
    plant.advance(0.2)
    ref = solve_ivp(lambda t, x: plant.xdot(x, u), (0.0, 0.2), x0, method="DOP853", rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(plant.state(), ref.y[:, -1], rtol=1e-8, atol=1e-10)
