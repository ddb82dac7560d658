"""A campaign's resume and its summary, in-process: what counts as done, what a resume flies, and
the counts of the summary against the cases' own summaries on disk."""

import json
import re
import shutil
import tomllib

import aircraft_copies
import pytest

import numpy as np

from jsbadapt.campaign import (_group, _group_key, done_ids, flown_by, judge, load_campaign, run_campaign,
                               summarise)

CAMPAIGN = """name = "resume"
[run]
duration_s = 1.0
[bounds]
e_max_paper_factor = 2.0
[[grid]]
plant = ["surrogate"]
maneuver = ["paper-fig1", "paper-fig3"]
[monte_carlo]
draws = 2
seed = 3
estimates_rel = 0.2
"""


@pytest.fixture(scope="module")
def flown(tmp_path_factory, f16):
    """A campaign of four surrogate cases and two JSBSim cases that raise (an untrimmable flight
    condition; the draws are of every grid), flown once: (campaign file, output folder, the ids
    of the cases that raised)."""
    where = tmp_path_factory.mktemp("campaign")
    path = where / "campaign.toml"
    path.write_text(CAMPAIGN + f'[[grid]]\nplant = ["jsbsim"]\nadaptation = ["lyapunov"]\n'
                    f'aircraft = ["{aircraft_copies.untrimmable(f16, where)}"]\nfc = ["M25"]\nmaneuver = ["paper-fig3"]\n')
    run_campaign(path, where / "out", workers=1, progress=False)
    raised = {p.parent.name for p in (where / "out" / "cases").glob("*/summary.json")
              if "error" in json.loads(p.read_text())}
    assert len(raised) == 2
    return path, where / "out", raised


def copy_of(flown, tmp_path):
    path, out, raised = flown
    shutil.copytree(out, tmp_path / "out")
    return path, tmp_path / "out", raised


def case_summaries(out):
    return {p.parent.name: p for p in (out / "cases").glob("*/summary.json")}


def test_a_resume_flies_the_cases_without_a_summary_and_only_them(flown, tmp_path):
    path, out, raised = copy_of(flown, tmp_path)
    summaries = case_summaries(out)
    flown_ok = sorted(set(summaries) - raised)
    for case in flown_ok[:2]:
        summaries[case].unlink()
    before = {c: p.stat().st_mtime_ns for c, p in summaries.items() if p.exists()}
    run_campaign(path, out, workers=1, progress=False)
    # the cases that raised are not done either: the resume flies them again, with the two deleted
    again = {c for c, p in case_summaries(out).items() if before.get(c) != p.stat().st_mtime_ns}
    assert again == set(flown_ok[:2]) | raised


def cases_of(path):
    return load_campaign(path)[1]


def test_the_cases_done_are_those_with_a_summary_of_a_flight(flown):
    path, out, raised = flown
    assert done_ids(out, cases_of(path)) == (set(case_summaries(out)) - raised, [])


def test_a_case_flown_by_other_code_or_data_flies_again(flown, tmp_path, capsys):
    """A resume after the code, the aircraft data or JSBSim changed does not mix two laws in one
    table: a summary flown by other code (its ``flown_by`` another) is flown again, and said so."""
    path, out, raised = copy_of(flown, tmp_path)
    summaries = case_summaries(out)
    old = sorted(set(summaries) - raised)[0]
    s = json.loads(summaries[old].read_text())
    assert re.fullmatch("[0-9a-f]{16}", s["flown_by"])
    s["flown_by"] = "0" * 16
    summaries[old].write_text(json.dumps(s))
    assert done_ids(out, cases_of(path)) == (set(summaries) - raised - {old}, [old])
    before = {c: p.stat().st_mtime_ns for c, p in summaries.items()}
    run_campaign(path, out, workers=1, progress=False)
    again = {c for c, p in case_summaries(out).items() if before.get(c) != p.stat().st_mtime_ns}
    assert again == {old} | raised
    assert f"{out}: 1 of its 6 cases ({old}) was flown by other code or data" in capsys.readouterr().err
    assert json.loads(summaries[old].read_text())["flown_by"] != "0" * 16


def test_a_cases_flown_by_reads_its_aircraft_folder_and_maneuver_file_as_they_are_now(f16, tmp_path):
    """flown_by changes when the case's aircraft folder or maneuver file does (a comment is enough),
    in the same process: a notebook that edits a maneuver and runs the campaign again re-flies it."""
    from jsbadapt.data_path import find
    aircraft, maneuver = tmp_path / "f16", tmp_path / "m.toml"
    shutil.copytree(f16.directory, aircraft)
    shutil.copy(find("maneuvers", "paper-fig3"), maneuver)
    settings = {"aircraft": str(aircraft), "maneuver": str(maneuver)}
    before = flown_by(settings)
    assert flown_by(settings) == before and re.fullmatch("[0-9a-f]{16}", before)
    with open(aircraft / "aircraft.toml", "a") as f:
        f.write("# edited\n")
    after_aircraft = flown_by(settings)
    with open(maneuver, "a") as f:
        f.write("# edited\n")
    assert len({before, after_aircraft, flown_by(settings)}) == 3
    assert flown_by({"aircraft": str(aircraft), "maneuver": "paper-fig3"}) != flown_by(settings)
    campaign = tmp_path / "c.toml"
    campaign.write_text(f'name = "edit"\n[run]\nduration_s = 0.2\n[[grid]]\nplant = ["surrogate"]\n'
                        f'maneuver = ["{maneuver}"]\n')
    run_campaign(campaign, tmp_path / "out", workers=1, progress=False)
    (summary,) = case_summaries(tmp_path / "out").values()
    first = summary.stat().st_mtime_ns
    run_campaign(campaign, tmp_path / "out", workers=1, progress=False)
    assert summary.stat().st_mtime_ns == first      # nothing changed: nothing flies
    with open(maneuver, "a") as f:
        f.write("# edited again\n")
    run_campaign(campaign, tmp_path / "out", workers=1, progress=False)
    assert summary.stat().st_mtime_ns != first


def test_a_damaged_summary_is_not_done(flown, tmp_path):
    path, out, raised = copy_of(flown, tmp_path)
    summaries = case_summaries(out)
    damaged = sorted(set(summaries) - raised)[0]
    summaries[damaged].write_text(summaries[damaged].read_text()[:40])      # a write cut short
    assert done_ids(out, cases_of(path)) == (set(summaries) - raised - {damaged}, [])


def test_a_campaign_not_started_has_nothing_done(flown, tmp_path):
    assert done_ids(tmp_path / "never", cases_of(flown[0])) == (set(), [])


def test_the_campaign_summary_counts_its_cases_summaries(flown):
    path, out, _ = flown
    s = json.loads((out / "summary.json").read_text())
    cases = [json.loads(p.read_text()) for p in case_summaries(out).values()]
    passed = sum(c["passed"] for c in cases)
    errors = sum(1 for c in cases if "error" in c)
    diverged = sum(1 for c in cases if "error" not in c and c["diverged"])
    assert (s["cases"], s["done"], s["passed"], s["failed"], s["errors"], s["diverged"], s["pass_rate"]) == \
        (6, 6, passed, 6 - passed, errors, diverged, passed / 6)


def test_a_partly_flown_campaign_counts_only_its_finished_cases(flown, tmp_path):
    path, out, raised = copy_of(flown, tmp_path)
    summaries = case_summaries(out)
    for case in sorted(set(summaries) - raised)[:3]:
        summaries[case].unlink()
    meta, cases = load_campaign(path)
    s = summarise(out, cases, meta)
    assert (s["cases"], s["done"], s["errors"]) == (6, 3, 2)


def test_the_worst_cases_listed_first_are_those_that_raised(flown):
    _, out, raised = flown
    assert {w["case_id"] for w in json.loads((out / "summary.json").read_text())["worst"][:2]} == raised


def test_a_case_summary_holds_no_timing(flown):
    # results must not depend on the machine: the wall time is kept apart, in timing.json
    _, out, _ = flown
    summary = json.loads(next(iter(case_summaries(out).values())).read_text())
    assert not {"wall_time_s", "loop_wall_s"} & set(summary)


def test_a_cases_timing_is_kept_beside_its_summary(flown):
    _, out, _ = flown
    for case in case_summaries(out):
        assert json.loads((out / "cases" / case / "timing.json").read_text())["wall_time_s"] > 0


def test_a_case_summary_names_its_case_and_bounds(flown):
    path, out, _ = flown
    _, cases = load_campaign(path)
    for spec in cases:
        s = json.loads((out / "cases" / spec.id / "summary.json").read_text())
        assert (s["case_id"], s["settings"], s["bounds"]) == (spec.id, spec.settings, spec.bounds)


def flight(flown):
    """A surrogate case's summary that passed its bounds."""
    _, out, raised = flown
    return next(s for c, p in sorted(case_summaries(out).items()) if c not in raised
                for s in [json.loads(p.read_text())] if s["passed"])


def test_an_absolute_e_max_bound_breaks_only_the_outputs_above_it(flown):
    s = flight(flown)
    e = s["e_max_deg"]
    bound = [e[0] * 0.5, e[1] * 2.0, e[2] * 0.5]         # below the first and third, above the second
    broken = judge(s, {"e_max_deg": bound})
    assert [b.split()[1] for b in broken] == [s["outputs"][0], s["outputs"][2]]


def test_a_bound_met_with_equality_passes(flown):
    s = flight(flown)
    assert judge(s, {"e_max_deg": s["e_max_deg"], "final_error_deg": max(s["final_error_deg"])}) == []


def test_a_final_error_bound_below_the_final_error_breaks(flown):
    s = flight(flown)
    assert len(judge(s, {"final_error_deg": 0.5 * max(s["final_error_deg"])})) == 1


def test_the_paper_factor_bound_is_relative_to_the_papers_e_m(flown):
    s = flight(flown)
    paper = s["reference"]["e_max_deg"]
    factor = 0.99 * min(e / p for e, p in zip(s["e_max_deg"], paper))     # just below every output's ratio
    assert len(judge(s, {"e_max_paper_factor": factor})) == 3


def test_a_saturation_above_its_bound_breaks_the_case(flown):
    s = dict(flight(flown), saturation={"position": [0.2, 0.0, 0.0], "rate": [0.0, 0.1, 0.0]})
    assert judge(s, {"saturation_max": 0.15}) == ["saturated 20.00% of steps > 15.00%"]


def test_a_saturation_at_its_bound_passes(flown):
    s = dict(flight(flown), saturation={"position": [0.2, 0.0, 0.0], "rate": [0.0, 0.1, 0.0]})
    bound = tomllib.loads("saturation_max = 0.2")      # read from a file: another float object than the literal
    assert judge(s, bound) == []


def test_a_campaign_without_a_scheduler_flies_without_dask(tmp_path):
    # Dask is an optional extra (only --scheduler needs it); its Client(None) would start a local
    # cluster, so a campaign that took that path by mistake would still fly where Dask is installed
    import subprocess
    import sys
    path = tmp_path / "campaign.toml"
    path.write_text('[run]\nduration_s = 0.5\n[[grid]]\nplant = ["surrogate"]\nmaneuver = ["paper-fig3"]\n')
    code = ("import sys; sys.modules['dask'] = sys.modules['distributed'] = None; from jsbadapt.cli import main; "
            f"sys.exit(main(['batch', {str(path)!r}, '--out', {str(tmp_path / 'out')!r}, '--workers', '1', '--no-progress']))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_a_campaign_with_no_case_done_passes_none(flown, tmp_path):
    path, out, _ = copy_of(flown, tmp_path)
    for p in case_summaries(out).values():
        p.unlink()
    meta, cases = load_campaign(path)
    assert summarise(out, cases, meta)["pass_rate"] == 0.0


def groups_of(flown):
    _, out, _ = flown
    s = json.loads((out / "summary.json").read_text())
    cases = [json.loads(p.read_text()) for p in case_summaries(out).values()]
    return s["groups"], cases


def test_a_groups_percentiles_are_its_cases_median_and_95th(flown):
    groups, cases = groups_of(flown)
    checked = 0
    for g in groups:
        if g["e_max_deg"] is None:          # the group that raised: nothing flown
            continue
        e = np.array([c["e_max_deg"] for c in cases if _group_key(c["settings"]) == g["group"]])
        for i, name in enumerate(g["outputs"]):
            got = g["e_max_deg"][name]
            assert (got["p50"], got["p95"]) == pytest.approx((np.median(e[:, i]), np.quantile(e[:, i], 0.95)), rel=1e-12)
            checked += 1
    assert checked == 6


def test_a_groups_counts_are_its_cases(flown):
    groups, cases = groups_of(flown)
    for g in groups:
        members = [c for c in cases if _group_key(c["settings"]) == g["group"]]
        assert (g["cases"], g["passed"], g["errors"]) == (
            len(members), sum(c["passed"] for c in members), sum(1 for c in members if "error" in c))


def test_a_group_counts_its_diverged_cases(flown):
    _, cases = groups_of(flown)
    members = [c for c in cases if "error" not in c][:2]
    members = [dict(members[0], diverged=True), members[1]]
    assert _group("g", members)["diverged"] == 1


def resumed_with_progress(flown, tmp_path, capsys):
    """The campaign resumed on two workers with its progress bar, after two of its flights were
    deleted: (the bar's last state, the summaries of the cases flown again)."""
    path, out, raised = copy_of(flown, tmp_path)
    summaries = case_summaries(out)
    for case in sorted(set(summaries) - raised)[:2]:
        summaries[case].unlink()
    before = {c: p.stat().st_mtime_ns for c, p in case_summaries(out).items()}
    capsys.readouterr()
    run_campaign(path, out, workers=2, progress=True)
    bar = capsys.readouterr().err.replace("\r", "\n").strip().splitlines()[-1]
    again = [json.loads(p.read_text()) for c, p in case_summaries(out).items() if before.get(c) != p.stat().st_mtime_ns]
    return bar, again


def test_a_resumes_progress_bar_ends_at_every_case(flown, tmp_path, capsys):
    bar, again = resumed_with_progress(flown, tmp_path, capsys)
    assert len(again) == 4 and "6/6" in bar, bar


def test_a_resumes_progress_bar_counts_the_failures_it_flew(flown, tmp_path, capsys):
    bar, again = resumed_with_progress(flown, tmp_path, capsys)
    assert re.search(r"failed=(\d+)", bar).group(1) == str(sum(not s["passed"] for s in again)), bar


def test_an_oracle_axis_names_its_cases_and_leaves_the_others_ids_as_they_were(tmp_path):
    # resume finds a case by its id: a grid without the axis must keep the ids it had (its settings
    # hold no "oracle"), and the two starts of a grid with it must differ, the oracle's tagged
    body = 'plant = ["jsbsim"]\nmaneuver = ["paper-fig3"]\nrate_hz = [100.0]\n'
    plain, both = tmp_path / "plain.toml", tmp_path / "both.toml"
    plain.write_text('name = "c"\n[[grid]]\n' + body)
    both.write_text('name = "c"\n[[grid]]\n' + body + "oracle = [false, true]\n")
    (only,) = load_campaign(plain)[1]
    assert "oracle" not in only.settings and "oracle" not in only.id
    ids = [c.id for c in load_campaign(both)[1]]
    assert len(set(ids)) == 2 and only.id not in ids
    assert sum("-oracle-" in i for i in ids) == 1
