"""JSBSim's closed over open loop, this checkout against another in one process (CPU time).

    git archive REV | tar -x -C /tmp/other && python scripts/speed_against.py /tmp/other

The other checkout's package is copied as ``jsbadapt_other`` (its modules import each other
relatively) and flies the same case beside this one's: the F-16 at 1 kHz on f16-fig1 under the
least-squares law (``lyapunov`` as a second argument: the paper's), in chunks of 500 steps
interleaved with two open loops, order rotated: the F-16 whose surfaces are written this
checkout's deflections of a first flight each step (``jsbadapt bench``'s measure), and run()
alone with the surfaces held. Prints the medians over the chunks.
"""

from __future__ import annotations

import collections
import importlib
import itertools
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from jsbadapt.aircraft import load_aircraft
from jsbadapt.jsbsim_plant import JSBSimPlant
from jsbadapt.runner import fly, start

CHUNK, CHUNKS = 500, 32


def case(case_module, adaptation: str):
    if adaptation == "ls":
        return case_module.Case(maneuver="f16-fig1")
    return case_module.Case(maneuver="f16-fig1", law=case_module.law_for("f16", False, {"adaptation": adaptation},
                                                                      rate_hz=1000.0))


def main(argv: list[str]) -> int:
    if not argv or not (Path(argv[0]) / "jsbadapt" / "loop.py").is_file():
        print("usage: speed_against.py OTHER_CHECKOUT [ls|lyapunov]", file=sys.stderr)
        return 2
    adaptation = argv[1] if len(argv) > 1 else "ls"
    folder = Path(tempfile.mkdtemp())
    shutil.copytree(Path(argv[0]) / "jsbadapt", folder / "jsbadapt_other")
    sys.path.insert(0, str(folder))
    other_case, other_runner = (importlib.import_module(f"jsbadapt_other.{m}") for m in ("case", "runner"))
    this_case = importlib.import_module("jsbadapt.case")
    u = fly(case(this_case, adaptation))[0].u
    moving, held = (JSBSimPlant(load_aircraft("f16"), "FC1", 1000.0) for _ in range(2))
    moving.reset()
    held.reset()
    loops = {"other": other_runner.start(case(other_case, adaptation))[0]._run,
             "this": start(case(this_case, adaptation))[0]._run}

    def open_loop(us):
        for deflections in us:
            moving.apply(deflections)
            moving.fdm.run()

    def held_loop(_):
        for _ in range(CHUNK):
            held.fdm.run()
    times: dict = {"open": [], "held": [], "other": [], "this": []}
    clock = time.process_time
    for c in range(CHUNKS):
        us = u[c * CHUNK:(c + 1) * CHUNK]
        jobs = [("open", open_loop), ("held", held_loop)]
        jobs += [(name, lambda _, loop=loop: collections.deque(itertools.islice(loop, CHUNK), maxlen=0))
                 for name, loop in loops.items()]
        for name, job in jobs[c % 4:] + jobs[:c % 4]:
            c0 = clock()
            job(us)
            times[name].append((clock() - c0) / CHUNK * 1e6)
    median = statistics.median

    def ratio(a, b):
        return median(x / y for x, y in zip(times[a], times[b]))
    print(f"f16-fig1, {adaptation}, CPU time a step (medians of {CHUNKS} chunks of {CHUNK}): open loop, surfaces "
          f"moving {median(times['open']):.2f} us, held {median(times['held']):.2f} us; other "
          f"{median(times['other']):.2f} us, this {median(times['this']):.2f} us")
    print(f"  closed over open (surfaces moving): other {ratio('other', 'open'):.3f}, this {ratio('this', 'open'):.3f}")
    print(f"  closed over run() alone (held):     other {ratio('other', 'held'):.3f}, this {ratio('this', 'held'):.3f}")
    print(f"  this over other: {ratio('this', 'other'):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
