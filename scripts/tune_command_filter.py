"""Search gains for the constraint-aware law on an aircraft, from the paper's 10 % estimates.

A front for :func:`jsbadapt.tuning.search` (read its module's docstring). On the F-16 (the default)
its cases are the paper's eight scenario cases (paper-fig1 and paper-fig3 x FC1, FC2 x 1 kHz,
120 Hz) and f16-fig1 (FC1, 1 kHz, calm and moderate turbulence) and f16-fig2 (FC2, 120 Hz),
paper-fig1's roll counted at a twentieth (no law tracks that roll: it needs 31 deg of aileron);
on another aircraft (``--aircraft DIR``), its onboarded maneuvers (``tuning.onboarded_cases``), as
``jsbadapt onboard --tune-command-filter`` flies them. It prints the best gains as a TOML table.

    python scripts/tune_command_filter.py --budget 300

The F-16's committed gains came from an earlier form of this search (200 random configurations,
then 150 perturbations of the six best, on 2 cores; score 4.29 deg on these cases after the
anti-windup went into the law); the search now starts from the aircraft's own table. From it,
``--budget 180`` found 4.13 deg (the table 4.28 here, 297 configurations in 181 s on a shared
core); the committed table stays, the one the README's F-16 figures were flown with.
"""

from __future__ import annotations

import argparse

from jsbadapt import tuning

SCENARIO = [dict(maneuver=m, fc=fc, rate_hz=hz, **({"weights": (1 / 20, 1.0, 1.0)} if m == "paper-fig1" else {}))
            for m in ("paper-fig1", "paper-fig3") for fc in ("FC1", "FC2") for hz in (1000.0, 120.0)]
CHECKS = [dict(maneuver="f16-fig1", fc="FC1", rate_hz=1000.0), dict(maneuver="f16-fig2", fc="FC2", rate_hz=120.0),
          dict(maneuver="f16-fig1", fc="FC1", rate_hz=1000.0, turbulence="moderate", turbulence_seed=1)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--aircraft", default="f16")
    ap.add_argument("--budget", type=float, default=tuning.BUDGET_S, help="seconds of search (0: the start alone)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--from-paper", action="store_true",
                    help="start from the paper's gains (random draws until one flies) instead of the table")
    args = ap.parse_args()
    cases = SCENARIO + CHECKS if args.aircraft == "f16" else tuning.onboarded_cases(args.aircraft)
    result = tuning.search(args.aircraft, cases, start=tuning.PAPER_GAINS if args.from_paper else None, budget_s=args.budget,
                           seed=args.seed, workers=args.workers, say=lambda line: print(line, flush=True))
    print(f"best: {tuning.described(result.best)}; {result.configs} configurations in {result.elapsed_s:.0f} s")
    if result.best.complete and result.best.score < float("inf"):
        print(tuning.table_text(result, f"python scripts/tune_command_filter.py --aircraft {args.aircraft} "
                                f"--budget {args.budget:g} --seed {args.seed}" + " --from-paper" * args.from_paper))


if __name__ == "__main__":
    main()
