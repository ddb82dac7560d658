"""Aircraft and maneuvers found on a search path: the current directory's, the user's, the package's."""

import importlib.metadata
import json
import shutil
from pathlib import Path

import pytest

import jsbadapt
from jsbadapt import data_path
from jsbadapt.aircraft import load_aircraft
from jsbadapt.maneuvers import load

SHORT = """name = "{name}"
outputs = "phi-alpha-beta"
duration_s = 0.5
[[segment]]
start_s = 0.0
target_deg = [{phi}, 2.0, 0.0]
"""


@pytest.fixture
def elsewhere(tmp_path, monkeypatch):
    """An empty working directory and an empty user data directory, as a user of an installed package has."""
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("JSBADAPT_AIRCRAFT_PATH", raising=False)
    monkeypatch.delenv("JSBADAPT_MANEUVER_PATH", raising=False)
    return work


def test_the_package_carries_its_data(elsewhere):
    root = data_path.package_data_dir()
    assert root.parent == Path(jsbadapt.__file__).parent
    assert load_aircraft("f16").directory == (root / "aircraft" / "f16").resolve()
    assert {"f16-fig1", "f16-fig2", "paper-fig1", "paper-fig2", "paper-fig3"} <= set(data_path.names("maneuvers"))
    assert load("paper-fig3").outputs == "phi-theta-beta"


def test_search_order_cwd_then_user_then_package(elsewhere, tmp_path):
    user = tmp_path / "xdg" / "jsbadapt" / "maneuvers"
    user.mkdir(parents=True)
    (user / "mine.toml").write_text(SHORT.format(name="mine-user", phi=10.0))
    (user / "f16-fig1.toml").write_text(SHORT.format(name="user-f16-fig1", phi=11.0))
    assert load("mine").name == "mine-user"
    assert load("f16-fig1").name == "user-f16-fig1"           # the user's shadows the package's
    (elsewhere / "maneuvers").mkdir()
    (elsewhere / "maneuvers" / "mine.toml").write_text(SHORT.format(name="mine-cwd", phi=12.0))
    assert load("mine").name == "mine-cwd"                     # the current directory's shadows the user's
    found = [(e.name, e.root.origin, e.shadowed) for e in data_path.entries("maneuvers") if e.name in ("mine", "f16-fig1")]
    assert found == [("mine", "cwd", False), ("f16-fig1", "user", False), ("mine", "user", True),
                     ("f16-fig1", "package", True)]


def test_aircraft_from_the_user_data_directory_and_the_environment(elsewhere, tmp_path, monkeypatch, f16):
    user = tmp_path / "xdg" / "jsbadapt" / "aircraft"
    user.mkdir(parents=True)
    shutil.copytree(f16.directory, user / "f16-mine")
    assert load_aircraft("f16-mine").directory == (user / "f16-mine").resolve()
    extra = tmp_path / "extra"
    shutil.copytree(f16.directory, extra / "f16-mine")
    monkeypatch.setenv("JSBADAPT_AIRCRAFT_PATH", str(extra))
    assert load_aircraft("f16-mine").directory == (extra / "f16-mine").resolve()


def test_a_maneuver_by_name_from_the_current_directory_flies(elsewhere, cli):
    (elsewhere / "maneuvers").mkdir()
    (elsewhere / "maneuvers" / "nudge.toml").write_text(SHORT.format(name="nudge", phi=5.0))
    rc, out, err = cli("fly", "--plant", "surrogate", "--maneuver", "nudge", "--no-plots")
    assert rc == 0, err
    # a maneuver of one's own: its folder is named for it, and hashed (another file may share its name)
    run, = (elsewhere / "runs").glob("nudge-surrogate-FC1-*")
    s = json.loads((run / "summary.json").read_text())
    assert s["maneuver"] == "nudge" and s["sim_time_s"] == pytest.approx(0.5)


def test_an_aircraft_s_own_maneuver_by_name_flies_before_the_search_path(elsewhere, cli, f16):
    # what jsbadapt onboard writes, aircraft/<name>/maneuvers/fig1-FC1.toml, is flown as --maneuver fig1-FC1
    mine = elsewhere / "aircraft" / "f16-mine"
    shutil.copytree(f16.directory, mine)
    (mine / "maneuvers").mkdir()
    (mine / "maneuvers" / "nudge.toml").write_text(SHORT.format(name="nudge-own", phi=5.0))
    (elsewhere / "maneuvers").mkdir()
    (elsewhere / "maneuvers" / "nudge.toml").write_text(SHORT.format(name="nudge-cwd", phi=6.0))
    assert load("nudge", mine).name == "nudge-own" and load("nudge").name == "nudge-cwd"
    assert load("paper-fig3", mine).outputs == "phi-theta-beta"       # the search path after the aircraft's
    rc, out, err = cli("fly", "--plant", "surrogate", "--aircraft", "f16-mine", "--maneuver", "nudge", "--no-plots")
    assert rc == 0, err
    run, = (elsewhere / "runs").glob("f16-mine-nudge-own-surrogate-FC1-*")
    s = json.loads((run / "summary.json").read_text())
    assert s["maneuver"] == "nudge-own" and s["sim_time_s"] == pytest.approx(0.5)
    rc, out, err = cli("fly", "--plant", "surrogate", "--aircraft", "f16-mine", "--maneuver", "fig9", "--no-plots")
    assert rc == 2 and err.count("\n") == 1 and f"{(mine / 'maneuvers').resolve()}: nudge;" in err
    rc, out, err = cli("list")
    assert rc == 0 and any(line.split()[:2] == ["f16-mine", "cwd"] and line.endswith("its maneuvers nudge")
                           for line in out.splitlines()), out


def test_list_shows_what_is_found_where(elsewhere, cli):
    (elsewhere / "maneuvers").mkdir()
    (elsewhere / "maneuvers" / "paper-fig3.toml").write_text(SHORT.format(name="local", phi=1.0))
    (elsewhere / "maneuvers" / "broken.toml").write_text("outputs = 3\n")
    rc, out, err = cli("list")
    assert rc == 0 and err == ""
    lines = out.splitlines()
    assert any(line.split()[:2] == ["f16", "package"] and "FC1, FC2" in line for line in lines)
    assert any(line.split()[:2] == ["paper-fig3", "cwd"] and "phi-alpha-beta, 0.5 s" in line for line in lines)
    assert any(line.split()[:2] == ["paper-fig3", "package"] and "shadowed" in line for line in lines)
    assert any(line.split()[:2] == ["broken", "cwd"] and "unreadable" in line for line in lines)
    assert str(data_path.user_data_dir() / "aircraft") in out and "$JSBADAPT_AIRCRAFT_PATH  (unset)" in out


def test_unknown_names_point_at_the_search_path(elsewhere, cli):
    rc, out, err = cli("fly", "--aircraft", "no-such", "--no-plots")
    assert rc == 2 and err.count("\n") == 1 and "jsbadapt list" in err and str(elsewhere / "aircraft") in err
    rc, out, err = cli("fly", "--maneuver", "no-such", "--plant", "surrogate", "--no-plots")
    assert rc == 2 and err.count("\n") == 1 and "paper-fig3" in err and "jsbadapt list" in err


def test_version_is_the_installed_metadata(cli, capsys):
    assert jsbadapt.__version__ == importlib.metadata.version("jsbadapt")
    rc, out, err = cli("--version")
    assert rc == 0 and out.strip() == f"jsbadapt {jsbadapt.__version__}"
