"""Headless campaigns: a grid of cases and Monte Carlo draws, flown in parallel, resumable.

A campaign file (TOML)::

    name = "ci"
    [run]                                # options of every case (those of `jsbadapt fly`)
    duration_s = 4.0                     # optional: override the maneuvers' durations
    timeseries = false                   # also keep each case's timeseries.csv
    acmi = false                         # also write each JSBSim case's Tacview recording, flight.acmi
    [run.law]                            # gains, as in a --law file
    c11 = 12.726
    [bounds]                             # pass bounds of every case
    e_max_paper_factor = 2.0             # e_max <= factor x the maneuver's published e_m
    e_max_deg = [1.0, 0.5, 0.1]          # and/or absolute bounds
    final_error_deg = 0.1
    diverged = false                     # a divergence fails the case (the default)
    saturation_max = 0.0                 # largest share of steps a surface may sit at a limit
    [[grid]]                             # a grid: the product of its axes; several grids add up
    plant = ["surrogate", "jsbsim"]
    aircraft = ["f16"]
    fc = ["FC1", "FC2"]                  # optional: default the maneuver's
    maneuver = ["f16-fig1"]
    rate_hz = [1000.0]
    initial_wu_fraction = [0.5]
    turbulence = ["light", "moderate"]   # JSBSim cases: MIL-F-8785C turbulence
    turbulence_seed = [1, 2, 3]
    projection = [true]                  # Remark 1 (false: the paper's plain law)
    command_filter = [false, true]       # the constraint-aware law (its gains: the aircraft's file)
    [grid.bounds]                        # bounds of this grid's cases, over the campaign's
    e_max_paper_factor = 1.0
    [monte_carlo]                        # optional: draws of every grid case
    draws = 20
    seed = 1
    params_rel = 0.5                     # surrogate truth: each of w1, w2, wu x U(1 - r, 1 + r) (surrogate cases)
    estimates_rel = 0.2                  # initial estimates x U(1 - r, 1 + r)
    fc_rel = 0.02                        # flight condition: Mach (JSBSim) or V (surrogate) x U(1 - r, 1 + r)

``[run]`` also takes ``wind_ned_fps``, ``sensor_noise_deg`` (1 or 7), ``sensor_delay_s``,
``sensor_seed``, ``projection``, ``command_filter``, ``surface_limits`` (the surrogate's
actuators: the aircraft's position and rate limits, the law sampled), ``fdm_rate_hz`` (JSBSim's
rate, the law's command held between its samples), ``gust_fps``, ``gust_direction_ned``,
``gust_start_s`` and ``gust_durations_s`` (a 1-cosine gust); ``fdm_rate_hz``, ``gust_fps``,
``wind_ned_fps``, ``sensor_noise_deg``, ``sensor_delay_s``, ``sensor_seed`` (draws of the noise,
pooled in a group as the turbulence's seeds are) and ``adaptation`` (the law's update:
``lyapunov`` or ``ls``) are grid axes too.

Every case has a stable id (its name and a hash of its settings); its draws come from the seed
and that id alone, so results do not depend on the number of workers or the order cases run.
Each finished case's summary is written atomically to ``DIR/cases/<id>/summary.json``; a
campaign started again with the same command flies only the cases without one, or whose summary
was flown by other code or data (:func:`flown_by`: a resume after the law's defaults changed
would otherwise mix two laws in one table). ``results.csv``
(and ``results.parquet``) then hold one row a case in the columns of :mod:`jsbadapt.results_table`,
whose types the settings must have. The file's schema is :class:`jsbadapt.schemas.CampaignFile` (its
reference in `docs/file-formats.md`): a setting of another type, or out of its range, is bad input.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import sys
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from . import results_table, schemas
from .errors import InputError
from .files import json_text, read_toml

@dataclass(frozen=True)
class CaseSpec:
    """One case of a campaign: its id and everything needed to fly and judge it (plain data)."""

    id: str
    settings: dict     # grid values, run options and the draw's perturbations
    bounds: dict
    flown_by: str = ""     # :func:`flown_by`, stamped by the campaign that flies it


def load_campaign(path: str | Path) -> tuple[dict, list[CaseSpec]]:
    """Read and expand a campaign file into its cases (every problem an :class:`InputError`)."""
    path = Path(path)
    where = str(path)
    campaign = schemas.validate(schemas.CampaignFile, read_toml(path, "campaign"), where)
    run = campaign.run.values()
    bounds = campaign.bounds.values()
    mc = campaign.monte_carlo.values() if campaign.monte_carlo is not None else {}
    draws, seed = (campaign.monte_carlo.draws, campaign.monte_carlo.seed) if mc else (1, 0)
    rels = {k: mc.get(k, 0.0) for k in ("params_rel", "estimates_rel", "fc_rel")}
    cases, seen = [], set()
    for number, grid in enumerate(campaign.grid, 1):
        axes_given = grid.values()
        gb = axes_given.pop("bounds", {})
        twice = sorted(set(axes_given) & set(run))
        if twice:   # [run] would stand over the axis: its cases would be one case under several names
            raise InputError(f"{where}: grid[{number}].{twice[0]} is set in [run] too; set it in one of them")
        axes = [[(axis, v) for v in axes_given.get(axis, [None])] for axis in schemas.GRID_AXES]
        for combo in itertools.product(*axes):
            base = {k: v for k, v in combo if v is not None}
            base.setdefault("plant", "jsbsim")
            base.setdefault("aircraft", "f16")
            for d in range(draws):
                settings = dict(base, **{k: v for k, v in run.items() if k not in ("timeseries", "acmi")})
                if mc:
                    settings.update(draw=d, seed=seed, **{k: v for k, v in rels.items() if v})
                key = json.dumps(settings, sort_keys=True)
                # an aircraft on the grid names its cases (a folder's name: the maneuver may be its own)
                tags = [Path(base["aircraft"]).name] if "aircraft" in axes_given else []
                tags += [str(base[a]) for a in ("maneuver", "plant", "fc", "turbulence") if a in base]
                tags += [f"{fmt}".format(base[a]) for a, fmt in (("turbulence_seed", "s{}"), ("sensor_seed", "n{}"),
                                                                   ("rate_hz", "{:g}Hz"), ("initial_wu_fraction", "wu{:g}"))
                         if a in base]
                if base.get("oracle"):
                    tags.append("oracle")
                if base.get("projection") is False:
                    tags.append("plain")
                if settings.get("command_filter"):
                    tags.append("cf")
                cid = "-".join(tags) + (f"-d{d:03d}" if mc else "") + "-" + hashlib.sha256(key.encode()).hexdigest()[:8]
                cid = cid.replace("/", "_").replace(".toml", "")
                if cid in seen:
                    continue
                seen.add(cid)
                cases.append(CaseSpec(cid, settings, {**bounds, **gb}))
    meta = {"name": campaign.name or path.stem, "timeseries": campaign.run.timeseries,
            "record_hz": campaign.run.record_hz, "acmi": campaign.run.acmi, "n_cases": len(cases)}
    return meta, cases


def _draw(settings: dict) -> dict:
    """The case's perturbations, from its seed and its own settings only."""
    if "draw" not in settings:
        return {}
    digest = hashlib.sha256(json.dumps({k: v for k, v in settings.items()}, sort_keys=True).encode()).digest()
    rng = np.random.default_rng([settings["seed"], int.from_bytes(digest[:8], "little")])
    out = {}
    p, e, f = (settings.get(k, 0.0) for k in ("params_rel", "estimates_rel", "fc_rel"))
    # always draw all three, so adding one perturbation does not shift the others
    ps, es, fs = rng.uniform(-1, 1, 23), rng.uniform(-1, 1, 23), rng.uniform(-1, 1)
    if p and settings.get("plant") == "surrogate":    # JSBSim's truth is its own
        out["params_scale"] = tuple(1.0 + p * ps)
    if e:
        out["estimates_scale"] = tuple(1.0 + e * es)
    if f:
        out["mach_scale"] = float(1.0 + f * fs)
    return out


def make_case(settings: dict):
    from .case import Case, law_for
    values = dict(settings.get("law", {}))
    # the law table's initial estimates are the case's, not gains
    estimates = values.pop("initial_estimates", {})
    fraction = values.pop("initial_wu_fraction", None)
    if settings.get("adaptation") is not None:
        values["adaptation"] = settings["adaptation"]
    law = law_for(settings.get("aircraft", Case.aircraft), bool(settings.get("command_filter")), values,
                  rate_hz=float(settings.get("rate_hz") or Case.rate_hz), plant=settings.get("plant") or Case.plant,
                  initial_estimates=estimates, oracle=bool(settings.get("oracle")))
    kw = {k: settings[k] for k in ("plant", "aircraft", "fc", "maneuver", "duration_s", "initial_wu_fraction",
                                   "autothrottle", "sampled", "turbulence", "turbulence_seed", "projection", "oracle",
                                   "command_filter", "surface_limits")
          if settings.get(k) is not None}
    for key in ("wind_ned_fps", "sensor_noise_deg", "gust_direction_ned", "gust_durations_s"):
        if settings.get(key) is not None:
            kw[key] = tuple(np.atleast_1d(settings[key]))
    for key in ("sensor_delay_s", "sensor_seed", "gust_fps", "gust_start_s"):
        if settings.get(key) is not None:
            kw[key] = settings[key]
    for key in ("rate_hz", "fdm_rate_hz"):
        if settings.get(key) is not None:
            kw[key] = float(settings[key])
    if fraction is not None:
        kw.setdefault("initial_wu_fraction", fraction)       # a grid's or [run]'s value stands over the law table's
    return Case(law=law, initial_estimates=estimates, **kw, **_draw(settings))


def judge(summary: dict, bounds: dict) -> list[str]:
    """The bounds a case's summary breaks (empty: it passed)."""
    broken = []
    if summary.get("error"):
        return [f"error: {summary['error']}"]
    if summary["diverged"] and not bounds.get("diverged", False):
        broken.append(f"diverged at {summary['diverged_at_s']:.3f} s: {summary['reason']}")
    e = summary["e_max_deg"]
    factor = bounds.get("e_max_paper_factor")
    paper = (summary.get("reference") or {}).get("e_max_deg")
    if factor is not None and paper:
        for name, v, p in zip(summary["outputs"], e, paper):
            if not v <= factor * p:
                broken.append(f"e_max {name} {v:.4g} deg > {factor:g} x paper {p:g}")
    if "e_max_deg" in bounds:
        lim = np.broadcast_to(np.asarray(bounds["e_max_deg"], float), (3,))
        for name, v, b in zip(summary["outputs"], e, lim):
            if not v <= b:
                broken.append(f"e_max {name} {v:.4g} deg > {b:g}")
    if "final_error_deg" in bounds and not summary["diverged"]:
        if not max(summary["final_error_deg"]) <= bounds["final_error_deg"]:
            broken.append(f"final error {max(summary['final_error_deg']):.3g} deg > {bounds['final_error_deg']:g}")
    sat = summary.get("saturation")
    if "saturation_max" in bounds and sat:
        worst = max(max(sat["position"]), max(sat["rate"]))
        if worst > bounds["saturation_max"]:
            broken.append(f"saturated {worst:.2%} of steps > {bounds['saturation_max']:.2%}")
    return broken


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _finish_case(spec: CaseSpec, out_dir: str, summary: dict, wall_s: float) -> dict:
    """Judge a case's summary and write it (atomically: a summary on disk is a case done)."""
    case_dir = Path(out_dir) / "cases" / spec.id
    case_dir.mkdir(parents=True, exist_ok=True)
    summary.pop("wall_time_s", None)
    summary.pop("loop_wall_s", None)
    summary["case_id"] = spec.id
    summary["flown_by"] = spec.flown_by or flown_by(spec.settings)
    summary["settings"] = spec.settings
    summary["bounds"] = spec.bounds
    broken = judge(summary, spec.bounds)
    summary["passed"] = not broken
    summary["broken"] = broken
    _atomic_write(case_dir / "summary.json", json_text(summary))
    # timing is kept beside the summary, out of the results, which must not depend on the machine
    _atomic_write(case_dir / "timing.json", json_text({"wall_time_s": wall_s}, indent=None))
    return summary


def run_case(spec: CaseSpec, out_dir: str, timeseries: bool = False, record_hz: float = 100.0,
             acmi: bool = False) -> dict:
    """Fly one case and write its summary (and its time series, and a JSBSim case's Tacview
    recording where asked); a case that raises is recorded as failed."""
    from .runner import fly
    t0 = time.perf_counter()
    try:
        case = make_case(spec.settings)
        result, summary = fly(case)
        case_dir = Path(out_dir) / "cases" / spec.id
        if timeseries or acmi:
            case_dir.mkdir(parents=True, exist_ok=True)
        if timeseries:
            tmp = case_dir / ".timeseries.csv.tmp"
            result.write_timeseries(tmp, every=max(1, int(round(1.0 / (result.dt_s * record_hz)))))
            os.replace(tmp, case_dir / "timeseries.csv")
        if acmi and case.plant == "jsbsim":
            from . import acmi as acmi_mod
            from .aircraft import load_aircraft
            acmi_mod.write_run(case_dir / acmi_mod.RUN_FILE, result, summary, load_aircraft(case.aircraft),
                               summary["fc"], record_hz)
    except Exception as exc:    # recorded, and the campaign goes on
        summary = {"error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc(limit=5)}
    return _finish_case(spec, out_dir, summary, time.perf_counter() - t0)


def run_surrogate_chunk(specs: list, out_dir: str, timeseries: bool = False, record_hz: float = 100.0,
                        acmi: bool = False) -> list:
    """Surrogate cases flown together in one compiled program (the same summaries as one by one);
    if any of them cannot be prepared, each is flown alone so that only it fails."""
    from .runner import fly_surrogate_batch
    t0 = time.perf_counter()
    try:
        summaries = fly_surrogate_batch([make_case(s.settings) for s in specs])
    except Exception:
        return [run_case(s, out_dir, timeseries, record_hz, acmi) for s in specs]
    wall = (time.perf_counter() - t0) / len(specs)
    return [_finish_case(s, out_dir, summary, wall) for s, summary in zip(specs, summaries)]


def _digest(h, root: Path) -> None:
    for path in sorted(p for p in root.rglob("*") if p.is_file() and "__pycache__" not in p.parts):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())


def _package_digest() -> str:
    import jsbsim
    h = hashlib.sha256(jsbsim.__version__.encode())
    _digest(h, Path(__file__).resolve().parent)
    return h.hexdigest()


def _data_digest(aircraft: str, maneuver: str) -> str:
    from . import data_path
    from .aircraft import find_aircraft_dir
    h = hashlib.sha256()
    try:
        _digest(h, find_aircraft_dir(aircraft))
    except InputError:          # a case that cannot load fails as itself, when it flies
        h.update(b"no aircraft")
    found = Path(maneuver) if Path(maneuver).is_file() else data_path.find("maneuvers", maneuver)
    if found is not None:
        h.update(found.read_bytes())
    return h.hexdigest()


def flown_by(settings: dict, package: str | None = None, data=None) -> str:
    """What a case's result depends on beside its settings: this package's code and data and
    JSBSim's version, the case's aircraft folder and its maneuver file, read now (a digest, 16 hex
    digits; ``package`` the package's digest and ``data`` a function (aircraft, maneuver) -> the
    data's, where a caller digests many cases at once)."""
    from .case import Case
    key = (str(settings.get("aircraft") or Case.aircraft), str(settings.get("maneuver") or Case.maneuver))
    digest = (data or _data_digest)(*key)
    return hashlib.sha256(((package or _package_digest()) + digest).encode()).hexdigest()[:16]


def stamped(cases: list[CaseSpec]) -> list[CaseSpec]:
    """``cases`` with their :func:`flown_by`, the files read once for all of them."""
    package = _package_digest()
    data = functools.lru_cache(maxsize=None)(_data_digest)
    return [replace(c, flown_by=flown_by(c.settings, package, data)) for c in cases]


def done_ids(out_dir: Path, cases: list[CaseSpec]) -> tuple[set[str], list[str]]:
    """The ``cases`` (:func:`stamped`) flown to an end by this code on this data, and the ids of those
    flown by other code or data, or before summaries said which (they fly again); a case that
    raised is not done, and a resume flies it again."""
    folder = out_dir / "cases"
    done, stale = set(), []
    for spec in stamped(cases) if any(not c.flown_by for c in cases) else cases:
        try:
            summary = json.loads((folder / spec.id / "summary.json").read_text())
        except (OSError, ValueError):     # not flown, or damaged: not done
            continue
        if "error" in summary:
            continue
        if summary.get("flown_by") == spec.flown_by:
            done.add(spec.id)
        else:
            stale.append(spec.id)
    return done, stale


def check_cases(cases: list[CaseSpec], where: str) -> None:
    """Every case's input, before the first one flies: an :class:`InputError` naming the case. One case
    of those that differ only in their draws stands for all (a draw makes no input invalid)."""
    from .case import prepare
    seen = set()
    for spec in cases:
        key = json.dumps({k: v for k, v in spec.settings.items() if k not in _SAMPLE_KEYS}, sort_keys=True)
        if key in seen:
            continue
        seen.add(key)
        try:
            prepare(make_case(spec.settings))
        except InputError as exc:
            raise InputError(f"{where}: case {spec.id}: {exc}") from None


def _progress(total: int, initial: int):
    from tqdm import tqdm
    return tqdm(total=total, initial=initial, unit="case", desc="cases", file=sys.stderr,
                mininterval=0.5, smoothing=0.1, dynamic_ncols=True)


def run_campaign(campaign: str | Path, out_dir: str | Path, workers: int | None = None,
                 scheduler: str | None = None, progress: bool = True) -> dict:
    """Fly every case not yet done; then write ``results.csv`` (and ``results.parquet``, with
    pyarrow) and ``summary.json``; return the summary."""
    meta, cases = load_campaign(campaign)
    check_cases(cases, str(campaign))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _atomic_write(out / "campaign.json", json_text({"campaign": str(campaign), **meta}))
    cases = stamped(cases)
    done, stale = done_ids(out, cases)
    if stale:
        one = len(stale) == 1
        print(f"{out}: {len(stale)} of its {len(cases)} cases ({stale[0]}{'' if one else ', ...'}) "
              f"{'was' if one else 'were'} flown by other code or data, or by a jsbadapt that did not record "
              f"which: {'it flies' if one else 'they fly'} again", file=sys.stderr)
    todo = [c for c in cases if c.id not in done]
    failed = 0
    bar = _progress(len(cases), len(cases) - len(todo)) if progress else None

    def finished(summary: dict) -> None:
        nonlocal failed
        failed += not summary["passed"]
        if bar is not None:
            bar.set_postfix(failed=failed, refresh=False)
            bar.update(1)

    args = (str(out), meta["timeseries"], meta["record_hz"], meta["acmi"])
    tasks = _tasks(todo, meta["timeseries"])
    if scheduler:
        _run_dask(tasks, args, scheduler, finished)
    elif todo:
        workers = workers or os.cpu_count() or 1
        if workers == 1:
            for fn, payload in tasks:
                for summary in _as_list(fn(payload, *args)):
                    finished(summary)
        else:
            ctx = multiprocessing.get_context(START_METHOD)
            with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, **_pinning(workers, ctx)) as pool:
                pending = {pool.submit(fn, payload, *args) for fn, payload in tasks}
                while pending:
                    ready, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for fut in ready:
                        for summary in _as_list(fut.result()):
                            finished(summary)
    if bar is not None:
        bar.close()
    return summarise(out, cases, meta)


# fresh worker processes: forked ones share the parent's pages copy-on-write, and ran each case 26 %
# slower side by side (each loads the compiled kernels from numba's cache, 0.3 s, in parallel)
START_METHOD = "forkserver"

# surrogate cases go in chunks to the vectorised surrogate: big enough to pay, small enough that a
# killed campaign loses little
SURROGATE_CHUNK = 32


def _tasks(todo: list, timeseries: bool) -> list:
    """(function, payload) pairs: chunks of batchable surrogate cases, and single cases."""
    from .runner import batchable
    chunk, tasks = [], []
    for spec in todo:
        try:
            vectorised = not timeseries and batchable(make_case(spec.settings))
        except Exception:         # the case's own run reports what is wrong with it
            vectorised = False
        if vectorised:
            chunk.append(spec)
            if len(chunk) == SURROGATE_CHUNK:
                tasks.append((run_surrogate_chunk, chunk))
                chunk = []
        else:
            tasks.append((run_case, spec))
    if chunk:
        tasks.append((run_surrogate_chunk, chunk))
    return tasks


def _pin_worker(counter, cores) -> None:
    with counter.get_lock():
        i = counter.value
        counter.value += 1
    os.sched_setaffinity(0, {cores[i % len(cores)]})


def _pinning(workers: int, ctx) -> dict:
    """Pool options that pin each worker to its own core, when there are cores enough: here two
    unpinned JSBSim processes ran 24 % slower side by side than alone, pinned 2 %."""
    if not hasattr(os, "sched_getaffinity"):
        return {}
    cores = sorted(os.sched_getaffinity(0))
    if workers > len(cores):
        return {}
    return {"initializer": _pin_worker, "initargs": (ctx.Value("i", 0), cores)}


def _as_list(result) -> list:
    return result if isinstance(result, list) else [result]


SCHEDULER_TIMEOUT_S = 10.0


def _connect(Client, address: str, timeout_s: float):
    """A Dask client of the scheduler at ``address``, or an :class:`InputError` within ``timeout_s``.

    Client's own timeout covers the connection, not the handshake after it: a server that accepts
    and never answers held it past 75 s. So the client is made in a daemon thread, abandoned at the
    deadline (a daemon thread does not keep the process alive)."""
    import threading
    box: dict = {}

    def connect() -> None:
        try:
            box["client"] = Client(address, timeout=f"{timeout_s:g}s")
        except Exception as exc:     # reported below as the scheduler's problem
            box["error"] = exc

    thread = threading.Thread(target=connect, daemon=True)
    thread.start()
    thread.join(timeout_s + 2.0)
    if "client" in box:
        return box["client"]
    why = f"{type(box['error']).__name__}: {box['error']}" if "error" in box else f"no answer in {timeout_s:g} s"
    raise InputError(f"cannot reach the Dask scheduler at {address}: {why}")


def _run_dask(tasks, args, address: str, finished) -> None:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise InputError("--scheduler needs Dask: pip install 'jsbadapt[dask]'") from None
    client = _connect(Client, address, SCHEDULER_TIMEOUT_S)
    with client:
        futures = [client.submit(fn, payload, *args, pure=False) for fn, payload in tasks]
        for fut in as_completed(futures):
            for summary in _as_list(fut.result()):
                finished(summary)


def summarise(out: Path, cases: list[CaseSpec], meta: dict) -> dict:
    summaries = []
    for spec in sorted(cases, key=lambda c: c.id):
        path = out / "cases" / spec.id / "summary.json"
        if path.is_file():
            # judged again against the campaign's bounds now: a resumed campaign may have changed them
            s = json.loads(path.read_text())
            s["bounds"] = spec.bounds
            s["broken"] = judge(s, spec.bounds)
            s["passed"] = not s["broken"]
            summaries.append(s)
    rows = [results_table.row(s) for s in summaries]
    results_table.write_csv(rows, out / "results.csv")
    files = ["results.csv"]
    if results_table.write_parquet(rows, out / "results.parquet"):
        files.append("results.parquet")
    passed = [s for s in summaries if s["passed"]]
    errors = [s for s in summaries if s.get("error")]
    flown = [s for s in summaries if not s.get("error")]

    def badness(s):
        if s.get("error") or s["diverged"]:
            return math.inf
        paper = (s.get("reference") or {}).get("e_max_deg")
        return max(e / p for e, p in zip(s["e_max_deg"], paper)) if paper else max(s["e_max_deg"])

    worst = sorted(summaries, key=lambda s: (not s["passed"], badness(s)), reverse=True)[:5]
    groups: dict = {}
    for s in summaries:
        groups.setdefault(_group_key(s["settings"]), []).append(s)
    result = {
        "campaign": meta["name"], "cases": len(cases), "done": len(summaries), "passed": len(passed),
        "failed": len(summaries) - len(passed), "errors": len(errors),
        "diverged": sum(1 for s in flown if s["diverged"]),
        "pass_rate": len(passed) / len(summaries) if summaries else 0.0,
        "files": files,
        "percentiles": results_table.percentiles(rows),
        "worst": [{"case_id": s["case_id"], "broken": s["broken"],
                   "e_max_deg": dict(zip(s["outputs"], s["e_max_deg"])) if s.get("outputs") else None}
                  for s in worst],
        "groups": [_group(key, members) for key, members in sorted(groups.items())],
    }
    _atomic_write(out / "summary.json", json_text(result))
    return result


# settings that only draw another sample of the same case: a group pools them
_SAMPLE_KEYS = ("turbulence_seed", "draw", "seed", "sensor_seed")


def _group_key(settings: dict) -> str:
    return " ".join(f"{k}={settings[k]}" for k in sorted(settings)
                    if k not in _SAMPLE_KEYS and not isinstance(settings[k], (dict, list)))


def _group(key: str, members: list) -> dict:
    """Counts and e_max percentiles (deg) of the cases that differ only in their draws, by output
    name (alpha and theta apart, as in the results table)."""
    flown = [s for s in members if not s.get("error") and not s["diverged"]]
    e = np.array([s["e_max_deg"] for s in flown], float)
    outputs = members[0].get("outputs")
    return {"group": key, "outputs": outputs, "cases": len(members),
            "passed": sum(1 for s in members if s["passed"]),
            "diverged": sum(1 for s in members if not s.get("error") and s["diverged"]),
            "errors": sum(1 for s in members if s.get("error")),
            "e_max_deg": {name: {"p50": float(np.percentile(e[:, i], 50)), "p95": float(np.percentile(e[:, i], 95)),
                                 "max": float(e[:, i].max())} for i, name in enumerate(outputs)}
            if len(e) and outputs else None}


def report(summary: dict) -> str:
    lines = [f"campaign {summary['campaign']}: {summary['done']}/{summary['cases']} cases done, "
             f"{summary['passed']} passed, {summary['failed']} failed ({summary['diverged']} diverged, "
             f"{summary['errors']} errors), pass rate {summary['pass_rate']:.1%}"]
    for key, p in summary["percentiles"].items():
        lines.append(f"  {key:<21} p50 {p['p50']:9.4g}   p95 {p['p95']:9.4g}   max {p['max']:9.4g}"
                     f"   ({p['cases']} cases)")
    if len(summary.get("groups", [])) > 1:
        lines.append("  by group (cases that differ only in their draws): passed/cases, diverged, e_max p50 | p95 deg")
        for g in summary["groups"]:
            e = g["e_max_deg"]
            figs = "" if e is None else "  ".join(f"{name} {v['p50']:.3g} | {v['p95']:.3g}" for name, v in e.items())
            lines.append(f"    {g['passed']}/{g['cases']}, {g['diverged']} diverged  {figs}  ({g['group']})")
    for w in summary["worst"]:
        if w["broken"]:
            lines.append(f"  FAILED {w['case_id']}: {'; '.join(w['broken'])}")
    return "\n".join(lines)
