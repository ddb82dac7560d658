"""The constraint-aware law's gains (``[command_filtered_law]``) searched on an aircraft's own cases.

:func:`search` flies gain configurations on JSBSim through a list of cases (:func:`onboarded_cases`:
an onboarded aircraft's ``maneuvers/fig1-<FC>.toml`` and ``fig3-<FC>.toml`` at each condition, at
1 kHz and 100 Hz, and fig1 at 1 kHz in moderate turbulence, counted at a tenth) from the
paper's 10 % estimates, the start the law's gains are tuned for. A configuration's score is the
largest e_max (deg) over the cases, each case's channels weighted (1 unless it names ``weights``);
a divergence, or gains the law refuses, disqualifies. It starts from :func:`start_gains` and
perturbs the best so far (each gain x exp(N(0, 0.25))) until a time budget ends; while nothing
flies it draws from :data:`RANGES` instead. A configuration stops at its
first case past the best score (the cases flown in the order the best did worst), so most cost one
flight. :func:`table_text` writes the best as a commented ``[command_filtered_law]``.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# (low, high) of each gain searched; omega_max (rad/s) and omegadot_max (rad/s^2) per channel p, q, r
RANGES = {"c11": (0.5, 6.0), "K0": (0.3, 5.0), "c22": (0.5, 8.0), "filter_wn": (8.0, 60.0),
          "L1": (1e-3, 10.0), "L2": (1e-3, 30.0), "L3": (1e-4, 30.0),
          "omega_max": [(1.5, 6.0), (0.5, 2.0), (0.5, 2.0)], "omegadot_max": [(2.0, 30.0), (2.0, 8.0), (2.0, 8.0)]}
PERTURBATION = 0.25          # std of the log of each gain's multiplier
RATES_HZ = (1000.0, 100.0)   # the loop rates an onboarded aircraft's cases fly at
START_WU_FRACTION = 0.1      # the paper's initial estimates
SIGNIFICANT = 4              # digits each gain is flown (and written) with
BUDGET_S = 180.0
# a case flown in turbulence, its e_max counted at a tenth (the gusts move the outputs by degrees no
# gain removes: under the F-16's table the F-15's fig1 is 1.1-2.3 deg off in alpha and beta there). Searched on calm air alone, the
# high-gain tables found departed there (moderate, seed 1, fig1 at FC1: the F-15's, T-38's and A-4's);
# only forbidding a divergence kept one that flew 400 deg off in roll there
TURBULENCE_CHECK = dict(rate_hz=1000.0, turbulence="moderate", turbulence_seed=1, weights=(0.1, 0.1, 0.1))
# the paper's gains as a start: None drops a gain to its LawConfig default over the aircraft's table
PAPER_GAINS = dict.fromkeys(RANGES)


@dataclass
class Trial:
    """One configuration flown: its gains, score (inf: disqualified or stopped past the best) and
    each case flown with (diverged, e_max deg (3,) or None, why: the departure or refusal)."""

    gains: dict
    score: float = math.inf
    flights: list = field(default_factory=list)     # (case, diverged, e_max_deg, why)
    complete: bool = True                          # every case flown (not stopped past the best)


@dataclass
class Search:
    """What :func:`search` found: the best trial, the start's, how many were flown and how long it took."""

    best: Trial
    start: Trial
    configs: int
    elapsed_s: float


def onboarded_cases(aircraft_dir: str | Path) -> list[dict]:
    """An onboarded aircraft's cases: its ``maneuvers/fig1-<FC>.toml`` and ``fig3-<FC>.toml`` at each
    of its flight conditions that has them, at each of :data:`RATES_HZ`, and fig1 as
    :data:`TURBULENCE_CHECK`."""
    from .aircraft import load_aircraft
    from .maneuvers import aircraft_maneuvers
    ac = load_aircraft(str(aircraft_dir))
    own = aircraft_maneuvers(ac.directory)
    cases = [dict(maneuver=str(own[f"{kind}-{fc}"]), fc=fc, rate_hz=hz)
             for fc in ac.flight_conditions for kind in ("fig1", "fig3") for hz in RATES_HZ if f"{kind}-{fc}" in own]
    cases += [dict(maneuver=str(own[f"fig1-{fc}"]), fc=fc, **TURBULENCE_CHECK)
              for fc in ac.flight_conditions if f"fig1-{fc}" in own]
    if not cases:
        from .errors import InputError
        raise InputError(f"{ac.name}: no maneuvers/fig1-<FC>.toml or fig3-<FC>.toml to tune on (jsbadapt onboard writes them)")
    return cases


def rounded(gains: dict) -> dict:
    def r(x):
        return None if x is None else float(f"{x:.{SIGNIFICANT}g}")
    return {k: [r(x) for x in v] if isinstance(v, list) else r(v) for k, v in gains.items()}


def random_gains(rng) -> dict:
    """Gains drawn log-uniformly over :data:`RANGES`."""
    def draw(lo, hi):
        return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
    return rounded({k: [draw(*r) for r in v] if isinstance(v, list) else draw(*v) for k, v in RANGES.items()})


def perturbed(rng, gains: dict) -> dict:
    """``gains`` with each searched one (:data:`RANGES`' keys) x exp(N(0, :data:`PERTURBATION`)); others kept."""
    def m():
        return float(np.exp(rng.normal(0.0, PERTURBATION)))
    return rounded({k: ([x * m() for x in v] if isinstance(v, list) else v * m()) if k in RANGES and v is not None
                    else v for k, v in gains.items()})


def start_gains(aircraft: str) -> dict:
    """Where the search starts: the aircraft's own ``[command_filtered_law]`` where it has one, else
    the F-16's (tuned on its actuators and the same 10 % start)."""
    from .aircraft import load_aircraft
    own = load_aircraft(aircraft).command_filtered_law
    return dict(own or load_aircraft("f16").command_filtered_law)


def fly_case(aircraft: str, gains: dict, case: dict) -> tuple[bool, list | None, str]:
    """Fly one case under the constraint-aware law with ``gains`` (over the aircraft's own table, as
    ``jsbadapt fly --command-filter`` with them as a --law file would): (diverged, e_max deg, why)."""
    from .case import Case, law_for
    from .errors import InputError
    from .runner import fly
    kw = {k: v for k, v in case.items() if k != "weights"}
    try:
        law = law_for(aircraft, True, gains, rate_hz=kw.get("rate_hz", 1000.0))
        _, s = fly(Case(plant="jsbsim", aircraft=aircraft, initial_wu_fraction=START_WU_FRACTION,
                        command_filter=True, law=law, **kw))
    except InputError as exc:      # gains the law refuses
        return True, None, str(exc)
    why = f"{s['reason']} at {s['diverged_at_s']:.2f} s" if s["diverged"] else ""
    return bool(s["diverged"]), list(s["e_max_deg"]), why


def case_score(case: dict, diverged: bool, e_max_deg) -> float:
    if diverged:
        return math.inf
    return max(e * w for e, w in zip(e_max_deg, case.get("weights", (1.0, 1.0, 1.0))))


def evaluate(job) -> Trial:
    """Fly ``gains`` through ``cases`` in order, stopping at the first case whose score reaches
    ``bound`` (the trial then incomplete, its score inf). ``job``: (aircraft, gains, cases, bound)."""
    aircraft, gains, cases, bound = job
    trial, worst = Trial(gains), 0.0
    for case in cases:
        diverged, e, why = fly_case(aircraft, gains, case)
        trial.flights.append((case, diverged, e, why))
        worst = max(worst, case_score(case, diverged, e))
        if worst >= bound:
            trial.complete = len(trial.flights) == len(cases)
            return trial
    trial.score = worst
    return trial


def _worst_first(cases: list, trial: Trial) -> list:
    """The cases in the order ``trial`` scored them, worst first (the quickest to stop a worse one)."""
    scores = {json.dumps(c, sort_keys=True): case_score(c, d, e) for c, d, e, _ in trial.flights}
    return sorted(cases, key=lambda c: -scores.get(json.dumps(c, sort_keys=True), math.inf))


def search(aircraft: str, cases: list[dict], start: dict | None = None, budget_s: float = BUDGET_S,
           seed: int = 0, workers: int = 1, say=None, max_configs: int | None = None) -> Search:
    """Search the constraint-aware law's gains for ``aircraft`` over ``cases`` (dicts of
    :class:`~jsbadapt.case.Case` fields, ``weights`` (3,) optional), from ``start``
    (:func:`start_gains` by default) for ``budget_s`` seconds of wall clock (0: the start alone) or
    ``max_configs`` configurations, whichever ends first, on ``workers`` processes (one
    configuration each at a time)."""
    say = say or (lambda *_: None)
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    first = evaluate((aircraft, rounded(start if start is not None else start_gains(aircraft)), cases, math.inf))
    best, configs = first, 1
    say(f"  start: {described(first)}")
    pool = None
    if workers > 1:
        from multiprocessing import Pool
        pool = Pool(workers)
    try:
        while time.perf_counter() - t0 < budget_s and (max_configs is None or configs < max_configs):
            flying = math.isfinite(best.score)
            order = _worst_first(cases, best) if flying else cases
            batch = [perturbed(rng, best.gains) if flying else random_gains(rng) for _ in range(workers)]
            jobs = [(aircraft, g, order, best.score) for g in batch]
            trials = pool.map(evaluate, jobs) if pool else [evaluate(jobs[0])]
            configs += len(trials)
            for t in trials:
                if t.score < best.score:
                    best = t
                    say(f"  config {configs} at {time.perf_counter() - t0:.0f} s: {described(t)}")
    finally:
        if pool:
            pool.close()
            pool.join()
    return Search(best, first, configs, time.perf_counter() - t0)


def label(case: dict) -> str:
    """A case in a few words: its maneuver, condition (unless its name says it), rate and turbulence."""
    stem, fc = Path(case["maneuver"]).stem, case.get("fc")
    turbulence = f", {case['turbulence']} turbulence" if case.get("turbulence") else ""
    return f"{stem}{'' if not fc or fc in stem else ' ' + fc} {case.get('rate_hz', 1000.0):g} Hz{turbulence}"


def described(t: Trial) -> str:
    """One line: the trial's score, or which case disqualified it and why."""
    if math.isfinite(t.score):
        return f"score {t.score:.4g} deg over {len(t.flights)} cases"
    case, _, _, why = t.flights[-1]
    return f"disqualified: {label(case)}: {why}"


def table_text(result: Search, command: str) -> str:
    """The best gains as a commented ``[command_filtered_law]`` table: its score, the command, each case's e_max."""
    b = result.best
    lines = ["", "# The constraint-aware law's gains (`--command-filter`), searched from the paper's 10 % estimates",
             f"# by: {command}",
             f"# score {b.score:.4g} deg, the largest e_max over the cases below (the start's: {described(result.start)});",
             f"# {result.configs} configuration(s) in {result.elapsed_s:.0f} s"]
    for case, _, e, _ in sorted(b.flights, key=lambda f: label(f[0])):
        w = case.get("weights")
        lines.append(f"#   {label(case)}: e_max " + ", ".join(f"{v:.3g}" for v in e) + " deg"
                     + (f" (counted x {', '.join(f'{x:g}' for x in w)})" if w else ""))
    lines.append("[command_filtered_law]")
    lines += [f"{k} = {json.dumps(v)}" for k, v in b.gains.items() if v is not None]
    return "\n".join(lines) + "\n"
