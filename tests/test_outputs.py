"""Outputs: folders checked before anything flies, written whole, strict JSON; sizes checked at the door."""

import json
import math

import numpy as np
import pytest

from jsbadapt import files
from jsbadapt.errors import InputError

SHORT = ["--plant", "surrogate", "--maneuver", "paper-fig3", "--duration", "0.2"]


def one_line(err):
    return err.count("\n") == 1 and err.startswith("jsbadapt") and "Traceback" not in err


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    from jsbadapt.cli import main
    d = tmp_path_factory.mktemp("run") / "r"
    assert main(["fly", *SHORT, "--no-plots", "--out", str(d)]) == 0
    return d


@pytest.fixture
def blocker(tmp_path):
    f = tmp_path / "a-file"
    f.write_text("not a folder\n")
    return f


def commands(run_dir, params, out):
    return [("fly", *SHORT, "--no-plots", "--out", out),
            ("compare", "--maneuver", "paper-fig3", "--no-plots", "--out", out),
            ("report", run_dir, "--out", out),
            ("plot", run_dir, "--out", out),
            ("make-aircraft", params, out),
            ("batch", "scripts/ci_campaign_mc.toml", "--out", out),
            ("identify", "--samples", "100", "--out", f"{out}/p.toml")]


@pytest.mark.parametrize("where", ["is", "under"])
def test_an_output_that_is_a_file_is_bad_input(cli, run_dir, blocker, where, f16):
    out = blocker if where == "is" else blocker / "sub"
    for argv in commands(run_dir, f16.params_path("FC1"), out):
        rc, o, err = cli(*argv)
        assert rc == 2 and one_line(err) and "a-file" in err and "is a file" in err, (argv[0], err)
        assert blocker.read_text() == "not a folder\n"


def test_fly_checks_its_output_before_flying(cli, blocker, capsys):
    rc, out, err = cli("fly", "--out", blocker)     # the JSBSim main job: refused before the trim
    assert rc == 2 and one_line(err) and out == ""


def test_a_run_over_an_older_one_leaves_nothing_of_it(cli, tmp_path):
    out = tmp_path / "run"
    rc, _, err = cli("fly", *SHORT, "--out", out)
    assert rc == 0, err
    first = json.loads((out / "summary.json").read_text())
    assert (out / "estimates.png").is_file()
    rc, _, err = cli("fly", *SHORT[:-1], "0.3", "--no-plots", "--out", out)
    assert rc == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "timeseries.csv"]
    second = json.loads((out / "summary.json").read_text())
    assert first["sim_time_s"] == pytest.approx(0.2) and second["sim_time_s"] == pytest.approx(0.3)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]       # no temporary folder left


def test_written_whole_leaves_the_old_folder_when_it_fails(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("old\n")
    (out / "mine.txt").write_text("a user's file\n")
    with pytest.raises(RuntimeError):
        with files.written_whole(out, ("summary.json", "timeseries.csv")) as tmp:
            (tmp / "summary.json").write_text("new\n")
            raise RuntimeError("the flight failed")
    assert (out / "summary.json").read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    with files.written_whole(out, ("summary.json", "timeseries.csv", "mine.txt.bak")) as tmp:
        (tmp / "timeseries.csv").write_text("t\n")
    # an entry named as this command's and not written now is gone; a user's file stays
    assert sorted(p.name for p in out.iterdir()) == ["mine.txt", "timeseries.csv"]
    new = tmp_path / "new"
    with files.written_whole(new) as tmp:
        (tmp / "a").write_text("x")
        assert not new.exists()          # a new folder appears whole, at the end
    assert (new / "a").read_text() == "x"


def test_a_new_folder_written_whole_has_the_umask_s_permissions(tmp_path):
    import os
    old = os.umask(0o027)
    try:
        with files.written_whole(tmp_path / "run") as tmp:
            (tmp / "a").write_text("x")
    finally:
        os.umask(old)
    assert (tmp_path / "run").stat().st_mode & 0o777 == 0o750      # not mkdtemp's 0o700


def test_json_is_strict():
    text = files.json_text({"e": [1.0, math.nan, np.float64(math.inf)], "n": np.int64(3), "a": np.array([0.5])})
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"bare {c}")) == {"e": [1.0, None, None], "n": 3,
                                                                                   "a": [0.5]}


def test_summaries_parse_as_strict_json(run_dir):
    json.loads((run_dir / "summary.json").read_text(), parse_constant=lambda c: pytest.fail(f"bare {c}"))


@pytest.mark.parametrize("argv,message", [
    (["--rate", "1e9"], "more than the 10,000,000 a run records"),
    (["--duration", "1e9"], "more than the 10,000,000 a run records"),
    (["--rate", "0.5", "--duration", "1"], "is not one step of the loop"),
    (["--sensor-noise", "1,2"], "1 or 7 standard deviations"),
])
def test_sizes_and_shapes_at_the_door(cli, tmp_path, argv, message):
    rc, out, err = cli("fly", "--plant", "surrogate", "--maneuver", "paper-fig3", "--no-plots",
                       "--out", tmp_path / "r", *argv)
    assert rc == 2 and one_line(err) and message in err, err
    assert not (tmp_path / "r").exists()


def test_identify_refuses_a_negative_seed(cli, tmp_path):
    rc, out, err = cli("identify", "--seed", "-1", "--out", tmp_path / "p.toml")
    assert rc == 2 and one_line(err) and "--seed must be a whole number >= 0" in err


def test_a_closed_pipe_is_no_error(tmp_path):
    import subprocess
    import sys
    proc = subprocess.run(f"{sys.executable} -m jsbadapt list | head -c 10", shell=True, capture_output=True,
                          text=True, executable="/bin/bash")
    assert proc.stderr == "" and len(proc.stdout) == 10


def test_check_output_dir_names_the_file_in_the_way(blocker):
    with pytest.raises(InputError, match="a-file is a file, not a folder"):
        files.check_output_dir(blocker / "x" / "y")


@pytest.mark.parametrize("argv,message", [
    (["--plant", "jsbsim", "--surface-limits"], "--sampled and --surface-limits are the surrogate's"),
    (["--plant", "jsbsim", "--sampled"], "--sampled and --surface-limits are the surrogate's"),
    (["--plant", "surrogate", "--no-autothrottle"], "--no-autothrottle is JSBSim's"),
])
def test_an_option_of_the_other_plant_is_refused(cli, tmp_path, argv, message):
    rc, out, err = cli("fly", "--no-plots", "--out", tmp_path / "r", *argv)
    assert rc == 2 and one_line(err) and message in err, err


def test_a_damaged_cached_aircraft_is_written_again(f16, tmp_path, monkeypatch):
    from jsbadapt.passthrough import derived_model
    monkeypatch.setenv("JSBADAPT_CACHE", str(tmp_path / "cache"))
    root, model = derived_model(f16)
    xml = root / model / f"{model}.xml"
    whole = xml.read_text()
    xml.write_text(whole[: len(whole) // 2])         # a write cut short
    assert derived_model(f16) == (root, model) and xml.read_text() == whole
