"""The README table of a law_comparison campaign: per law, maneuver and disturbance, how many cases
diverged and the 95th percentile of e_max over the cases that flew to the end.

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
        parts.append(f"{s['turbulence']} turbulence x20")
    if s["sensor_noise_deg"] or s["sensor_delay_s"]:
        parts.append("noise + 10 ms delay")
    dist = " + ".join(parts) or f"calm, {s['rate_hz']:g} Hz"
    return law, s["maneuver"], dist


def main(run_dir):
    groups = defaultdict(list)
    for path in glob.glob(f"{run_dir}/cases/*/summary.json"):
        s = json.load(open(path))
        groups[group(s)].append(s)
    order = {"paper": 0, "constraint-aware": 1, "least-squares": 2}
    print("| law | maneuver | condition | diverged | e_max p95 of the flown cases (deg) |")
    print("| --- | --- | --- | --- | --- |")
    for key in sorted(groups, key=lambda k: (k[1], k[2], order[k[0]])):
        cases = groups[key]
        flown = [c["e_max_deg"] for c in cases if not c["diverged"]]
        p95 = ", ".join(f"{v:.3g}" for v in np.percentile(flown, 95, axis=0)) if flown else "-"
        print(f"| {key[0]} | {key[1]} | {key[2]} | {sum(c['diverged'] for c in cases)}/{len(cases)} | {p95} |")


if __name__ == "__main__":
    main(sys.argv[1])
