"""The Python door: every README example runs, the API checks its input as the command does, and
its results are the command's."""

import json
from pathlib import Path

import numpy as np
import pytest

import jsbadapt
from conftest import ONBOARD_CALL, readme_api_examples

README = Path(__file__).resolve().parent.parent / "README.md"


def test_every_readme_example_of_the_api_runs(tmp_path, monkeypatch, capsys):
    # the onboarding example runs once for the session (readme_onboarding): its aircraft is test_onboard's
    examples = [code for code in readme_api_examples() if ONBOARD_CALL not in code]
    assert len(examples) >= 3
    monkeypatch.chdir(tmp_path)
    namespace = {}
    for code in examples:
        exec(compile(code, str(README), "exec"), namespace)      # one session: later examples use earlier names
    out = capsys.readouterr().out
    assert "must be a positive finite number, got -1" in out
    assert namespace["bad"].diverged and not namespace["run"].diverged and not namespace["jet"].diverged
    assert (tmp_path / "runs" / "fig1-surrogate" / "timeseries.csv").is_file() and (tmp_path / "fig1.acmi").is_file()
    assert namespace["campaign"].passed and (tmp_path / "runs" / "f16-FC1.toml").is_file()
    assert (tmp_path / "runs" / "ci" / "campaign_e_max.png").is_file() and (tmp_path / "runs" / "identification.png").is_file()


def test_a_campaigns_figure_counts_each_outputs_cases_apart(tmp_path, monkeypatch):
    """alpha (paper-fig1) and theta (paper-fig3) in their own panels, each over its own cases."""
    from jsbadapt import plots
    drawn = {}
    finish = plots._finish

    def capture(fig, path, title):
        drawn.update({ax.get_xlabel(): sum(p.get_height() for p in ax.patches) for ax in fig.axes})
        return finish(fig, path, title)

    monkeypatch.setattr(plots, "_finish", capture)
    results = {"diverged": [False, False, True, False], "e_max_phi_deg": [0.1, 0.2, None, 0.3],
               "e_max_alpha_deg": [0.01, None, None, 0.02], "e_max_theta_deg": [None, 0.05, None, None],
               "e_max_beta_deg": [0.001, 0.002, None, 0.003]}
    plots.campaign(results, tmp_path / "c.png", "c")
    assert drawn == {"e_max phi (deg)": 3, "e_max alpha (deg)": 2, "e_max theta (deg)": 1, "e_max beta (deg)": 3}


def test_the_api_checks_its_input_as_the_command_does(cli, tmp_path):
    for kwargs, argv in (({"rate": "nan"}, ["--rate", "nan"]), ({"sensor_noise": "1,2"}, ["--sensor-noise", "1,2"]),
                         ({"plant": "jsbsim", "sampled": True}, ["--sampled"]),
                         ({"flightgear": "host:0"}, ["--flightgear", "host:0"])):
        with pytest.raises(jsbadapt.InputError) as raised:
            jsbadapt.fly(**kwargs)
        rc, _, err = cli("fly", *argv, "--out", tmp_path / "x")
        assert rc == 2 and str(raised.value) in err, (kwargs, err)
    with pytest.raises(jsbadapt.InputError, match="1 or 7 standard deviations"):
        jsbadapt.fly(sensor_noise=[1, 2])        # a Python list is checked as the command's text is
    for kwargs in ({"gust": "strong"}, {"turbulence_seed": 1.5}, {"sensor_delay": float("nan")}):
        with pytest.raises(jsbadapt.InputError):     # what argparse's types refuse on the command line
            jsbadapt.fly(**kwargs)


def test_a_flight_is_the_commands_flight(cli, tmp_path):
    rc, _, err = cli("fly", "--plant", "surrogate", "--maneuver", "paper-fig3", "--duration", "1", "--no-plots",
                     "--out", tmp_path / "cli")
    assert rc == 0, err
    run = jsbadapt.fly(plant="surrogate", maneuver="paper-fig3", duration=1)
    written = json.loads((tmp_path / "cli" / "summary.json").read_text())
    for key in ("e_max_deg", "u_max_deg", "p_max_deg_s", "final_error_deg", "outputs", "trim_u_deg"):
        assert run.summary[key] == written[key], key
    assert run["theta_c_deg"].shape == run["t"].shape == (1001,)
    np.testing.assert_array_equal(run["e_theta_deg"], np.degrees(run.result.e[:, 1]))
    assert run.units["theta_deg"] == "deg" and run.units["V_fps"] == "ft/s" and run.units["t"] == "s"
    with pytest.raises(KeyError, match="no column 'alpha_deg_c'"):
        run["alpha_deg_c"]


def test_a_flight_plots_only_once_written(tmp_path):
    run = jsbadapt.fly(plant="surrogate", maneuver="paper-fig1", duration=0.5)
    with pytest.raises(jsbadapt.InputError, match="not written yet"):
        run.plot()
    run.write(tmp_path / "run", plots=False)
    from jsbadapt.plots import FIGURE_NAMES
    assert [p.name for p in run.plot(tmp_path / "figures")] == list(FIGURE_NAMES)


def test_no_module_of_the_package_is_named_as_an_api_function():
    import importlib.util
    shadowed = [name for name in jsbadapt.__all__ if importlib.util.find_spec(f"jsbadapt.{name}") is not None]
    assert shadowed == []


def test_the_readme_onboarding_returns_the_aircraft_it_wrote(readme_onboarding):
    namespace, folder = readme_onboarding
    onboarded = namespace["f16"]
    assert onboarded.dir == Path("aircraft/f16-onboarded") and (folder / onboarded.dir / "aircraft.toml").is_file()
    assert list(onboarded.sets) == ["FC1"] and set(onboarded.maneuvers) == {("fig1", "FC1"), ("fig3", "FC1")}
    assert (folder / onboarded.dir / "identification-FC1.png").is_file()
    assert all(f"{kind}-FC1: poles x" in onboarded.table() for kind in ("fig1", "fig3"))


@pytest.mark.parametrize("kwargs, argv", [
    ({"fc": ["FC1=fast"]}, ["--fc", "FC1=fast"]), ({"rate_limits": (80, 120)}, ["--rate-limits", "80,120"]),
    ({"samples": 50}, ["--samples", "50"]), ({"fc": ["A=0.5@0", "A=0.6@0"]}, ["--fc", "A=0.5@0", "--fc", "A=0.6@0"])])
def test_onboard_checks_its_input_as_the_command_does(cli, tmp_path, kwargs, argv):
    with pytest.raises(jsbadapt.InputError) as raised:
        jsbadapt.onboard("f16", out=tmp_path / "api", **kwargs)
    rc, _, err = cli("onboard", "f16", *argv, "--out", tmp_path / "cli")
    assert rc == 2 and str(raised.value) in err
    assert not (tmp_path / "api").exists() and not (tmp_path / "cli").exists()
