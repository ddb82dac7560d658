"""The README table of a law_comparison campaign: per maneuver and disturbance, for each law, how
many cases diverged and e_max (deg; its 95th percentile over the seeds that flew to the end).

    python scripts/law_comparison_table.py runs/law-comparison
"""

import glob
import json
import sys
from collections import defaultdict

import numpy as np


def group(s):
    law = "least-squares" if s.get("adaptation") == "ls" else "constraint-aware" if s["command_filter"] else "paper"
    parts = []
    if any(s["wind_ned_fps"]):
        parts.append("crosswind 30 ft/s")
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


def main(run_dir):
    groups = defaultdict(list)
    for path in glob.glob(f"{run_dir}/cases/*/summary.json"):
        s = json.load(open(path))
        groups[group(s)].append(s)
    laws = ("paper", "constraint-aware", "least-squares")
    print("| maneuver | condition | " + " | ".join(laws) + " |")
    print("| --- | --- | " + " | ".join("---" for _ in laws) + " |")
    for man, dist in sorted({(k[1], k[2]) for k in groups}):
        every = [c for law in laws for c in groups.get((law, man, dist), [])]
        nt, nn = draws(every, "turbulence_seed"), draws(every, "sensor_seed")
        condition = dist.format(t=f" x{nt}" if nt > 1 else "", n=f" x{nn}" if nn > 1 else "",
                                n_all=f" (noise x{nn})" if nn > 1 else "")
        cells = []
        for law in laws:
            cases = groups.get((law, man, dist), [])
            flown = [c["e_max_deg"] for c in cases if not c["diverged"]]
            div = sum(c["diverged"] for c in cases)
            cell = f"{div}/{len(cases)} diverged" if div else ""
            if flown:
                p95 = ", ".join(f"{v:.2g}" for v in np.percentile(flown, 95, axis=0))
                cell += ("; " if cell else "") + (f"p95 {p95}" if len(cases) > 1 else p95)
            cells.append(cell)
        print(f"| {man} | {condition} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1])
