"""The command line: outputs of the contract, and one clear line with exit code 2 on bad input."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from jsbadapt.aircraft import load_aircraft

GOOD_MANEUVER = """name = "short-roll"
outputs = "phi-alpha-beta"
duration_s = 1.0
[[segment]]
start_s = 0.0
target_deg = [30.0, 3.0, 0.0]
"""


def one_line(err):
    return err.count("\n") == 1 and err.startswith("jsbadapt") and "Traceback" not in err


@pytest.fixture
def param_text():
    return load_aircraft("f16").params_path("FC1").read_text()


def test_fly_surrogate_writes_summary_and_timeseries(cli, tmp_path):
    man = tmp_path / "m.toml"
    man.write_text(GOOD_MANEUVER)
    rc, out, err = cli("fly", "--plant", "surrogate", "--maneuver", man, "--out", tmp_path / "run", "--no-plots")
    assert rc == 0, err
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    for key in ("e_max_deg", "u_max_deg", "final_error_deg"):
        assert len(s[key]) == 3 and all(np.isfinite(s[key]))
    assert s["outputs"] == ["phi", "alpha", "beta"] and s["plant"] == "surrogate" and s["aircraft"] == "f16"
    assert s["fc"] == "FC1" and s["maneuver"] == "short-roll" and s["diverged"] is False
    assert s["sim_time_s"] == pytest.approx(1.0) and s["wall_time_s"] > 0 and s["p_max_deg_s"] > 5
    rows = (tmp_path / "run" / "timeseries.csv").read_text().splitlines()
    header = rows[0].split(",")
    assert header[:8] == ["t", "p_deg_s", "q_deg_s", "r_deg_s", "alpha_deg", "beta_deg", "phi_deg", "theta_deg"]
    assert "phi_c_deg" in header and "e_alpha_deg" in header and "da_deg" in header and "l_delta_a_hat" in header
    assert len(rows) == 1 + 101          # 100 Hz over 1 s, both ends
    last = dict(zip(header, map(float, rows[-1].split(","))))
    assert last["t"] == pytest.approx(1.0)
    assert abs(last["phi_deg"] - last["phi_c_deg"]) == pytest.approx(abs(last["e_phi_deg"]), abs=1e-6)
    assert "e_max phi" in out and "paper" in out


def test_gains_and_estimates_from_the_command_line_and_a_file(cli, tmp_path, f16_sets):
    man = tmp_path / "m.toml"
    man.write_text(GOOD_MANEUVER)
    law = tmp_path / "law.toml"
    law.write_text("c11 = 8.0\nL3 = 5.0\ninitial_wu_fraction = 0.3\n[initial_estimates]\nz_alpha = -1.0\n")
    rc, out, err = cli("fly", "--plant", "surrogate", "--maneuver", man, "--out", tmp_path / "r", "--no-plots", "--law", law,
                       "--c22", "4", "--record-hz", "1000")
    assert rc == 0, err
    header = (tmp_path / "r" / "timeseries.csv").read_text().splitlines()[:2]
    first = dict(zip(header[0].split(","), map(float, header[1].split(","))))
    assert first["z_alpha_hat"] == -1.0
    assert first["l_delta_a_hat"] == pytest.approx(0.3 * f16_sets["FC1"].value("l_delta_a"))
    assert "wuh(0) = 0.3" in out
    gains = json.loads((tmp_path / "r" / "summary.json").read_text())["gains"]
    assert gains["c11"] == 8.0 and gains["c22"] == 4.0 and gains["L3"] == [5.0] * 7 and gains["K0"] == [81.0] * 3


BAD_PARAMS = [
    ("malformed", lambda t: t.replace("[wq]", "[wq"), "malformed TOML"),
    ("unknown name", lambda t: t.replace("m_q =", "m_qq ="), "unknown parameter 'm_qq'"),
    ("missing", lambda t: "\n".join(l for l in t.splitlines() if not l.startswith("n_delta_r")), "missing parameter 'n_delta_r'"),
    ("non-finite", lambda t: t.replace("z_alpha = ", "z_alpha = nan #"), "must be finite"),
]


@pytest.mark.parametrize("case,edit,message", BAD_PARAMS, ids=[c[0] for c in BAD_PARAMS])
def test_bad_parameter_file(cli, tmp_path, param_text, case, edit, message):
    p = tmp_path / "p.toml"
    p.write_text(edit(param_text))
    rc, out, err = cli("fly", "--plant", "surrogate", "--maneuver", "paper-fig1", "--params", p, "--out", tmp_path)
    assert rc == 2 and one_line(err) and message in err, err


BAD_MANEUVERS = [
    ("output set", GOOD_MANEUVER.replace("phi-alpha-beta", "phi-psi-beta"), "unknown output set 'phi-psi-beta'"),
    ("negative duration", GOOD_MANEUVER.replace("duration_s = 1.0", "duration_s = -1.0"), "duration must be a positive"),
    ("non-finite target", GOOD_MANEUVER.replace("30.0, 3.0", "inf, 3.0"), "finite number of degrees"),
    ("malformed", GOOD_MANEUVER + "[[segment]\n", "malformed TOML"),
]


@pytest.mark.parametrize("case,text,message", BAD_MANEUVERS, ids=[c[0] for c in BAD_MANEUVERS])
def test_bad_maneuver_file(cli, tmp_path, case, text, message):
    m = tmp_path / "m.toml"
    m.write_text(text)
    rc, out, err = cli("fly", "--plant", "surrogate", "--maneuver", m, "--out", tmp_path)
    assert rc == 2 and one_line(err) and message in err, err


@pytest.mark.parametrize("argv,message", [
    (["--duration", "-1"], "must be a positive finite number"),
    (["--rate", "nan"], "must be a positive finite number"),
    (["--maneuver", "no-such-maneuver"], "unknown maneuver"),
    (["--aircraft", "no-such-aircraft"], "unknown aircraft"),
    (["--fc", "FC9"], "no flight condition 'FC9'"),
    (["--K0", "81,-1,81"], "gains must be positive"),
    (["--L2", "1,2"], "gain L2 needs 1 or 14 values"),
])
def test_bad_options(cli, tmp_path, argv, message):
    rc, out, err = cli("fly", "--plant", "surrogate", "--out", tmp_path, *argv)
    assert rc == 2 and one_line(err) and message in err, err


def test_a_command_s_errors_carry_one_prefix(cli, tmp_path):
    """A usage error (argparse's) and an input error (the command's own) read alike."""
    rc, out, usage = cli("fly", "--rate", "abc")
    assert rc == 2 and one_line(usage) and usage.startswith("jsbadapt fly: error: argument --rate"), usage
    rc, out, bad = cli("fly", "--plant", "surrogate", "--maneuver", "no-such-maneuver", "--out", tmp_path)
    assert rc == 2 and one_line(bad) and bad.startswith("jsbadapt fly: error: unknown maneuver"), bad


def test_default_folders_keep_flights_of_other_settings_apart(cli, tmp_path, monkeypatch):
    """The default flight writes the folder the README names; another rate, start or gain its own,
    named for them; the same flight again its own folder again."""
    monkeypatch.chdir(tmp_path)
    short = ["fly", "--plant", "surrogate", "--maneuver", "paper-fig3", "--no-plots"]
    folders, outs = [], []
    for extra in ([], ["--duration", "0.2"], ["--duration", "0.2", "--rate", "100", "--oracle"],
                  ["--duration", "0.2", "--rate", "100", "--oracle"], ["--duration", "0.2", "--c11", "3,3,3"]):
        before = set((tmp_path / "runs").iterdir()) if (tmp_path / "runs").exists() else set()
        rc, out, err = cli(*short, *extra)
        assert rc == 0, err
        new = set((tmp_path / "runs").iterdir()) - before
        folders.append(new.pop().name if new else None)
        outs.append(out)
    plain, short_run, fast, again, gains = folders
    assert plain == "paper-fig3-surrogate-FC2"
    assert short_run.startswith("paper-fig3-surrogate-FC2-0.2s-")
    assert fast.startswith("paper-fig3-surrogate-FC2-100Hz-0.2s-oracle-")
    assert again is None and f"wrote runs/{fast}/summary.json" in outs[3]     # the same flight: its folder
    assert gains.startswith("paper-fig3-surrogate-FC2-0.2s-law-")
    s = json.loads((tmp_path / "runs" / fast / "summary.json").read_text())
    assert s["rate_hz"] == 100.0 and s["oracle"] is True
    assert json.loads((tmp_path / "runs" / plain / "summary.json").read_text())["rate_hz"] == 1000.0


def test_a_default_folder_names_what_differs_and_nothing_that_does_not(tmp_path, f16):
    """jsbadapt.case.run_name without a flight: the main job's folder; options that change nothing
    name nothing; an aircraft or a maneuver of one's own (a copy of the F-16, a file of
    f16-fig1's name) is another folder; the law's options, not its numbers, in the hash."""
    import shutil
    from jsbadapt.api import case
    from jsbadapt.case import prepare, run_name

    def name(**kw):
        c = case(**kw)
        return run_name(c, prepare(c))
    main_job = name()
    assert main_job == "f16-fig1-jsbsim-FC1"           # .ci/run and the README name it
    # (a seed or a gust's timing without its disturbance is refused: see the test below)
    for inert in (dict(initial_wu_fraction=0.1), dict(fdm_rate=1000.0), dict(sensor_delay=0.0)):
        assert name(**inert) == main_job, inert
    shutil.copytree(f16.directory, tmp_path / "ac" / "f16")
    mine = tmp_path / "mine.toml"
    mine.write_text((Path(f16.directory).parents[1] / "maneuvers" / "f16-fig1.toml").read_text()
                    .replace("target_deg = [360.0", "target_deg = [180.0"))
    (tmp_path / "law.toml").write_text("[initial_estimates]\nl_p = -1.0\n")
    names = [name(aircraft=str(tmp_path / "ac" / "f16")), name(maneuver=str(mine)),
             name(law=str(tmp_path / "law.toml")), name(adapt=False), name(c11="3,3,3"), name(c11="3,3,3.0001"),
             name(rate=100.0), name(rate=100.0, oracle=True), name(turbulence="light", turbulence_seed=1),
             name(turbulence="light", turbulence_seed=2), name(wind=(0.0, 30.0, 0.0)), name(wind=(30.0, 0.0, 0.0))]
    assert len(set(names)) == len(names) and main_job not in names, names
    assert names[0].startswith("f16-fig1-jsbsim-FC1-") and names[1].startswith("f16-fig1-jsbsim-FC1-")
    assert "-estimates-" in names[2] and "-no-adapt-" in names[3] and "-law-" in names[4]
    assert names[7].startswith("f16-fig1-jsbsim-FC1-100Hz-oracle-") and "-light-s2-" in names[9]
    assert name(rate=100.0) == names[6]                 # the same options, the same folder
    mine.write_text(mine.read_text().replace("target_deg = [180.0", "target_deg = [90.0"))
    assert name(maneuver=str(mine)) != names[1]         # the same file edited: another flight
    c = case(rate=100.0)
    assert run_name(c, prepare(c), prefix=("compare",), extra=("open-loop",), plant=False).startswith(
        "compare-f16-fig1-FC1-100Hz-open-loop-")
    # an aircraft's own maneuver named for it is not named twice
    own = tmp_path / "ac" / "f16" / "maneuvers"
    own.mkdir()
    (own / "fig1-FC1.toml").write_text(mine.read_text().replace('name = "f16-fig1"', 'name = "f16x-fig1-FC1"'))
    shutil.move(tmp_path / "ac" / "f16", tmp_path / "ac" / "f16x")
    assert name(aircraft=str(tmp_path / "ac" / "f16x"), maneuver="fig1-FC1").startswith("f16x-fig1-FC1-jsbsim-FC1-")
    assert name(aircraft=str(tmp_path / "ac" / "f16x")).startswith("f16x-f16-fig1-jsbsim-FC1-")


def test_fly_s_heading_names_the_disturbances_and_the_law_file(cli, tmp_path):
    from jsbadapt.case import Case, conditions
    assert conditions(Case()) == "" and conditions(Case(sensor_noise_deg=(0.0,) * 7)) == ""
    (tmp_path / "law.toml").write_text("identification_input = false\n")
    rc, out, err = cli("fly", "--rate", "100", "--duration", "0.3", "--turbulence", "light", "--turbulence-seed", "3",
                       "--sensor-noise", "0.1", "--sensor-delay", "0.01", "--law", tmp_path / "law.toml",
                       "--no-plots", "--out", tmp_path / "run")
    assert rc == 0, err
    heading = out.splitlines()[0]
    assert heading.endswith(f"law file {tmp_path / 'law.toml'}; light turbulence (seed 3) at 20000 ft above the "
                            "ground, sensor noise 0.1 deg/s, 0.1 deg (seed 0), 10 ms delay"), heading
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["turbulence_height_ft"] == 20000.0
    assert conditions(Case(sensor_noise_deg=(0.1, 0.1, 0.2, 0.05, 0.05, 0.05, 0.05), sensor_seed=2)) == (
        "sensor noise 0.1, 0.1, 0.2 deg/s, 0.05 deg (seed 2)")
    rc, out, err = cli("fly", "--plant", "surrogate", "--maneuver", "paper-fig3", "--duration", "0.1", "--c11", "3",
                       "--K0", "9", "--no-plots", "--out", tmp_path / "gains")
    assert rc == 0 and out.splitlines()[0].endswith(", gains --c11, --K0 given"), out


def test_console_entry_point_reports_without_traceback(tmp_path):
    p = tmp_path / "p.toml"
    p.write_text("[flight_condition]\nname = 'x'\n")
    res = subprocess.run([sys.executable, "-m", "jsbadapt", "fly", "--plant", "surrogate", "--params", p],
                         capture_output=True, text=True, cwd=tmp_path)
    assert res.returncode == 2 and one_line(res.stderr), res.stderr


def test_divergence_is_reported_with_when_and_why(cli, tmp_path):
    """The paper's 10 % estimates under a 120 Hz sampled law blow up on the surrogate within 0.1 s."""
    rc, out, err = cli("fly", "--plant", "surrogate", "--sampled", "--rate", "120", "--maneuver", "paper-fig1",
                       "--out", tmp_path, "--no-plots")
    s = json.loads((tmp_path / "summary.json").read_text())
    assert rc == 1 and s["diverged"] is True and s["reason"] and 0 < s["diverged_at_s"] < 1.0
    assert s["loop"] == "sampled" and "DIVERGED" in out
    assert err.count("\n") == 1 and f"diverged at t = {s['diverged_at_s']:.3f} s" in err
    rows = (tmp_path / "timeseries.csv").read_text().splitlines()
    assert len(rows) >= 3 and float(rows[-1].split(",")[0]) <= s["diverged_at_s"]


def test_sampled_law_at_1khz_matches_the_continuous_loop(cli, tmp_path):
    figures = {}
    for mode in ("continuous", "sampled"):
        argv = ["fly", "--plant", "surrogate", "--maneuver", "paper-fig3", "--duration", "4", "--no-plots",
                "--out", tmp_path / mode] + (["--sampled"] if mode == "sampled" else [])
        rc, _, err = cli(*argv)
        assert rc == 0, err
        figures[mode] = json.loads((tmp_path / mode / "summary.json").read_text())
    # basis: the sampled law holds u over 1 ms, about half a step (0.5 ms) of delay in loops whose
    # fastest pole is K0 = 81 rad/s, a 0.04 rad (4 %) phase lag there: the errors, which those
    # loops set, may move by a few percent; 10 % is two and a half times that
    np.testing.assert_allclose(figures["sampled"]["e_max_deg"], figures["continuous"]["e_max_deg"], rtol=0.1)
    np.testing.assert_allclose(figures["sampled"]["u_max_deg"], figures["continuous"]["u_max_deg"], rtol=0.02)


@pytest.mark.parametrize("delay", ["0.2", "-0.01"])
def test_a_sensor_delay_the_least_squares_law_cannot_predict_is_named_as_given(cli, tmp_path, delay):
    rc, out, err = cli("fly", "--rate", "100", "--sensor-delay", delay, "--no-plots", "--out", tmp_path / "run")
    assert rc == 2 and one_line(err) and f"--sensor-delay {float(delay):g}" in err and "predict_s" not in err, err


@pytest.mark.parametrize("command", ["fly", "compare"])
@pytest.mark.parametrize("given, needed", [(("--turbulence-seed", "3"), "--turbulence"),
                                           (("--sensor-seed", "2"), "--sensor-noise"),
                                           (("--gust-start", "2"), "--gust"),
                                           (("--gust-direction", "1,0,0"), "--gust"),
                                           (("--gust-durations", "1,0,1"), "--gust")])
def test_an_option_shaping_a_disturbance_not_flown_is_refused_not_dropped(cli, tmp_path, command, given, needed):
    rc, out, err = cli(command, *given, "--rate", "100", "--duration", "0.1", "--no-plots", "--out", tmp_path / "run")
    assert rc == 2 and one_line(err) and given[0] in err and f"({needed})" in err, err
    assert not (tmp_path / "run").exists()


def test_a_seed_with_its_disturbance_is_flown(cli, tmp_path):
    rc, out, err = cli("fly", "--turbulence", "light", "--turbulence-seed", "3", "--sensor-noise", "0.01",
                       "--sensor-seed", "2", "--rate", "100", "--duration", "0.1", "--no-plots", "--out", tmp_path / "run")
    assert rc == 0, err
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["turbulence_seed"] == 3 and summary["sensor_seed"] == 2


@pytest.mark.parametrize("delay", ["0.005", "0.015", "0.0001"])
def test_a_sensor_delay_between_the_loops_samples_is_refused(cli, tmp_path, delay):
    # at 100 Hz the sensor holds whole 10 ms samples: 5 ms flew as 0 (round half to even) and 15 ms as 20
    rc, out, err = cli("fly", "--rate", "100", "--sensor-delay", delay, "--no-plots", "--out", tmp_path / "run")
    assert rc == 2 and one_line(err) and f"--sensor-delay {float(delay):g} s" in err and "0.01 s" in err, err
