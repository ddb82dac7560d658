"""The README's tables of a campaign: per maneuver and disturbance, for each law, how many cases
diverged and e_max (deg; its 95th percentile over the seeds that flew to the end); or, with ``--by
aircraft``, per aircraft and maneuver, for each disturbance, every law and other setting of a cell
pooled (it is for a campaign of one law, as scripts/fleet_turbulence.toml); or, with ``--by start``,
per maneuver and disturbance, the flights from the initial estimates' fraction against those from the
identified set (``oracle``), laws and aircraft pooled, the ratio of their p95s, and flight against
flight (the same settings) how often the identified start is the worse and the better and the median ratio (it is
for scripts/better_knowledge.toml). The other two refuse a campaign that mixes the starts.

    python scripts/law_comparison_table.py runs/law-comparison
    python scripts/law_comparison_table.py runs/fleet-turbulence --by aircraft
    python scripts/law_comparison_table.py runs/better-knowledge --by start
"""

import argparse
import glob
import json
from collections import defaultdict
from pathlib import Path

import numpy as np


def wind(ned) -> str:
    """A steady wind as the table names it: ``crosswind 30 ft/s from the east`` where it blows along
    one horizontal axis (``jsbadapt``'s NED: (0, -30, 0) blows towards the west), else its components."""
    north, east, down = ned
    sides = {(1, 0): "north", (-1, 0): "south", (0, 1): "east", (0, -1): "west"}
    side = sides.get((-int(np.sign(north)), -int(np.sign(east)))) if not down else None
    if side is None:
        return f"wind {', '.join(f'{v:g}' for v in ned)} ft/s NED"
    return f"{'crosswind' if side in ('east', 'west') else 'wind'} {abs(north) + abs(east):g} ft/s from the {side}"


def group(s):
    law = "least-squares" if s.get("adaptation") == "ls" else "constraint-aware" if s["command_filter"] else "paper"
    parts = []
    if any(s["wind_ned_fps"]):
        parts.append(wind(s["wind_ned_fps"]))
    if s.get("gust"):
        parts.append("gust 30 ft/s")
    if s["turbulence"]:
        parts.append(f"{s['turbulence']} turbulence{{t}}")
    if s["sensor_noise_deg"] or s["sensor_delay_s"]:
        parts.append("noise{n} + 10 ms delay")
    dist = "all of them together{t}{n_all}" if len(parts) == 4 else " + ".join(parts) or f"calm, {s['rate_hz']:g} Hz"
    return law, s["maneuver"], dist


def draws(cases, key):
    """The number of values of ``key`` the cases fly."""
    return len({c[key] if key in c else c["settings"].get(key) for c in cases})     # a sensor seed is a setting only


def p95(cases):
    """The 95th percentile of the e_max (deg, per output) of the cases that flew to the end."""
    flown = [c["e_max_deg"] for c in cases if not c["diverged"]]
    return np.percentile(flown, 95, axis=0) if flown else None


def ratio(better, base) -> str:
    """``better``'s p95 over ``base``'s, per output, bold where above 1 (the better start's worse)."""
    a, b = p95(better), p95(base)
    if a is None or b is None:
        return ""
    return ", ".join("-" if y == 0 else f"**{x / y:.3f}**" if x > y else f"{x / y:.3f}" for x, y in zip(a, b))


# flight against flight, a pair counts as worse (better) where its e_max is this share above (below) the other's
WORSE_BY = 0.01


def _pair_key(case) -> str:
    """What pairs a flight from the identified set with one from the fraction: the case's
    settings but the start (batch writes them whole into its summary)."""
    return json.dumps({k: v for k, v in case["settings"].items() if k not in ("oracle", "initial_wu_fraction")},
                      sort_keys=True)


def paired(better, base) -> str:
    """Flight against flight (the same settings but the start), per output: in how many pairs
    ``better``'s e_max is more than :data:`WORSE_BY` above ``base``'s and in how many below, the
    median of its ratio to ``base``'s (0 over 0 is 1), and how many of ``better``'s flights
    diverged where their pair flew; a p95's ratio moves with the few worst draws, this says whether
    a difference is systematic. Empty where fewer than two pairs flew: the ratio of p95s says it."""
    mine, theirs = {}, {}
    for cases, by_key in ((better, mine), (base, theirs)):
        for c in cases:
            key = _pair_key(c)
            if key in by_key:
                raise SystemExit(f"two flights of the same settings from one start: {key}")
            by_key[key] = c
    pairs = [(c["e_max_deg"], theirs[k]["e_max_deg"]) for k, c in mine.items()
             if k in theirs and not c["diverged"] and not theirs[k]["diverged"]]
    lost = sum(c["diverged"] and k in theirs and not theirs[k]["diverged"] for k, c in mine.items())
    if len(pairs) < 2:
        return ""
    a, b = np.array([x for x, _ in pairs]), np.array([y for _, y in pairs])
    ratios = np.where(b > 0, a / np.where(b > 0, b, 1.0), np.where(a > 0, np.inf, 1.0))
    worse = ", ".join(str(n) for n in (ratios > 1.0 + WORSE_BY).sum(axis=0))
    fewer = ", ".join(str(n) for n in (ratios < 1.0 - WORSE_BY).sum(axis=0))
    text = (f"worse {worse}, better {fewer} of {len(pairs)}; median "
            + ", ".join(f"{r:.3f}" for r in np.median(ratios, axis=0)))
    return text + (f"; {lost} diverged where the fraction's flew" if lost else "")


def cell(cases) -> str:
    """How many of ``cases`` diverged, and the p95 of the others' e_max (one case: its e_max)."""
    div = sum(c["diverged"] for c in cases)
    text = f"{div}/{len(cases)} diverged" if div else ""
    e = p95(cases)
    if e is not None:
        figures = ", ".join(f"{v:.2g}" for v in e)
        text += ("; " if text else "") + (f"p95 {figures}" if len(cases) > 1 else figures)
    return text


def condition(dist: str, cases) -> str:
    """A disturbance's name with the draws its cases fly (x20 turbulence seeds, x4 noise draws)."""
    nt, nn = draws(cases, "turbulence_seed"), draws(cases, "sensor_seed")
    return dist.format(t=f" x{nt}" if nt > 1 else "", n=f" x{nn}" if nn > 1 else "",
                       n_all=f" (noise x{nn})" if nn > 1 else "")


def main(run_dir, by: str = "law"):
    groups = defaultdict(list)
    for path in glob.glob(f"{run_dir}/cases/*/summary.json"):
        s = json.load(open(path))
        groups[(Path(s.get("aircraft", "f16")).name, *group(s), bool(s.get("oracle")))].append(s)
    if by != "start" and len({k[4] for k in groups}) > 1:
        raise SystemExit(f"{run_dir}: the campaign flies from the identified set (oracle) and from a fraction: --by start")
    if by == "aircraft":
        dists = sorted({k[3] for k in groups})
        heads = [condition(d, [c for k, v in groups.items() if k[3] == d for c in v]) for d in dists]
        print("| aircraft | maneuver | " + " | ".join(heads) + " |")
        print("| --- | --- | " + " | ".join("---" for _ in dists) + " |")
        for ac, man in sorted({(k[0], k[2]) for k in groups}):
            cells = [cell([c for k, v in groups.items() if (k[0], k[2], k[3]) == (ac, man, d) for c in v]) for d in dists]
            print(f"| {ac} | {man} | " + " | ".join(cells) + " |")
        return
    if by == "start":
        fractions = {c.get("initial_wu_fraction") for k, v in groups.items() if not k[4] for c in v}
        base = f"{100 * fractions.pop():g} %" if len(fractions) == 1 else "the fraction"
        print(f"| maneuver | condition | from {base} | from the identified set | identified / {base} (p95) "
              f"| flight against flight: pairs the identified start is worse, better by > 1 %; median ratio |")
        print("| --- | --- | --- | --- | --- | --- |")
        for man, dist in sorted({(k[2], k[3]) for k in groups}):
            rows = [[c for k, v in groups.items() if k[2:] == (man, dist, start) for c in v] for start in (False, True)]
            print(f"| {man} | {condition(dist, rows[0] + rows[1])} | {cell(rows[0])} | {cell(rows[1])} | "
                  f"{ratio(rows[1], rows[0])} | {paired(rows[1], rows[0])} |")
        return
    laws = ("paper", "constraint-aware", "least-squares")
    print("| maneuver | condition | " + " | ".join(laws) + " |")
    print("| --- | --- | " + " | ".join("---" for _ in laws) + " |")
    for man, dist in sorted({(k[2], k[3]) for k in groups}):
        rows = {law: [c for k, v in groups.items() if k[1:4] == (law, man, dist) for c in v] for law in laws}
        every = [c for law in laws for c in rows[law]]
        print(f"| {man} | {condition(dist, every)} | " + " | ".join(cell(rows[law]) for law in laws) + " |")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="A campaign's table in markdown: divergences and e_max p95 per cell.")
    parser.add_argument("run_dir", help="the campaign's --out folder")
    parser.add_argument("--by", choices=("law", "aircraft", "start"), default="law",
                        help="columns: the laws (rows maneuver, disturbance), the disturbances (rows aircraft, "
                             "maneuver), or the start: the paper's 10 % against the identified set (rows maneuver, "
                             "disturbance)")
    args = parser.parse_args()
    main(args.run_dir, args.by)
