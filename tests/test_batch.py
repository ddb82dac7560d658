"""Campaigns: killed and resumed without loss, the same on a process pool and a Dask cluster."""

import json
import os
import signal
import subprocess
import sys
import time

import aircraft_copies
import pytest
from jsbadapt.campaign import _group_key

CAMPAIGN = """name = "test"
[run]
duration_s = {duration}
[bounds]
e_max_paper_factor = 2.0
[[grid]]
plant = ["surrogate"]
maneuver = ["paper-fig1", "paper-fig3"]
[monte_carlo]
draws = {draws}
seed = 11
params_rel = 0.3
estimates_rel = 0.2
fc_rel = 0.02
"""


def write_campaign(tmp_path, draws, duration, extra=""):
    path = tmp_path / "campaign.toml"
    path.write_text(CAMPAIGN.format(draws=draws, duration=duration) + extra)
    return path


def untrimmable_grid(f16, where):
    """A grid of one JSBSim case that raises as it flies: a flight condition its aircraft cannot trim at."""
    # the paper's law: the least-squares law needs the condition's identified set before it flies
    return (f'[[grid]]\nplant = ["jsbsim"]\nadaptation = ["lyapunov"]\n'
            f'aircraft = ["{aircraft_copies.untrimmable(f16, where)}"]\nfc = ["M25"]\nmaneuver = ["paper-fig3"]\n')


def batch(*argv, **kw):
    return subprocess.run([sys.executable, "-m", "jsbadapt", "batch", *map(str, argv), "--no-progress"],
                          capture_output=True, text=True, **kw)


def test_killed_campaign_resumes_and_loses_nothing(tmp_path):
    # 120 cases: four chunks of the vectorised surrogate, so that the kill finds some still to fly
    campaign = write_campaign(tmp_path, draws=60, duration=10.0)
    killed = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "jsbadapt", "batch", str(campaign), "--out", str(killed),
                             "--workers", "2", "--no-progress"], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    # a fresh clone compiles the kernels first (a minute on a loaded 2-core machine: 120 s once ran
    # out in CI); the deadline only stops a broken run
    deadline = time.time() + 600
    while time.time() < deadline and len(list(killed.glob("cases/*/summary.json"))) < 6:
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = {p: p.stat().st_mtime_ns for p in killed.glob("cases/*/summary.json")}
    assert 6 <= len(finished) < 120, len(finished)
    res = batch(campaign, "--out", killed, "--workers", "2")
    # the cases finished before the kill are not flown again
    assert {p: p.stat().st_mtime_ns for p in finished} == finished
    summaries = list(killed.glob("cases/*/summary.json"))
    assert len(summaries) == 120
    rows = (killed / "results.csv").read_text().splitlines()
    ids = [r.split(",")[0] for r in rows[1:]]
    assert len(ids) == 120 and len(set(ids)) == 120
    # an uninterrupted run, on one worker: the same results
    fresh = tmp_path / "fresh"
    res2 = batch(campaign, "--out", fresh, "--workers", "1")
    assert (fresh / "results.csv").read_text() == (killed / "results.csv").read_text()
    s = json.loads((fresh / "summary.json").read_text())
    assert s["cases"] == s["done"] == 120 and s["passed"] + s["failed"] == 120
    # exit 1 exactly when a case failed its bounds, for the resumed run as for the fresh one
    want = 1 if s["failed"] else 0
    assert (res.returncode, res2.returncode) == (want, want), res.stderr + res2.stderr


def test_dask_local_cluster_gives_the_process_pool_results(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    campaign = write_campaign(tmp_path, draws=3, duration=2.0)
    res = batch(campaign, "--out", tmp_path / "pool", "--workers", "2")
    assert res.returncode == 0, res.stdout + res.stderr
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        res = batch(campaign, "--out", tmp_path / "dask", "--scheduler", cluster.scheduler_address)
    assert res.returncode == 0, res.stdout + res.stderr
    assert (tmp_path / "dask" / "results.csv").read_text() == (tmp_path / "pool" / "results.csv").read_text()


def test_exit_codes_and_a_case_that_raises(tmp_path, f16):
    campaign = write_campaign(tmp_path, draws=1, duration=1.0, extra=untrimmable_grid(f16, tmp_path))
    res = batch(campaign, "--out", tmp_path / "out", "--workers", "1")
    assert res.returncode == 1
    assert "1 failed" in res.stdout and "cannot trim" in res.stdout
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["done"] == 3 and s["errors"] == 1 and s["passed"] == 2
    # bounds a case cannot meet: exit 1
    tight = write_campaign(tmp_path, draws=1, duration=1.0, extra="")
    tight.write_text(tight.read_text().replace("e_max_paper_factor = 2.0", "e_max_deg = 1e-6"))
    assert batch(tight, "--out", tmp_path / "tight", "--workers", "1").returncode == 1
    # bad input: exit 2, one line
    bad = tmp_path / "bad.toml"
    bad.write_text(CAMPAIGN.format(draws=1, duration=1.0).replace("[bounds]", "[bounds]\ne_max_pct = 3"))
    res = batch(bad, "--out", tmp_path / "bad")
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "unknown key 'e_max_pct'" in res.stderr


@pytest.mark.parametrize("grid,message", [
    ('plant = ["surrogate"]\naircraft = ["no-such-aircraft"]\nmaneuver = ["paper-fig1"]\n', "unknown aircraft"),
    ('plant = ["surrogate"]\nmaneuver = ["no-such-maneuver"]\n', "unknown maneuver"),
    ('plant = ["surrogate"]\nmaneuver = ["paper-fig1"]\nrate_hz = [0.01]\n', "is not one step of the loop"),
])
def test_a_bad_case_flies_nothing_and_names_itself(tmp_path, grid, message):
    campaign = write_campaign(tmp_path, draws=2, duration=1.0, extra="[[grid]]\n" + grid)
    res = batch(campaign, "--out", tmp_path / "out", "--workers", "1")
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and message in res.stderr, res.stderr
    assert f"{campaign}: case " in res.stderr and res.stdout == ""
    assert not (tmp_path / "out" / "cases").exists()


def test_resume_flies_again_the_cases_that_raised(tmp_path, f16):
    campaign = write_campaign(tmp_path, draws=1, duration=1.0, extra=untrimmable_grid(f16, tmp_path))
    untrimmable = tmp_path / "f16-m25"
    assert batch(campaign, "--out", tmp_path / "out", "--workers", "1").returncode == 1
    cases = {p.parent.name: p.stat().st_mtime_ns for p in (tmp_path / "out" / "cases").glob("*/summary.json")}
    # the aircraft mended: the resume flies the case that raised, and only it
    text = (untrimmable / "aircraft.toml").read_text()
    (untrimmable / "aircraft.toml").write_text(text.replace("mach = 2.5", "mach = 0.7"))
    assert batch(campaign, "--out", tmp_path / "out", "--workers", "1").returncode == 0
    again = {p.parent.name: p.stat().st_mtime_ns for p in (tmp_path / "out" / "cases").glob("*/summary.json")}
    changed = [c for c in cases if again[c] != cases[c]]
    assert len(changed) == 1 and "error" not in json.loads(
        (tmp_path / "out" / "cases" / changed[0] / "summary.json").read_text())


def test_resumed_campaign_is_judged_by_its_bounds_now(tmp_path):
    path = write_campaign(tmp_path, 2, 2.0)
    out = tmp_path / "out"
    first = batch(path, "--out", out, "--workers", 1)
    assert first.returncode == 0, first.stderr
    flown = {p: p.stat().st_mtime_ns for p in (out / "cases").glob("*/summary.json")}
    path.write_text(path.read_text().replace("e_max_paper_factor = 2.0", "e_max_paper_factor = 0.001"))
    again = batch(path, "--out", out, "--workers", 1)
    assert again.returncode == 1
    assert {p: p.stat().st_mtime_ns for p in (out / "cases").glob("*/summary.json")} == flown   # nothing flown again
    s = json.loads((out / "summary.json").read_text())
    assert s["passed"] == 0 and s["failed"] == 4
    assert "x paper" in s["worst"][0]["broken"][0]
    groups = {g["group"]: g for g in s["groups"]}
    assert len(groups) == 2 and all(g["cases"] == 2 and g["passed"] == 0 for g in groups.values())
    cases = [json.loads(p.read_text()) for p in flown]
    for g in groups.values():      # each output's own figures, by name (alpha and theta never share a column)
        members = [c for c in cases if _group_key(c["settings"]) == g["group"] and not c["diverged"]]
        assert list(g["e_max_deg"]) == g["outputs"] == members[0]["outputs"]
        for i, name in enumerate(g["outputs"]):
            assert g["e_max_deg"][name]["max"] == max(c["e_max_deg"][i] for c in members)


def test_a_scheduler_that_never_answers_times_out(tmp_path):
    import socket
    import threading
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    held = []
    stop = threading.Event()

    def accept_and_say_nothing():
        server.settimeout(0.5)
        while not stop.is_set():
            try:
                held.append(server.accept()[0])
            except OSError:
                pass

    threading.Thread(target=accept_and_say_nothing, daemon=True).start()
    try:
        t0 = time.monotonic()
        res = batch(write_campaign(tmp_path, draws=1, duration=1.0), "--out", tmp_path / "out",
                    "--scheduler", f"tcp://127.0.0.1:{server.getsockname()[1]}", timeout=60)
        took = time.monotonic() - t0
    finally:
        stop.set()
        for c in held:
            c.close()
        server.close()
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "no answer in 10 s" in res.stderr, res.stderr
    assert took < 40 and held          # it was reached, and given up on at its timeout (it hung past 75 s)
