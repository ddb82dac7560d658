"""scripts/law_comparison_table.py: the README's table of a law_comparison campaign, from case
summaries written here (their fields as jsbadapt batch writes them)."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "law_comparison_table.py"
spec = importlib.util.spec_from_file_location("law_comparison_table", SCRIPT)
table = importlib.util.module_from_spec(spec)
spec.loader.exec_module(table)


def summary(law, turbulence_seed, sensor_seed, e_max, diverged=False, noise=True, aircraft="f16", maneuver="paper-fig3",
            oracle=False):
    return {"aircraft": aircraft, "oracle": oracle, "adaptation": "ls" if law == "least-squares" else "lyapunov", "command_filter": law == "constraint-aware",
            "maneuver": maneuver, "wind_ned_fps": [0.0, 0.0, 0.0], "gust": None, "turbulence": "light",
            "turbulence_seed": turbulence_seed, "sensor_noise_deg": [0.1] * 7 if noise else None,
            "sensor_delay_s": 0.01 if noise else 0.0, "rate_hz": 100.0, "e_max_deg": e_max, "diverged": diverged,
            "settings": {"maneuver": maneuver, "aircraft": aircraft, "turbulence": "light",
                         "turbulence_seed": turbulence_seed, "oracle": oracle, "initial_wu_fraction": 0.1,
                         **({"sensor_seed": sensor_seed} if noise else {})},
            "initial_wu_fraction": 0.1}


def write_cases(run_dir, cases):
    """The cases' summaries where jsbadapt batch writes them: ``run_dir/cases/<id>/summary.json``."""
    for i, s in enumerate(cases):
        (run_dir / "cases" / str(i)).mkdir(parents=True)
        (run_dir / "cases" / str(i) / "summary.json").write_text(json.dumps(s))


def test_the_table_pools_the_turbulence_and_noise_draws_and_names_them(tmp_path, capsys):
    rng = np.random.default_rng(3)
    cases = []
    for t in (1, 2, 3):
        for n in (0, 1):
            cases.append(summary("least-squares", t, n, rng.uniform(0.1, 1.0, 3).tolist()))
            cases.append(summary("paper", t, n, [99.0] * 3, diverged=True))
            cases.append(summary("constraint-aware", t, n, rng.uniform(1.0, 5.0, 3).tolist(), diverged=t == 1))
        cases.append(summary("least-squares", t, None, rng.uniform(0.1, 1.0, 3).tolist(), noise=False))
    write_cases(tmp_path, cases)
    table.main(str(tmp_path))
    rows = {r.split("|")[2].strip(): [c.strip() for c in r.split("|")[3:6]]
            for r in capsys.readouterr().out.splitlines()[2:]}
    assert set(rows) == {"light turbulence x3 + noise x2 + 10 ms delay", "light turbulence x3"}
    paper, cfb, ls = rows["light turbulence x3 + noise x2 + 10 ms delay"]
    assert paper == "6/6 diverged"
    flown = [s["e_max_deg"] for s in cases if s["command_filter"] and not s["diverged"]]
    assert cfb == "2/6 diverged; p95 " + ", ".join(f"{v:.2g}" for v in np.percentile(flown, 95, axis=0))
    flown = [s["e_max_deg"] for s in cases if s["adaptation"] == "ls" and s["sensor_noise_deg"]]
    assert ls == "p95 " + ", ".join(f"{v:.2g}" for v in np.percentile(flown, 95, axis=0))


def test_by_aircraft_a_row_an_aircraft_and_maneuver_a_column_a_disturbance(tmp_path, capsys):
    rng = np.random.default_rng(4)
    cases = [summary("least-squares", t, n, rng.uniform(0.1, 1.0, 3).tolist(), aircraft=ac, maneuver=m,
                     diverged=(ac, m, t, n) == ("aircraft/T38", "fig3-FC2", 2, 1))
             for ac in ("aircraft/T38", "A4") for m in ("fig1-FC1", "fig3-FC2") for t in (1, 2) for n in (0, 1)]
    cases += [summary("least-squares", t, None, rng.uniform(0.1, 1.0, 3).tolist(), noise=False, aircraft=ac, maneuver=m)
              for ac in ("aircraft/T38", "A4") for m in ("fig1-FC1", "fig3-FC2") for t in (1, 2, 3)]
    write_cases(tmp_path, cases)
    table.main(str(tmp_path), by="aircraft")
    lines = capsys.readouterr().out.splitlines()
    assert [c.strip() for c in lines[0].split("|")[1:-1]] == [
        "aircraft", "maneuver", "light turbulence x3", "light turbulence x2 + noise x2 + 10 ms delay"]
    rows = {tuple(c.strip() for c in r.split("|")[1:3]): [c.strip() for c in r.split("|")[3:5]] for r in lines[2:]}
    assert set(rows) == {(a, m) for a in ("T38", "A4") for m in ("fig1-FC1", "fig3-FC2")}
    mine = [s for s in cases if s["aircraft"] == "aircraft/T38" and s["maneuver"] == "fig3-FC2" and s["sensor_noise_deg"]]
    flown = [s["e_max_deg"] for s in mine if not s["diverged"]]
    assert rows[("T38", "fig3-FC2")][1] == "1/4 diverged; p95 " + ", ".join(
        f"{v:.2g}" for v in np.percentile(flown, 95, axis=0))


def test_by_start_the_identified_sets_flights_beside_the_10_percent_starts_and_their_ratio(tmp_path, capsys):
    # the ratio is the identified start's p95 over the 10 % start's, bold where it is the worse
    rng = np.random.default_rng(5)
    cases = [summary("least-squares", t, n, rng.uniform(0.1, 1.0, 3).tolist(), oracle=oracle)
             for t in (1, 2, 3) for n in (0, 1) for oracle in (False, True)]
    write_cases(tmp_path, cases)
    table.main(str(tmp_path), by="start")
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3
    row = [c.strip() for c in lines[2].split("|")[1:-1]]
    assert row[1] == "light turbulence x3 + noise x2 + 10 ms delay"
    p95 = [np.percentile([s["e_max_deg"] for s in cases if bool(s.get("oracle")) == o], 95, axis=0) for o in (False, True)]
    assert row[2:4] == ["p95 " + ", ".join(f"{v:.2g}" for v in e) for e in p95]
    r = p95[1] / p95[0]
    assert row[4] == ", ".join(f"**{v:.3f}**" if v > 1 else f"{v:.3f}" for v in r)
    assert "**" in row[4] and np.any(r <= 1)      # the draw holds both kinds
    # flight against flight: the same draws paired, whichever order the summaries come in
    mine = {(s["turbulence_seed"], s["settings"]["sensor_seed"]): np.array(s["e_max_deg"]) for s in cases if s["oracle"]}
    base = {(s["turbulence_seed"], s["settings"]["sensor_seed"]): np.array(s["e_max_deg"]) for s in cases
            if not s["oracle"]}
    worse = sum(mine[k] > 1.01 * base[k] for k in mine)
    fewer = sum(mine[k] < 0.99 * base[k] for k in mine)
    median = np.median([mine[k] / base[k] for k in mine], axis=0)
    assert row[5] == (f"worse {', '.join(map(str, worse))}, better {', '.join(map(str, fewer))} of 6; median "
                      + ", ".join(f"{v:.3f}" for v in median))
    assert lines[0].split("|")[3].strip() == "from 10 %"      # the cases' fraction, 0.1
    # a pair where one diverged is no pair, but the identified start's divergence is counted; worse
    # and better mean by more than 1 %; 0 over 0 is 1
    write_cases(tmp_path / "d", [summary("least-squares", 1, 0, [0.1] * 3, oracle=True),
                                 summary("least-squares", 1, 0, [0.2] * 3, diverged=True),
                                 summary("least-squares", 2, 0, [0.3, 0.2, 0.0], oracle=True),
                                 summary("least-squares", 2, 0, [0.2, 0.2, 0.0]),
                                 summary("least-squares", 3, 0, [0.2, 0.1, 0.2019], oracle=True),
                                 summary("least-squares", 3, 0, [0.2] * 3),
                                 summary("least-squares", 4, 0, [0.2] * 3, oracle=True, diverged=True),
                                 summary("least-squares", 4, 0, [0.2] * 3)])
    table.main(str(tmp_path / "d"), by="start")
    assert capsys.readouterr().out.splitlines()[2].split("|")[6].strip() == (
        "worse 1, 0, 0, better 0, 1, 0 of 2; median 1.250, 0.750, 1.005; 1 diverged where the fraction's flew")
    # one pair: the ratio of p95s says it
    write_cases(tmp_path / "one", [summary("least-squares", 1, 0, [0.1] * 3, oracle=True),
                                   summary("least-squares", 1, 0, [0.2] * 3)])
    table.main(str(tmp_path / "one"), by="start")
    assert capsys.readouterr().out.splitlines()[2].split("|")[6].strip() == ""
    # two flights of one start and the same settings cannot be paired
    write_cases(tmp_path / "twice", [summary("least-squares", 1, 0, [0.1] * 3, oracle=True),
                                     summary("least-squares", 1, 0, [0.2] * 3, oracle=True),
                                     summary("least-squares", 1, 0, [0.2] * 3)])
    with pytest.raises(SystemExit, match="two flights of the same settings"):
        table.main(str(tmp_path / "twice"), by="start")
    for by in ("law", "aircraft"):      # the other tables would pool the two starts
        with pytest.raises(SystemExit, match="--by start"):
            table.main(str(tmp_path), by=by)


@pytest.mark.parametrize("ned, name", [((0.0, -30.0, 0.0), "crosswind 30 ft/s from the east"),
                                       ((0.0, 30.0, 0.0), "crosswind 30 ft/s from the west"),
                                       ((-20.0, 0.0, 0.0), "wind 20 ft/s from the north"),
                                       ((10.0, 10.0, 0.0), "wind 10, 10, 0 ft/s NED")])
def test_a_wind_is_named_by_where_it_blows_from(ned, name):
    assert table.wind(ned) == name
