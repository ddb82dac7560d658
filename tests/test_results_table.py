"""results.csv and results.parquet: one typed schema, the same cells, with pyarrow and without."""

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import aircraft_copies
import pytest

from jsbadapt import results_table
from jsbadapt.campaign import load_campaign
from jsbadapt.errors import InputError
from jsbadapt.schemas import GRID_AXES, SETTING_TYPES, CampaignFile, RunTable, validate
from jsbadapt.outputs import OUTPUT_SETS

ROOT = Path(__file__).resolve().parents[1]

# both output sets, surrogate and JSBSim (saturation, turbulence), a case that diverges, a case
# that raises while it flies (a flight condition its aircraft cannot trim at), Monte Carlo draws (integer columns)
CAMPAIGN = """name = "table"
[run]
duration_s = 1.0
[bounds]
e_max_paper_factor = 2.0
[[grid]]
plant = ["surrogate"]
maneuver = ["paper-fig1", "paper-fig3"]
[[grid]]
plant = ["surrogate"]
maneuver = ["paper-fig1"]
initial_wu_fraction = [0.02]
projection = [false]
[[grid]]
plant = ["jsbsim"]
maneuver = ["f16-fig1", "paper-fig3"]
turbulence = ["light"]
turbulence_seed = [3]
[[grid]]
plant = ["jsbsim"]
adaptation = ["lyapunov"]
aircraft = ["UNTRIMMABLE"]
fc = ["M25"]
maneuver = ["paper-fig3"]
[monte_carlo]
draws = 2
seed = 5
estimates_rel = 0.1
"""
N_CASES = 12

ARROW = {"float64": pa.float64(), "int64": pa.int64(), "bool": pa.bool_(), "string": pa.string()}


def batch(python_code: str, *argv):
    """The batch command in a fresh interpreter, after ``python_code``."""
    code = f"{python_code}\nimport sys\nfrom jsbadapt.cli import main\nsys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, "batch", *map(str, argv), "--no-progress"],
                          capture_output=True, text=True, cwd=ROOT)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    from jsbadapt.aircraft import load_aircraft
    tmp = tmp_path_factory.mktemp("table")
    untrimmable = aircraft_copies.untrimmable(load_aircraft("f16"), tmp)
    path = tmp / "campaign.toml"
    path.write_text(CAMPAIGN.replace("UNTRIMMABLE", str(untrimmable)))
    res = batch("", path, "--out", tmp / "out", "--workers", 2)
    return path, tmp / "out", res


def parse(kind: str, text: str):
    """A CSV cell as its column's type (empty: null)."""
    if text == "":
        return None
    if kind == "float64":
        return float(text)
    if kind == "int64":
        return int(text)
    if kind == "bool":
        assert text in ("True", "False"), text
        return text == "True"
    return text


def read_csv(path):
    with open(path, newline="") as f:
        header, *rows = list(csv.reader(f))
    return header, rows


def test_parquet_is_typed_and_holds_the_csv_cell_by_cell(campaign):
    _, out, res = campaign
    assert res.returncode == 1, res.stderr        # the case that raises fails the campaign
    assert res.stderr == ""
    summary = json.loads((out / "summary.json").read_text())
    assert summary["done"] == N_CASES and summary["errors"] == 2
    assert summary["files"] == ["results.csv", "results.parquet"]
    assert f"{out}/results.parquet" in res.stdout

    table = pq.read_table(out / "results.parquet")
    names = [name for name, _, _ in results_table.COLUMNS]
    assert table.schema.names == names
    for (name, kind, description), field in zip(results_table.COLUMNS, table.schema):
        assert field.type == ARROW[kind], (name, field.type)
        assert field.metadata[b"description"].decode() == description
    assert table.schema.field("e_max_beta_deg").type == pa.float64()
    assert table.schema.field("passed").type == pa.bool_()
    assert table.schema.field("draw").type == pa.int64()

    header, rows = read_csv(out / "results.csv")
    assert header == names and len(rows) == table.num_rows == N_CASES
    columns = table.to_pydict()
    nulls = 0
    for i, cells in enumerate(rows):
        for (name, kind, _), text in zip(results_table.COLUMNS, cells):
            got = columns[name][i]
            assert parse(kind, text) == got, (columns["case_id"][i], name, text, got)
            if kind == "float64" and got is not None:
                assert not math.isnan(got), name           # a missing figure is null, not NaN
            nulls += got is None
    assert nulls > 0
    # what the cases' own summaries say, in the row of each
    for i, case_id in enumerate(columns["case_id"]):
        s = json.loads((out / "cases" / case_id / "summary.json").read_text())
        assert columns["passed"][i] == (not s["broken"])
        if s.get("error"):
            assert columns["error"][i] == s["error"] and columns["diverged"][i] is None
            assert columns["e_max_phi_deg"][i] is None and columns["outputs"][i] is None
        else:
            assert columns["error"][i] is None and columns["diverged"][i] == s["diverged"]
            for name, v in zip(s["outputs"], s["e_max_deg"]):
                assert columns[f"e_max_{name}_deg"][i] == v
        sat = s.get("saturation")
        assert columns["saturation_max"][i] == (max(max(sat["position"]), max(sat["rate"])) if sat else None)
    assert set(columns["plant"]) == {"surrogate", "jsbsim"}
    assert {columns["turbulence_seed"][i] for i in range(N_CASES) if columns["turbulence"][i] == "light"} == {3}
    assert sorted(set(columns["draw"])) == [0, 1]
    diverged = [i for i in range(N_CASES) if columns["diverged"][i]]
    assert diverged, "the campaign needs a diverged case"
    for i in range(N_CASES):
        assert (columns["diverged_at_s"][i] is not None) == (i in diverged)
        assert (columns["reason"][i] is not None) == (i in diverged)


def test_alpha_and_theta_have_columns_and_figures_of_their_own(campaign):
    _, out, _ = campaign
    t = pq.read_table(out / "results.parquet").to_pydict()
    sets = {"phi-alpha-beta": ("alpha", "theta"), "phi-theta-beta": ("theta", "alpha")}
    seen = set()
    for i in range(N_CASES):
        if t["error"][i]:
            continue
        has, lacks = sets[t["outputs"][i]]
        seen.add(t["outputs"][i])
        for figure in ("e_max", "final_error"):
            assert t[f"{figure}_{has}_deg"][i] is not None
            assert t[f"{figure}_{lacks}_deg"][i] is None
        assert t["e_max_phi_deg"][i] is not None and t["e_max_beta_deg"][i] is not None
    assert seen == set(sets)
    # summary.json: each output's percentiles over the cases flown to the end that have it
    pct = json.loads((out / "summary.json").read_text())["percentiles"]
    for name in ("alpha", "theta", "beta"):
        col = f"e_max_{name}_deg"
        vals = [v for v, d in zip(t[col], t["diverged"]) if v is not None and d is False]
        assert pct[col]["cases"] == len(vals) > 0
        assert pct[col]["p50"] == pytest.approx(np.percentile(vals, 50), rel=1e-12)
        assert pct[col]["max"] == max(vals)
    assert pct["e_max_alpha_deg"]["cases"] + pct["e_max_theta_deg"]["cases"] == pct["e_max_phi_deg"]["cases"]
    worst = json.loads((out / "summary.json").read_text())["worst"]
    for w in worst:
        assert w["e_max_deg"] is None or set(w["e_max_deg"]) in ({"phi", "alpha", "beta"}, {"phi", "theta", "beta"})


def test_without_pyarrow_the_campaign_writes_the_csv_and_its_summary(campaign, tmp_path):
    path, with_arrow, with_res = campaign
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.parquet").write_text("left by an earlier run")     # would no longer match the CSV
    res = batch("import sys; sys.modules['pyarrow'] = None", path, "--out", out, "--workers", 2)
    assert res.returncode == with_res.returncode == 1, res.stderr
    assert res.stderr == ""
    assert not (out / "results.parquet").exists()
    assert json.loads((out / "summary.json").read_text())["files"] == ["results.csv"]
    assert "results.parquet" not in res.stdout
    assert (out / "results.csv").read_text() == (with_arrow / "results.csv").read_text()


def test_without_pyarrow_a_passing_campaign_exits_0(tmp_path):
    path = tmp_path / "campaign.toml"
    path.write_text('[run]\nduration_s = 1.0\n[[grid]]\nplant = ["surrogate"]\nmaneuver = ["paper-fig3"]\n')
    res = batch("import sys; sys.modules['pyarrow'] = None", path, "--out", tmp_path / "out", "--workers", 1)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "out" / "results.csv").is_file() and (tmp_path / "out" / "summary.json").is_file()
    assert not (tmp_path / "out" / "results.parquet").exists()


def test_every_setting_and_output_has_a_column():
    names = {name for name, _, _ in results_table.COLUMNS}
    assert len(names) == len(results_table.COLUMNS)
    settings = set(GRID_AXES) | set(RunTable.model_fields) | {"draw", "seed", "params_rel", "estimates_rel", "fc_rel"}
    # not settings of a case; the gains; three or seven columns
    settings -= {"timeseries", "acmi", "law", "sensor_noise_deg"} | set(results_table.TRIPLES)
    assert settings <= names, settings - names
    assert {c for columns in results_table.TRIPLES.values() for c in columns} <= names
    labels = {n for labels, _, _ in OUTPUT_SETS.values() for n in labels}
    assert labels == set(results_table.OUTPUT_NAMES)


@pytest.mark.parametrize("key", sorted(k for k in SETTING_TYPES if k in results_table.TYPES))
def test_a_setting_of_another_type_than_its_column_is_refused(key):
    """The campaign schema is at least as strict as the results table: a value its column cannot
    hold, in [run] or on a grid axis, is bad input (not a case that fails, nor a column of mixed types)."""
    wrong = {results_table.FLOAT: "1.0", results_table.INT: 1.5, results_table.BOOL: "no",
             results_table.STRING: 1}[results_table.TYPES[key]]
    grid = {"maneuver": ["f16-fig1"]}
    if key in GRID_AXES:
        with pytest.raises(InputError, match=rf"grid\[1\]\.{key}\[1\]"):
            validate(CampaignFile, {"grid": [{**grid, key: [wrong]}]}, "c.toml")
    if key in RunTable.model_fields:
        with pytest.raises(InputError, match=rf"run\.{key}"):
            validate(CampaignFile, {"run": {key: wrong}, "grid": [grid]}, "c.toml")


@pytest.mark.parametrize("campaign_file", sorted((ROOT / "scripts").glob("*.toml")), ids=lambda p: p.name)
def test_shipped_campaigns_fit_the_schema(campaign_file):
    """Every setting of every case of the shipped campaigns is a value of its column's type."""
    _, cases = load_campaign(campaign_file)
    for spec in cases:
        summary = {"case_id": spec.id, "settings": spec.settings, "passed": False, "broken": ["not flown"]}
        row = results_table.row(summary)
        for key, value in spec.settings.items():
            if key in row:
                assert row[key] == value and results_table.fits(results_table.TYPES[key], value), (key, value)
        noise = spec.settings.get("sensor_noise_deg")
        if noise is not None:
            want = noise * 7 if isinstance(noise, list) and len(noise) == 1 else noise if isinstance(noise, list) \
                else [noise] * 7
            assert [row[c] for c in results_table.SENSOR_NOISE] == want


@pytest.mark.parametrize("line, message", [
    ('rate_hz = ["fast"]', "grid[1].rate_hz[1] must be a number, got 'fast'"),
    ("turbulence_seed = [1.5]", "grid[1].turbulence_seed[1] must be an integer, got 1.5"),
    ('projection = ["yes"]', "grid[1].projection[1] must be true or false, got 'yes'"),
    ("fc = [1]", "grid[1].fc[1] must be a string, got 1"),
])
def test_a_setting_of_the_wrong_type_is_bad_input(tmp_path, line, message):
    path = tmp_path / "bad.toml"
    path.write_text(f'[[grid]]\nplant = ["surrogate"]\nmaneuver = ["paper-fig3"]\n{line}\n')
    res = batch("", path, "--out", tmp_path / "out")
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and message in res.stderr, res.stderr


def test_a_setting_on_a_grid_axis_and_in_run_is_bad_input(tmp_path):
    """[run] would stand over the axis: the grid's cases would be one case under several names."""
    path = tmp_path / "both.toml"
    path.write_text('[run]\nsensor_seed = 1\n[[grid]]\nmaneuver = ["f16-fig1"]\n[[grid]]\nmaneuver = ["f16-fig1"]\n'
                    'sensor_seed = [0, 2]\n')
    res = batch("", path, "--out", tmp_path / "out")
    assert res.returncode == 2 and res.stderr.count("\n") == 1, res.stderr
    assert "grid[2].sensor_seed is set in [run] too" in res.stderr, res.stderr


def test_the_sensor_seed_is_a_grid_axis_of_distinct_cases(tmp_path):
    path = tmp_path / "seeds.toml"
    path.write_text('[[grid]]\nmaneuver = ["f16-fig1"]\nsensor_noise_deg = [0.05]\nsensor_seed = [0, 2, 3]\n')
    _, cases = load_campaign(path)
    assert sorted(c.settings["sensor_seed"] for c in cases) == [0, 2, 3]
    assert len({c.id for c in cases}) == 3


def test_an_aircraft_on_the_grid_names_its_cases_by_its_folder(tmp_path):
    # two aircraft flying maneuvers of the same name (their own fig1-FC1) are told apart by name
    path = tmp_path / "fleet.toml"
    path.write_text('[[grid]]\naircraft = ["f16", "aircraft/T38"]\nmaneuver = ["fig1-FC1"]\n'
                    '[[grid]]\nmaneuver = ["f16-fig1"]\n')
    _, cases = load_campaign(path)
    names = sorted(c.id.rsplit("-", 1)[0] for c in cases)
    assert names == ["T38-fig1-FC1-jsbsim", "f16-fig1-FC1-jsbsim", "f16-fig1-jsbsim"], names    # no axis, no name


def test_a_run_option_of_the_wrong_type_is_bad_input(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[run]\nwind_ned_fps = [1.0, 2.0]\n[[grid]]\nmaneuver = ["f16-fig1"]\n')
    res = batch("", path, "--out", tmp_path / "out")
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "run.wind_ned_fps needs at least 3 values, got [1.0, 2.0]" in res.stderr


def test_run_options_have_their_columns(tmp_path):
    """Wind, sensor and loop options flown on JSBSim land in their typed columns."""
    path = tmp_path / "campaign.toml"
    path.write_text('[run]\nduration_s = 0.5\nwind_ned_fps = [1, -2.0, 0.5]\nsensor_noise_deg = 0.01\n'
                    'sensor_delay_s = 0.002\nsensor_seed = 4\nautothrottle = false\nrecord_hz = 50\n'
                    '[[grid]]\nplant = ["jsbsim"]\nmaneuver = ["f16-fig1"]\nrate_hz = [500]\n')
    res = batch("", path, "--out", tmp_path / "out", "--workers", 1)
    assert res.returncode in (0, 1), res.stderr
    t = pq.read_table(tmp_path / "out" / "results.parquet").to_pylist()
    assert len(t) == 1 and t[0]["error"] is None
    want = {"wind_n_fps": 1.0, "wind_e_fps": -2.0, "wind_d_fps": 0.5, "sensor_noise_q_deg_s": 0.01,
            "sensor_noise_theta_deg": 0.01,
            "sensor_delay_s": 0.002, "sensor_seed": 4, "autothrottle": False, "record_hz": 50.0, "rate_hz": 500.0,
            "duration_s": 0.5, "sampled": None, "draw": None}
    assert {k: t[0][k] for k in want} == want
    header, rows = read_csv(tmp_path / "out" / "results.csv")
    cells = dict(zip(header, rows[0]))
    assert (cells["wind_n_fps"], cells["rate_hz"], cells["sensor_seed"], cells["sampled"]) == ("1.0", "500.0", "4", "")
