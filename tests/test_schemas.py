"""Every file kind checked at the door: one line naming the file and key, exit 2, nothing written;
and a fuzz pass that throws malformed values at every key of every kind (never anything but InputError)."""

import json
import shutil
import tomllib
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from jsbadapt import data_path, maneuvers, params, schemas
from jsbadapt.aircraft import load_aircraft
from jsbadapt.errors import InputError
from jsbadapt.plots import Run

PACKAGE = data_path.package_data_dir()
MANEUVER = tomllib.loads((PACKAGE / "maneuvers" / "paper-fig1.toml").read_text())
PARAMS = tomllib.loads((PACKAGE / "aircraft" / "f16" / "FC1.toml").read_text())
AIRCRAFT_TEXT = (PACKAGE / "aircraft" / "f16" / "aircraft.toml").read_text()


def one_line(err):
    return err.count("\n") == 1 and err.startswith("jsbadapt") and "Traceback" not in err


def edited(doc: dict, path: tuple, value) -> dict:
    """A deep copy of ``doc`` with the value at ``path`` (keys and list indices) replaced."""
    out = json.loads(json.dumps(doc))
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return out


@pytest.mark.parametrize("path,value,message", [
    (("segment", 1, "start_s"), 10.0, "segment 2 starts at 10 s, not before the end (10 s)"),
    (("command_poles",), [[-1e9, 0.0], [-1.5, 1.06], [-1.5, -1.06]], "command poles must be within 100 rad/s"),
    (("command_poles",), [[1.0, 0.0], [-1.5, 1.06], [-1.5, -1.06]], "negative real parts"),
    (("segment",), {"start_s": 0.0, "target_deg": [1.0, 2.0, 3.0]}, "segment must be a list"),
    (("duration_s",), "10", "duration must be a positive finite number of seconds, got '10'"),
    (("segment", 0, "target_deg"), [1.0, 2.0], "segment[1].target_deg needs at least 3 values, got [1.0, 2.0]"),
    (("reference", "e_max_deg"), [0.1, 0.1, -0.1], "reference.e_max_deg[3]: input should be greater than 0"),
    (("fc",), 1, "fc must be a string, got 1"),
])
def test_bad_maneuvers_name_the_key(path, value, message):
    with pytest.raises(InputError) as exc:
        maneuvers.from_dict(edited(MANEUVER, path, value), "m.toml")
    assert str(exc.value).startswith("m.toml: ") and message in str(exc.value), str(exc.value)


@pytest.mark.parametrize("path,value,message", [
    (("identification",), "none", "[identification] must be a table, got 'none'"),
    (("flight_condition", "V_fps"), 0.0, "flight_condition.V_fps: input should be greater than 0"),
    (("wu", "l_delta_a"), "21", "wu.l_delta_a must be a number, got '21'"),
    (("wu", "l_delta_a"), True, "wu.l_delta_a must be a number, got True"),
    (("trim", "da0"), 0.0, "unknown parameter 'da0' in [trim] (did you mean 'da0_deg'? known: da0_deg, dr0_deg, de0_deg, throttle)"),
])
def test_bad_parameter_sets_name_the_key(path, value, message):
    with pytest.raises(InputError) as exc:
        params.from_dict(edited(PARAMS, path, value), "p.toml")
    assert message in str(exc.value), str(exc.value)


def _aircraft(tmp_path: Path, text: str) -> Path:
    d = tmp_path / "ac"
    shutil.copytree(PACKAGE / "aircraft" / "f16", d, dirs_exist_ok=True)
    (d / "aircraft.toml").write_text(text)
    return d


@pytest.mark.parametrize("edit,message", [
    (lambda t: t.replace("remove_channels", "remove_chanels"), "unknown key 'remove_chanels' (did you mean 'remove_channels'? known: name, description"),
    (lambda t: tomli_w.dumps({**tomllib.loads(t), "surface": tomllib.loads(t)["surface"][0]}),   # [surface]
     "surface must be a list, got {"),
    (lambda t: t.replace("rate_limit_deg_s = 80.0", "rate_limit_deg_s = 0.0"),
     "surface[1].rate_limit_deg_s must be positive number or list of 2 positive number, got 0.0"),
    (lambda t: t.replace("l_delta_a = 1", "l_delta_a = 2"), "control_signs.l_delta_a: input should be -1 or 1"),
    (lambda t: t.replace('name = "rudder"', 'name = "elevator"', 1), "surface names must differ"),
    (lambda t: t.replace("limit_deg = 21.486", "limits_deg = [-21.486, 15.0]\nlimit_deg = 21.486"),
     "surface 'aileron': give one of limit_deg, limits_deg, limits_norm"),
    (lambda t: t.replace("limit_deg = 21.486", "limits_norm = [-1.0, 0.75]"),
     "surface 'aileron': limits_norm takes rate_limit_norm_s (and not rate_limit_deg_s)"),
    (lambda t: t.replace("limit_deg = 21.486", "limits_deg = [2.0, 21.486]"), "lower < 0 < upper, got [2.0, 21.486]"),
    (lambda t: t.replace('output = "fcs/aileron-pos-rad"', 'outputs = [["fcs/left-aileron-pos-rad", "one"]]'),
     'surface[1].outputs: a list of ["property", number] pairs'),
    (lambda t: t + "\n[identification]\nalpha_deg = [15.0, -5.0]\n",
     "identification.alpha_deg: [low, high] with low < high, got [15.0, -5.0]"),
    (lambda t: 'reference_condition = "FC9"\n' + t,
     "reference_condition 'FC9' is no [flight_condition]"),
    (lambda t: t.replace("mach = 0.9", "mach = -0.9"), "flight_condition.FC1.mach: input should be greater than 0"),
])
def test_bad_aircraft_files_name_the_key(tmp_path, edit, message):
    d = _aircraft(tmp_path, edit(AIRCRAFT_TEXT))
    with pytest.raises(InputError) as exc:
        load_aircraft(str(d))
    assert str(exc.value).startswith(str(d / "aircraft.toml")) and message in str(exc.value), str(exc.value)


def test_a_bad_file_flies_nothing(cli, tmp_path):
    m = tmp_path / "late.toml"
    m.write_text(tomli_w.dumps(edited(MANEUVER, ("segment", 1, "start_s"), 12.0)))
    rc, out, err = cli("fly", "--plant", "surrogate", "--maneuver", m, "--out", tmp_path / "run")
    assert rc == 2 and one_line(err) and "late.toml: segment 2 starts at 12 s" in err, err
    assert not (tmp_path / "run").exists()


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    from jsbadapt.cli import main
    d = tmp_path_factory.mktemp("run") / "r"
    assert main(["fly", "--plant", "surrogate", "--maneuver", "paper-fig3", "--duration", "0.3", "--no-plots",
                 "--out", str(d)]) == 0
    return d


def _summary_with(d, **keys):
    summary = json.loads((d / "summary.json").read_text())
    (d / "summary.json").write_text(json.dumps({**summary, **keys}))


@pytest.mark.parametrize("damage,message", [
    (lambda d: (d / "timeseries.csv").write_text((d / "timeseries.csv").read_text()[:-40]), "rows of different lengths"),
    (lambda d: (d / "timeseries.csv").write_text("t,x\n"), "holds no samples"),
    (lambda d: (d / "summary.json").write_text('{"outputs": 3}'), "summary.json: outputs"),
    (lambda d: (d / "summary.json").write_text('{"outp'), "is not a run directory"),
    (lambda d: (d / "summary.json").unlink(), "is not a run directory"),
    (lambda d: _summary_with(d, surface_units=True), "surface_units"),
    (lambda d: _summary_with(d, surface_units=["rad", "deg", "rad"]),
     "surface_units[2]: input should be 'rad' or 'norm'"),
])
def test_broken_run_directories_are_bad_input(cli, run_dir, tmp_path, damage, message):
    d = tmp_path / "broken"
    shutil.copytree(run_dir, d)
    damage(d)
    for command in (("plot", d), ("report", d, "--out", tmp_path / "rep")):
        rc, out, err = cli(*command)
        assert rc == 2 and one_line(err) and message in err, (command, err)
    assert not list(d.glob("*.png")) and not (tmp_path / "rep").exists()


def test_the_format_reference_is_current():
    doc = Path(__file__).resolve().parent.parent / "docs" / "file-formats.md"
    assert doc.read_text() == schemas.format_reference() + "\n", "run python scripts/file_formats.py"


# ---- fuzz -------------------------------------------------------------------------------------

def leaves(doc, path=()):
    """Every key path of a parsed document, tables and lists included."""
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield path + (k,)
            yield from leaves(v, path + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield path + (i,)
            yield from leaves(v, path + (i,))


JUNK = st.recursive(
    st.one_of(st.booleans(), st.integers(-10**12, 10**12), st.floats(allow_nan=True, allow_infinity=True),
              st.text(max_size=8), st.just("trim")),
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=6)
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _fuzzed(doc, data):
    paths = list(leaves(doc))
    path = data.draw(st.sampled_from(paths))
    if data.draw(st.booleans()):
        return edited(doc, path, data.draw(JUNK))
    out = edited(doc, path, None)     # or the key removed, or a stray key beside it
    node = out
    for key in path[:-1]:
        node = node[key]
    if isinstance(node, dict):
        del node[path[-1]]
        if data.draw(st.booleans()):
            node[data.draw(st.text(min_size=1, max_size=6))] = data.draw(JUNK)
    else:
        node.pop(path[-1])
    return out


@FUZZ
@given(data=st.data())
def test_fuzz_maneuver_and_parameter_files(data):
    for reader, doc in ((maneuvers.from_dict, MANEUVER), (params.from_dict, PARAMS)):
        try:
            reader(_fuzzed(doc, data), "fuzzed.toml")
        except InputError as exc:
            assert "\n" not in str(exc) and str(exc).startswith("fuzzed.toml")


@FUZZ
@given(data=st.data())
def test_fuzz_aircraft_files(tmp_path, data):
    d = _aircraft(tmp_path, "")
    doc = tomllib.loads(AIRCRAFT_TEXT)
    try:
        text = tomli_w.dumps(_fuzzed(doc, data))
    except (TypeError, ValueError):   # not writable as TOML (a list of mixed tables and values): no file to read
        return
    (d / "aircraft.toml").write_text(text)
    try:
        load_aircraft(str(d))
    except InputError as exc:
        assert "\n" not in str(exc)


@FUZZ
@given(data=st.data())
def test_fuzz_run_directories(run_dir, tmp_path, data):
    d = tmp_path / "fuzz"
    shutil.rmtree(d, ignore_errors=True)
    shutil.copytree(run_dir, d)
    summary = json.loads((d / "summary.json").read_text())
    (d / "summary.json").write_text(json.dumps(_fuzzed(summary, data)))
    if data.draw(st.booleans()):
        text = (d / "timeseries.csv").read_text()
        cut = data.draw(st.integers(0, len(text)))
        (d / "timeseries.csv").write_text(text[:cut] + data.draw(st.text(max_size=10)))
    try:
        Run(d)
    except InputError as exc:
        assert "\n" not in str(exc)


@pytest.mark.parametrize("text,message", [
    ('c11 = "12"\n', "c11 must be positive number up to 10000 or list of 3 positive number up to 10000, got '12'"),
    ("c11 = true\n", "c11 must be positive number up to 10000 or list of 3 positive number up to 10000, got True"),
    ("K0 = [1.0, 2.0]\n", "K0 must be positive number up to 10000 or list of 3 positive number up to 10000, got"),
    ("c111 = 5.0\n", "unknown key 'c111'"),
    ("c11 = 1e300\n", "c11 must be positive number up to 10000 or list of 3 positive number up to 10000, got 1e+300"),
    ("initial_estimates = 5\n", "[initial_estimates] must be a table, got 5"),
    ("[initial_estimates]\nz_alfa = 1.0\n", "unknown parameter 'z_alfa' in [initial_estimates] (did you mean 'z_alpha'?"),
    ("identification_inptu = true\n", "unknown key 'identification_inptu' (did you mean 'identification_input'? known:"),
    ("qqq = 1\n", "unknown key 'qqq' (known: c11,"),
    ("k0 = 1.0\n", "unknown key 'k0' (did you mean 'K0'? known:"),
    ('adaptation = "lsq"\n', "adaptation: input should be 'lyapunov' or 'ls', got 'lsq'"),
    ("L2 = [1.0, 2.0]\n", "L2 must be positive number or list of 14 positive number"),
])
def test_bad_law_files_name_the_key(cli, tmp_path, text, message):
    law = tmp_path / "law.toml"
    law.write_text(text)
    rc, out, err = cli("fly", "--plant", "surrogate", "--law", law, "--no-plots", "--out", tmp_path / "r")
    assert rc == 2 and one_line(err) and f"{law}: " in err and message in err, err
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("key", ["ls_alpha_p0", "ls_beta_p0"])
def test_an_own_covariance_past_the_ceiling_is_bad_input(cli, tmp_path, key):
    # ls_alpha_p0 and ls_beta_p0 start some of the identifier's covariances: above ls_pmax the
    # covariance's bound would not hold from the first step
    law = tmp_path / "law.toml"
    law.write_text(f'adaptation = "ls"\n{key} = 1e12\n')
    rc, out, err = cli("fly", "--plant", "surrogate", "--law", law, "--no-plots", "--out", tmp_path / "r")
    assert rc == 2 and one_line(err) and f"{key} must be a positive covariance below ls_pmax" in err, err


def test_an_option_past_the_loop_gain_bound_is_bad_input(cli, tmp_path):
    rc, out, err = cli("fly", "--plant", "surrogate", "--c11", "1e300", "--no-plots", "--out", tmp_path / "r")
    assert rc == 2 and one_line(err) and "gain c11 must be at most 10000" in err, err


CAMPAIGN = """name = "c"
[run]
duration_s = 0.5
{run}
[bounds]
{bounds}
[[grid]]
plant = ["surrogate"]
maneuver = ["paper-fig3"]
"""


@pytest.mark.parametrize("run,bounds,message", [
    ("", "e_max_deg = [1.0, 2.0]", "bounds.e_max_deg must be positive number or list of 3 positive number"),
    ("", 'diverged = "no"', "bounds.diverged must be true or false, got 'no'"),
    ("", "saturation_max = 2.0", "bounds.saturation_max: input should be less than or equal to 1"),
    ("[run.law]\nc111 = 5.0", "", "unknown key 'c111' in [run.law]"),
    ('[run.law]\nK0 = "81"', "", "run.law.K0 must be positive number up to 10000 or list of 3"),
    ('timeseries = "no"', "", "run.timeseries must be true or false, got 'no'"),
])
def test_bad_campaign_values_are_bad_input(tmp_path, run, bounds, message):
    from jsbadapt.campaign import load_campaign
    path = tmp_path / "c.toml"
    path.write_text(CAMPAIGN.format(run=run, bounds=bounds))
    with pytest.raises(InputError) as exc:
        load_campaign(path)
    assert str(exc.value).startswith(str(path)) and message in str(exc.value), str(exc.value)


def test_a_campaign_law_table_keeps_its_initial_estimates(tmp_path):
    from jsbadapt.campaign import load_campaign, make_case
    from jsbadapt.case import prepare
    path = tmp_path / "c.toml"
    path.write_text(CAMPAIGN.format(run="[run.law]\nc11 = 8.0\ninitial_wu_fraction = 0.3\n"
                                        "[run.law.initial_estimates]\nz_alpha = -1.0", bounds=""))
    _, cases = load_campaign(path)
    p = prepare(make_case(cases[0].settings))
    # they were dropped: the case flew the 10 % start and w1h(0) = 0
    assert p.law.c11 == 8.0 and p.extra["initial_wu_fraction"] == 0.3 and p.xi0[3] == -1.0


LAW = {"c11": 8.0, "K0": [81.0, 81.0, 81.0], "L3": 5.0, "adaptation": "ls", "initial_wu_fraction": 0.3,
       "initial_estimates": {"z_alpha": -1.0, "l_delta_a": 20.0}, "omega_max": [3.8, 0.75, 1.2]}
CAMPAIGN_DOC = tomllib.loads("""name = "fuzz"
[run]
duration_s = 0.5
wind_ned_fps = [0.0, 5.0, 0.0]
[run.law]
c11 = 8.0
[bounds]
e_max_paper_factor = 2.0
e_max_deg = [1.0, 0.5, 0.1]
diverged = false
[[grid]]
plant = ["surrogate", "jsbsim"]
maneuver = ["paper-fig3"]
rate_hz = [100.0]
[grid.bounds]
final_error_deg = 0.1
[monte_carlo]
draws = 2
seed = 1
params_rel = 0.1
""")


@FUZZ
@given(data=st.data())
def test_fuzz_law_files_and_campaigns(tmp_path, data):
    from jsbadapt.campaign import check_cases, load_campaign
    from jsbadapt.case import law_config, load_law_file
    law = tmp_path / "law.toml"
    campaign = tmp_path / "campaign.toml"
    try:
        law.write_text(tomli_w.dumps(_fuzzed(LAW, data)))
        campaign.write_text(tomli_w.dumps(_fuzzed(CAMPAIGN_DOC, data)))
    except (TypeError, ValueError):   # not writable as TOML: no file to read
        return
    for read in (lambda: law_config({k: v for k, v in load_law_file(law).items()
                                     if k not in ("initial_wu_fraction", "initial_estimates")}),
                 lambda: check_cases(load_campaign(campaign)[1], str(campaign))):
        try:
            read()
        except InputError as exc:
            assert "\n" not in str(exc)
