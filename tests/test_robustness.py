"""Remark 1 (projection keeps Dh invertible) and the guards that stop a run with a clear reason."""

import csv
import json
import math
import shutil

import numpy as np
import pytest

from jsbadapt import maneuvers, model
from jsbadapt.errors import InputError
from jsbadapt.law import (LawConfig, control_constraints, dh_ratio_floor, hadamard_ratio, initial_state, law,
                          project_estimates)
from jsbadapt.outputs import output_set
from jsbadapt.kernels import departure_code, departure_reason
from jsbadapt.loop import RunOptions, simulate
from jsbadapt.surrogate import SurrogatePlant

SIGNS = {"l_delta_a": 1, "l_delta_r": 1, "m_delta_e": -1, "n_delta_a": 1, "n_delta_r": -1}
ENVELOPE = (math.radians(-6.0), math.radians(20.0))


def test_constrained_estimates_never_make_Dh_singular(f16_sets, rng):
    ref = f16_sets["FC1"].wu
    C = control_constraints(SIGNS, ENVELOPE, ref)
    k = f16_sets["FC1"].known
    x0 = np.array([0, 0, 0, k.alpha0, 0, 0, 0.0])
    sign = np.sign(np.linalg.det(model.D(x0, ref, k)))
    found = 0
    while found < 300:
        wu = rng.uniform(-5, 5, 7) * np.abs(ref)
        if np.any(C[:, :7] @ wu < C[:, 7]):
            continue
        found += 1
        for dal in np.linspace(*ENVELOPE, 7):
            x = np.array([0, 0, 0, k.alpha0 + dal, 0, 0, 0.0])
            Dh = model.D(x, wu, k)
            assert np.sign(np.linalg.det(Dh)) == sign      # the truth's sign throughout: never through zero
            assert hadamard_ratio(Dh) > 1e-5


def test_dh_ratio_floor_is_the_sets_least_ratio_and_a_corner_reaches_it(f16_sets, rng):
    # random points of the set (half of them pushed to its faces) never undercut the floor at any
    # dalpha of the envelope; the corner the floor names (the roll row on its aileron axis, n_delta_a
    # and its alpha term at their ceilings, n_delta_r at its margin) is inside and reaches it at
    # the envelope's widest dalpha; with a cross derivative's sign unknown there is no floor
    ref = f16_sets["FC1"].wu
    C = control_constraints(SIGNS, ENVELOPE, ref)
    k = f16_sets["FC1"].known
    floor = dh_ratio_floor(SIGNS, ENVELOPE, ref)
    assert 0.0 < floor < 0.1

    def ratio(wu, dal):
        return hadamard_ratio(model.D(np.array([0, 0, 0, k.alpha0 + dal, 0, 0, 0.0]), wu, k))
    found, least = 0, 1.0
    while found < 400:
        wu = rng.uniform(-5, 5, 7) * np.abs(ref)
        if found % 2:
            wu = np.where(rng.random(7) < 0.5, np.sign(wu) * np.where(rng.random(7) < 0.5, 5.0, 0.05) * np.abs(ref), wu)
        if not _inside(C, wu):
            continue
        found += 1
        least = min(least, min(ratio(wu, dal) for dal in np.linspace(*ENVELOPE, 9)))
    assert least >= floor - 1e-12
    wide = max(ENVELOPE, key=abs)
    corner = np.array([ref[0], 0.0, 0.0, ref[3], 5 * abs(ref[4]) * SIGNS["n_delta_a"],
                       5 * abs(ref[5]) * SIGNS["n_delta_a"] * np.sign(wide), 0.05 * ref[6]])
    assert _inside(C, corner)
    np.testing.assert_allclose(ratio(corner, wide), floor, rtol=1e-9)
    assert dh_ratio_floor({n: v for n, v in SIGNS.items() if n != "n_delta_a"}, ENVELOPE, ref) == 0.0


def test_dh_ratio_floor_is_the_roll_rows_corner_where_the_rudders_roll_turns_it_most(f16_sets):
    # l_delta_r's reference ten times the F-16's: the roll row (l_delta_a at its margin, l_delta_r
    # at its ceiling) turns further from its aileron axis than the yaw row can from its rudder axis;
    # with the yaw row on that axis (n_delta_a and its alpha term 0) Dh's ratio is the floor at
    # every dalpha of the envelope
    ref = f16_sets["FC1"].wu.copy()
    ref[2] *= 10.0
    k = f16_sets["FC1"].known
    floor = dh_ratio_floor(SIGNS, ENVELOPE, ref, margin=0.1, ceiling=3.0)
    corner = np.array([0.1 * ref[0], 0.0, 3.0 * abs(ref[2]) * SIGNS["l_delta_r"], ref[3], 0.0, 0.0, ref[6]])
    assert _inside(control_constraints(SIGNS, ENVELOPE, ref, margin=0.1, ceiling=3.0), corner)
    for dal in ENVELOPE:
        Dh = model.D(np.array([0, 0, 0, k.alpha0 + dal, 0, 0, 0.0]), corner, k)
        np.testing.assert_allclose(hadamard_ratio(Dh), floor, rtol=1e-9)


def test_the_least_squares_law_guards_dh_below_the_sets_floor_and_flies_what_the_guard_refused(f16_sets, tmp_path):
    # paper-fig3 at FC2, 100 Hz, light turbulence seed 20 with the noise (sensor seed 5) and
    # 10 ms delay: the first samples' estimates make a Dh of ratio 0.060, inside Remark 1's set;
    # guarded at 0.1 the flight stops there (0.09 s), guarded at half the set's floor it flies the 10 s
    import jsbadapt
    from jsbadapt.case import DH_FLOOR_SHARE, Case, prepare
    from jsbadapt.aircraft import load_aircraft
    floor = load_aircraft("f16").dh_ratio_floor(f16_sets["FC1"].wu)      # FC1: the F-16's reference condition
    assert prepare(Case(maneuver="paper-fig3", rate_hz=100.0)).law.dh_singular_tol == DH_FLOOR_SHARE * floor
    kw = dict(maneuver="paper-fig3", rate=100.0, turbulence="light", turbulence_seed=20, sensor_seed=5,
              sensor_noise=(0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05), sensor_delay=0.01, plots=False)
    flown = jsbadapt.fly(**kw)
    assert not flown.diverged and flown.columns["t"][-1] >= 9.99
    assert np.abs(flown.columns["e_phi_deg"]).max() < 3.0
    guard = tmp_path / "law.toml"
    guard.write_text("dh_singular_tol = 0.1\n")
    stopped = jsbadapt.fly(**kw, law=str(guard))
    assert stopped.diverged and stopped.diverged_at_s < 0.2 and "Dh is singular" in stopped.result.reason


def test_sign_pattern_that_admits_a_singular_Dh_is_refused(f16_sets):
    with pytest.raises(InputError, match="singular Dh"):
        control_constraints(dict(SIGNS, l_delta_r=-1), ENVELOPE, f16_sets["FC1"].wu)


def test_signs_without_a_cross_derivatives_hold_the_pitch_factor_and_leave_that_one_free(f16_sets, rng):
    # n_delta_a's sign unknown (the F-15's, poorly identified): no sign row on it, but m_delta_e is
    # still held from zero, so that factor of det Dh cannot vanish; every estimate under its ceiling
    ref = f16_sets["FC1"].wu
    partial = {n: v for n, v in SIGNS.items() if n != "n_delta_a"}
    C = control_constraints(partial, ENVELOPE, ref)
    for sign in (1.0, -1.0):            # either sign of n_delta_a and its alpha term, within the ceiling
        wu = ref.copy()
        wu[4:6] = sign * 2.0 * np.abs(ref[4:6])
        assert _inside(C, wu)
    wu = ref.copy()
    wu[3] = -0.01 * ref[3]              # m_delta_e past zero: outside, brought back to its margin
    assert not _inside(C, wu)
    xi = initial_state(wu, 1.0)
    for _ in range(10):
        project_estimates(xi, LawConfig(constraints=C).gains)
    assert np.sign(xi[19 + 3]) == np.sign(ref[3]) and abs(xi[19 + 3]) >= 0.05 * abs(ref[3]) - 1e-9


def _inside(C, wu):
    return bool(np.all(C[:, :7] @ wu >= C[:, 7] - 1e-12))


def test_every_control_estimate_is_held_within_its_ceiling_on_both_sides(f16_sets):
    # |wuh_i| <= ceiling |wu_ref_i|: the reference itself is inside, one entry at 1.02 x its ceiling
    # is outside on either side (a sign row refuses one side at most: the ceiling rows the other)
    ref = f16_sets["FC1"].wu
    C = control_constraints(SIGNS, ENVELOPE, ref, ceiling=5.0)
    assert _inside(C, ref)
    for i in range(7):
        for side in (1.0, -1.0):
            wu = ref.copy()
            wu[i] = side * 5.1 * abs(ref[i])
            assert not _inside(C, wu), (i, side)


def test_each_surfaces_own_effectiveness_is_held_its_margin_from_zero(f16_sets):
    # l_delta_a (with its alpha term, over the envelope), m_delta_e and n_delta_r keep their sign
    # and margin x |reference|: at 0.06 x the reference inside, at 0.04 x outside (margin 0.05)
    ref = f16_sets["FC1"].wu
    C = control_constraints(SIGNS, ENVELOPE, ref, margin=0.05)
    for i in (0, 3, 6):
        got = []
        for scale in (0.06, 0.04):
            wu = ref.copy()
            wu[i] = scale * ref[i]
            if i == 0:
                wu[1] = 0.0            # the effective l_delta_a is then l_delta_a over all the envelope
            got.append(_inside(C, wu))
        assert got == [True, False], i


def test_a_cross_derivative_of_the_wrong_sign_is_outside(f16_sets):
    # l_delta_r and the effective n_delta_a may reach zero but not cross it: at 0 inside, at -0.1 x
    # the reference (n_alpha_delta_a 0: n_delta_a over all the envelope) outside
    ref = f16_sets["FC1"].wu
    C = control_constraints(SIGNS, ENVELOPE, ref)
    for i in (2, 4):
        got = []
        for scale in (0.0, -0.1):
            wu = ref.copy()
            wu[i] = scale * ref[i]
            if i == 4:
                wu[5] = 0.0
            got.append(_inside(C, wu))
        assert got == [True, False], i


def test_signs_without_a_surfaces_own_derivative_are_refused(f16_sets):
    with pytest.raises(InputError, match="missing 'm_delta_e'"):
        control_constraints({n: v for n, v in SIGNS.items() if n != "m_delta_e"}, ENVELOPE, f16_sets["FC1"].wu)


def test_the_other_sign_pattern_that_admits_a_singular_Dh_is_refused(f16_sets):
    # l_delta_a n_delta_r and l_delta_r n_delta_a both positive (the test above: both negative):
    # det Dh's two roll-yaw terms can then cancel as well
    with pytest.raises(InputError, match="singular Dh"):
        control_constraints(dict(SIGNS, n_delta_r=1), ENVELOPE, f16_sets["FC1"].wu)


def test_projection_keeps_U2_from_rising_and_the_estimates_in_the_set(f16_sets):
    """A margin the paper's 10 % estimates violate: they start on the boundary, and the projection
    acts through the run; on the design model U2 must still never rise."""
    truth = f16_sets["FC1"]
    C = control_constraints(SIGNS, ENVELOPE, f16_sets["FC1"].wu, margin=0.09)
    cfg = LawConfig(constraints=C)
    xi0 = initial_state(f16_sets["FC1"].wu, 0.1)
    assert np.any(C[:, :7] @ xi0[19:] < C[:, 7])
    for _ in range(10):
        project_estimates(xi0, cfg.gains)
    r = simulate(SurrogatePlant(truth, design=True), maneuvers.load("paper-fig1"),
                 RunOptions(xi0=xi0, law=cfg, w_true=truth.w))
    assert not r.diverged, r.reason
    assert np.diff(r.U2).max() < 1e-6
    slack = r.xi[:, 19:] @ C[:, :7].T - C[:, 7]
    assert slack.min() > -1e-9
    assert np.sum(np.abs(slack) < 1e-6) > 10       # it was active


def test_guard_B_singular(cli, tmp_path):
    m = tmp_path / "bank.toml"
    m.write_text('name = "bank-95"\noutputs = "phi-theta-beta"\nduration_s = 8.0\n'
                 '[[segment]]\nstart_s = 0.0\ntarget_deg = [95.0, 0.0, 0.0]\n')
    rc, out, err = cli("fly", "--plant", "surrogate", "--fc", "FC2", "--maneuver", m, "--no-plots", "--out", tmp_path)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert rc == 1 and "B is singular (Hadamard ratio" in err and "< 0.1" in err
    assert max(s["u_max_deg"]) < 20, "stopped before commanding huge deflections"
    rows = (tmp_path / "timeseries.csv").read_text().splitlines()
    assert 80 < float(rows[-1].split(",")[6]) < 90     # phi when it stopped


def test_guard_Dh_singular(cli, tmp_path):
    # JSBSim at the law's 120 Hz: a whole loop step of command delay, which the plain law cannot fly
    rc, out, err = cli("fly", "--adaptation", "lyapunov", "--maneuver", "f16-fig1", "--rate", "120", "--fdm-rate", "120",
                       "--no-projection", "--no-plots", "--out", tmp_path)
    assert rc == 1 and "Dh is singular (Hadamard ratio" in err


def _dive_into_the_ground(cli, tmp_path, f16):
    """The F-16 from 60 ft above the terrain commanded 20 deg nose down: (rc, stderr)."""
    ac = tmp_path / "f16-low"
    shutil.copytree(f16.directory, ac)
    with open(ac / "aircraft.toml", "a") as f:
        f.write("\n[flight_condition.LOW]\nmach = 0.5\naltitude_ft = 60.0\n")
    m = tmp_path / "dive.toml"
    m.write_text('name = "dive"\noutputs = "phi-theta-beta"\nduration_s = 6.0\n'
                 '[[segment]]\nstart_s = 0.0\ntarget_deg = [0.0, -20.0, 0.0]\n')
    rc, out, err = cli("fly", "--adaptation", "lyapunov", "--aircraft", ac, "--fc", "LOW", "--maneuver", m, "--no-plots",
                       "--out", tmp_path / "r")
    return rc, err


def test_guard_ground_contact(cli, tmp_path, f16):
    rc, err = _dive_into_the_ground(cli, tmp_path, f16)
    assert rc == 1 and "ground contact" in err


def test_ground_contact_is_a_contact_points_not_only_the_centre_of_gravitys(cli, tmp_path, f16):
    # nose down, the ventral fins and radome meet the terrain first: measured, the contact at the
    # centre of gravity's 6.4 ft above it (at 0.006 ft when only the centre of gravity was checked)
    _dive_into_the_ground(cli, tmp_path, f16)
    with open(tmp_path / "r" / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert float(rows[-1]["h_ft"]) > 2.0


def test_guard_non_finite_state(f16_sets):
    ps = f16_sets["FC1"]
    x = np.array([np.nan, 0, 0, ps.known.alpha0, 0, 0, 0])
    with pytest.raises(FloatingPointError, match="non-finite"):
        law(x, initial_state(ps.wu, 0.5), np.zeros((3, 3)), output_set("phi-alpha-beta"), ps.known, LawConfig())


def test_turbulence_is_seeded_and_jsbsims_alone(cli, tmp_path):
    runs = {}
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        rc, _, err = cli("fly", "--maneuver", "f16-fig1", "--duration", "0.3", "--turbulence", "light",
                         "--turbulence-seed", seed, "--no-plots", "--out", tmp_path / name)
        runs[name] = (tmp_path / name / "timeseries.csv").read_text()
        s = json.loads((tmp_path / name / "summary.json").read_text())
        assert s["turbulence"] == "light" and s["turbulence_seed"] == seed
    assert runs["a"] == runs["b"] and runs["a"] != runs["c"]
    rc, _, quiet = cli("fly", "--maneuver", "f16-fig1", "--duration", "0.3", "--no-plots", "--out", tmp_path / "q")
    assert (tmp_path / "q" / "timeseries.csv").read_text() != runs["a"]
    rc, _, err = cli("fly", "--plant", "surrogate", "--turbulence", "light", "--no-plots", "--out", tmp_path / "s")
    assert rc == 2 and "turbulence, wind and gusts are JSBSim's" in err and err.count("\n") == 1


def test_command_filtered_law_keeps_its_lyapunov_function_through_saturation(f16, f16_sets):
    """The constraint-aware law: with the F-16's surface limits the paper's Fig. 1 saturates the
    aileron, yet the Lyapunov function of the compensated errors never rises on the design model."""
    truth = f16_sets["FC1"]
    limits = f16.limits()[1]        # symmetric on the F-16
    trim_u = np.radians(truth.trim_u_deg)
    cfg = LawConfig(command_filter=True, u_lower=-limits - trim_u, u_upper=limits - trim_u,
                    u_rate=f16.rate_limits()[1])
    r = simulate(SurrogatePlant(truth, design=True), maneuvers.load("paper-fig1").with_duration(2.0),
                 RunOptions(xi0=initial_state(truth.wu, 0.1, command_filter=True), law=cfg, w_true=truth.w))
    assert np.max(np.abs(r.u[:, 0] + trim_u[0])) == pytest.approx(limits[0], rel=1e-9)   # the aileron saturated
    assert np.diff(r.U2).max() < 1e-6
    assert np.all(np.abs(r.u + trim_u) <= limits * (1 + 1e-9))


def test_sensor_noise_and_delay_reach_the_law_not_the_record(cli, tmp_path):
    base = ["fly", "--plant", "surrogate", "--sampled", "--maneuver", "paper-fig3", "--duration", "2",
            "--no-plots", "--record-hz", "1000", "--initial-wu-fraction", "0.5"]
    figures = {}
    for name, extra in (("clean", []), ("delayed", ["--sensor-delay", "0.003"]),
                        ("noisy", ["--sensor-noise", "0.002", "--sensor-seed", "4"]),
                        ("noisy2", ["--sensor-noise", "0.002", "--sensor-seed", "4"])):
        rc, _, err = cli(*base, *extra, "--out", tmp_path / name)
        assert rc == 0, err
        figures[name] = json.loads((tmp_path / name / "summary.json").read_text())
        figures[name]["csv"] = (tmp_path / name / "timeseries.csv").read_text()
    assert figures["delayed"]["sensor_delay_s"] == 0.003
    assert figures["delayed"]["e_max_deg"][0] > 1.5 * figures["clean"]["e_max_deg"][0]
    assert figures["noisy"]["csv"] == figures["noisy2"]["csv"] != figures["clean"]["csv"]
    # the record holds the true state and error: e = y - yc of the recorded columns
    rows = figures["noisy"]["csv"].splitlines()
    head = rows[0].split(",")
    last = dict(zip(head, map(float, rows[-1].split(","))))
    assert last["e_phi_deg"] == pytest.approx(last["phi_deg"] - last["phi_c_deg"], abs=1e-6)
    rc, _, err = cli("fly", "--plant", "surrogate", "--sensor-noise", "0.01", "--no-plots", "--out", tmp_path / "c")
    assert rc == 2 and "need the law sampled" in err


def _Dh_ratios(run_dir, k):
    """The Hadamard ratio of Dh along a recorded run (its states and wu estimates)."""
    from jsbadapt.params import WU_NAMES
    rows = list(csv.DictReader(open(run_dir / "timeseries.csv")))
    ratios = []
    for r in rows:
        x = np.radians([float(r[c]) for c in ("p_deg_s", "q_deg_s", "r_deg_s", "alpha_deg", "beta_deg",
                                              "phi_deg", "theta_deg")])
        wu = np.array([float(r[f"{n}_hat"]) for n in WU_NAMES])
        ratios.append(hadamard_ratio(model.D(x, wu, k)))
    return np.array(ratios)


def test_without_projection_fast_adaptation_drives_Dh_singular_and_with_it_stays_bounded(cli, tmp_path, f16_sets):
    """paper-fig3 on JSBSim with a fast control-effectiveness adaptation (L3 = 0.001): the plain
    law's estimates walk Dh to singular; projected, the same case flies and Dh stays well clear."""
    base = ["fly", "--adaptation", "lyapunov", "--maneuver", "paper-fig3", "--L3", "0.001", "--no-plots",
            "--record-hz", "200"]
    rc, _, err = cli(*base, "--no-projection", "--out", tmp_path / "plain")
    assert rc == 1 and "Dh is singular (Hadamard ratio" in err
    rc, _, err = cli(*base, "--out", tmp_path / "projected")
    assert rc == 0, err
    s = json.loads((tmp_path / "projected" / "summary.json").read_text())
    assert s["projection"] and max(s["e_max_deg"]) < 0.05 and max(s["u_max_deg"]) < 6.0
    k = f16_sets["FC2"].known
    plain, projected = _Dh_ratios(tmp_path / "plain", k), _Dh_ratios(tmp_path / "projected", k)
    assert plain[-1] < 0.15 < plain[0]              # falling to the guard's 0.1 (its last record before)
    assert projected.min() > 0.5


def test_guard_departure(cli, tmp_path):
    m = tmp_path / "slip.toml"
    m.write_text('name = "too-far"\noutputs = "phi-alpha-beta"\nduration_s = 6.0\n'
                 '[[segment]]\nstart_s = 0.0\ntarget_deg = [0.0, 5.0, 35.0]\n')
    rc, out, err = cli("fly", "--plant", "surrogate", "--maneuver", m, "--no-plots", "--out", tmp_path)
    assert rc == 1 and "departure: |beta| = 30.0 deg > 30 deg" in err, err
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["diverged"] and 0 < s["diverged_at_s"] < 6
    # alpha's limit, on a state (a pull to 45 deg of alpha nears theta = 90 deg, where B is singular first)
    x = np.radians([0.0, 0.0, 0.0, 45.5, 0.0, 0.0, 10.0])
    code = departure_code(x)
    assert departure_reason(code, x) == "departure: |alpha| = 45.5 deg > 45 deg"
    assert departure_code(np.radians([0.0, 0.0, 0.0, 44.0, 29.0, 0.0, 10.0])) == 0
