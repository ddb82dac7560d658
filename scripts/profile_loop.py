"""Where a step of the JSBSim closed loop goes: CPU time (``time.process_time``) per step of its parts.

    python scripts/profile_loop.py [ls|lyapunov]

The F-16 at FC1 flying f16-fig1 at 1 kHz under the least-squares law (``jsbadapt fly``'s) or the
paper's. Closed and open loop run in
interleaved chunks of 500 steps (the ratio is the median of the chunks' ratios: the machine is
shared); the parts are timed on their own, the least of 5 x 2,000 calls, mid-flight (3 s into the maneuver);
the kernel's is its compiled entry's call, the law included.
"""

from __future__ import annotations

import math
import statistics
import sys
import time

import numpy as np

from jsbadapt.aircraft import load_aircraft
from jsbadapt.case import Case, law_for
from jsbadapt.jsbsim_plant import JSBSimPlant
from jsbadapt.runner import start

CHUNK, CHUNKS, CALLS = 500, 32, 10000
clock = time.process_time


def per_call_us(f, n: int = CALLS, repeats: int = 5) -> float:
    """The least of ``repeats`` runs of ``n / repeats`` calls (the least is the one others disturbed least)."""
    best = math.inf
    for _ in range(repeats):
        t0 = clock()
        for _ in range(n // repeats):
            f()
        best = min(best, clock() - t0)
    return best / (n // repeats) * 1e6


def flight(adaptation: str, duration_s: float = 16.0):
    """f16-fig1 as ``jsbadapt fly`` flies it (the least-squares law, "ls"), or under the paper's law."""
    if adaptation == "ls":
        return start(Case(maneuver="f16-fig1", duration_s=duration_s))[0]
    law = law_for("f16", False, {"adaptation": adaptation}, rate_hz=1000.0)
    return start(Case(maneuver="f16-fig1", duration_s=duration_s, law=law))[0]


def main(argv: list[str]) -> int:
    adaptation = argv[0] if argv else "ls"
    open_plant = JSBSimPlant(load_aircraft("f16"), "FC1", 1000.0)
    open_plant.reset()
    run = open_plant.fdm.run
    # a second open loop whose three surfaces move (JSBSim's own work grows with them)
    moving = JSBSimPlant(load_aircraft("f16"), "FC1", 1000.0)
    moving.reset()
    run_moving, apply_moving = moving.fdm.run, moving.apply
    sines = [np.array([0.05, 0.015, 0.025]) * np.sin(k * 0.02) for k in range(CHUNK)]     # rad, 3.2 Hz
    ratios, open_us, closed_us, moving_us = [], [], [], []
    send = flight(adaptation)._run.send
    for _ in range(CHUNKS):
        c0 = clock()
        for _ in range(CHUNK):
            run()
        o = clock() - c0
        c0 = clock()
        for _ in range(CHUNK):
            send(None)
        c = clock() - c0
        c0 = clock()
        for u in sines:
            apply_moving(u)
            run_moving()
        moving_us.append((clock() - c0) / CHUNK * 1e6)
        ratios.append(c / o)
        open_us.append(o / CHUNK * 1e6)
        closed_us.append(c / CHUNK * 1e6)
    print(f"JSBSim F-16, f16-fig1 at 1 kHz, adaptation {adaptation}, CPU time per step (medians)")
    print(f"  open loop, run() alone                  {statistics.median(open_us):6.2f} us")
    print(f"  open loop, three surfaces moving        {statistics.median(moving_us):6.2f} us   "
          "(apply() included)")
    print(f"  closed loop                             {statistics.median(closed_us):6.2f} us   "
          f"ratio {statistics.median(ratios):.2f} (chunks' quartiles "
          f"{' - '.join(f'{q:.2f}' for q in statistics.quantiles(ratios, n=4)[::2])})")
    f = flight(adaptation)
    for _ in range(3000):
        f.step()
    plant = f.plant
    loop = f._run.gi_frame.f_locals          # the loop's locals: its kernel and the kernel's arguments
    arrays, saved = loop["buffer"], loop["buffer"].copy()
    args = (loop["R"], 3000, loop["reading"], arrays, loop["segment"][3000], loop["flight"], loop["gains"])
    kernel = loop["step"]

    def law_step():
        kernel(*args)
        arrays[:] = saved
    restore = per_call_us(lambda: arrays.__setitem__(slice(None), saved))
    print(f"  the kernel (the law's step, recorded)   {per_call_us(law_step) - restore:6.2f} us")
    real_run = plant._run
    plant._run = lambda: None
    step_less_run = plant._step_closure()        # the plant's step (its stepper) over a no-op run()
    u = np.array(f.u)
    print(f"  the plant's step less run()             {per_call_us(lambda: step_less_run(u)):6.2f} us   "
          "(apply, autothrottle, reading)")
    print(f"  the plant's reading (20 property reads) {per_call_us(plant._read):6.2f} us")
    print(f"  plant.apply(u) (3 property writes)      {per_call_us(lambda: plant.apply(u)):6.2f} us")
    plant._run = real_run
    print(f"  run() mid-flight                        {per_call_us(real_run):6.2f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
