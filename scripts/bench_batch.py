#!/usr/bin/env python3
"""Batch scaling: the same campaign of 42 JSBSim cases on 1 and on 2 workers, timed in one run.

    python scripts/bench_batch.py [--workers 1 2] [--draws 14]

Prints the wall time of each and the speed-up over one worker. Each run starts from an empty
output directory; the campaign is f16-fig1, f16-fig2 and paper-fig3 with perturbed initial
estimates and flight condition.
"""

import argparse
import tempfile
import time
from pathlib import Path

from jsbadapt.campaign import run_campaign

CAMPAIGN = """name = "bench"
[[grid]]
plant = ["jsbsim"]
maneuver = ["f16-fig1", "f16-fig2", "paper-fig3"]
[monte_carlo]
draws = {draws}
seed = 5
estimates_rel = 0.2
fc_rel = 0.02
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--draws", type=int, default=14)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        campaign = Path(tmp) / "bench.toml"
        campaign.write_text(CAMPAIGN.format(draws=args.draws))
        warm = Path(tmp) / "warm.toml"
        warm.write_text(CAMPAIGN.format(draws=1))
        run_campaign(warm, Path(tmp) / "warm", workers=1, progress=False)   # compiled and aircraft caches
        walls = {}
        for w in args.workers:
            t0 = time.perf_counter()
            s = run_campaign(campaign, Path(tmp) / f"w{w}", workers=w, progress=False)
            walls[w] = time.perf_counter() - t0
            print(f"{s['cases']} JSBSim cases, {w} worker{'s' if w > 1 else ''}: {walls[w]:6.1f} s "
                  f"({s['passed']} passed)")
        base = walls[args.workers[0]]
        for w in args.workers[1:]:
            print(f"speed-up {w} workers over {args.workers[0]}: {base / walls[w]:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
