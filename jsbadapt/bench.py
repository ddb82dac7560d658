"""Benchmarks, measured in one run on this machine (``jsbadapt bench`` or ``scripts/bench.py``).

Prints the law's cost per step for each output set, JSBSim's CPU time a step open loop and under
the laws (and their ratios: :func:`jsbsim_ratios`), the surrogate's real-time factor, and
the batch surrogate's aircraft-steps per second for N cases in one compiled program, and the
vectorised surrogate environment's steps per second; JSBSim's closed- over open-loop ratio and
the environment's rate beside issue 15's targets. Figures
are medians of repeats: machines are shared and noisy, so compare ratios within one run.
"""

from __future__ import annotations

import statistics
import time

import numpy as np


def law_cost(repeats: int = 20000) -> dict:
    """Median and p90 (us) of one ``law()`` call, at states recorded along paper-fig1 / paper-fig3,
    for the paper's law and the least-squares law: ``{(outputs, adaptation): (median, p90)}``."""
    from . import maneuvers
    from .law import law
    from .case import Case, law_for
    from .runner import fly
    result = {}
    for adaptation in ("lyapunov", "ls"):
        cfg = law_for("f16", False, {"adaptation": adaptation})
        for name in ("paper-fig1", "paper-fig3"):
            run, _ = fly(Case(plant="surrogate", maneuver=name, law=cfg))
            k = run.plant_known
            idx = np.linspace(0, len(run.t) - 1, 200).astype(int)
            xi_full = initial_state_like(cfg, run)
            states = [(run.x[i].copy(), np.r_[run.xi[i], xi_full[26:]],
                       np.array([run.yc[i], np.zeros(3), np.zeros(3)])) for i in idx]
            out = run.outputs
            for x, xi, zc in states[:5]:
                law(x, xi, zc, out, k, cfg)
            samples = []
            clock = time.perf_counter_ns
            for j in range(repeats):
                x, xi, zc = states[j % len(states)]
                t0 = clock()
                law(x, xi, zc, out, k, cfg)
                samples.append(clock() - t0)
            samples.sort()
            result[(maneuvers.load(name).outputs, adaptation)] = (samples[len(samples) // 2] / 1e3,
                                                                  samples[int(0.9 * len(samples))] / 1e3)
    return result


def initial_state_like(cfg, run) -> np.ndarray:
    """A law state of ``cfg``'s size whose states beyond the paper's 26 (the identifier's) are at
    their start: the record keeps the 26 only, and the cost does not depend on their values."""
    from .law import initial_state
    return initial_state(run.xi[0, 19:26], 1.0, ls_p0=cfg.ls_p0 if cfg.adaptation == "ls" else None)


def jsbsim_ratios(sim_s: float = 16.0, chunk: int = 500) -> dict:
    """Issue 15's measure: CPU time a step of the JSBSim F-16 at 1 kHz flying f16-fig1 under the
    least-squares law (``jsbadapt fly``'s), the paper's law and the constraint-aware law (the
    latter two from the paper's 10 %, which they fly), against the same F-16 open loop whose
    surfaces move as under the least-squares law (its deflections of a first flight written
    each step, then ``run()``: the surfaces' motion costs JSBSim work the law is not to be charged
    for). The loops run in chunks of ``chunk`` steps, interleaved, their order rotated (the
    machine is shared: its load moves within seconds); each figure is a median over the chunks:
    ``{"open_us": ..., "<law>_us": ..., "<law>_ratio": closed over open}``."""
    import collections
    import functools
    import itertools
    from .aircraft import load_aircraft
    from .case import Case, law_for
    from .jsbsim_plant import JSBSimPlant
    from .runner import fly, start
    cases = {"ls": Case(maneuver="f16-fig1", duration_s=sim_s),
             "paper": Case(maneuver="f16-fig1", duration_s=sim_s,
                           law=law_for("f16", False, {"adaptation": "lyapunov"}, rate_hz=1000.0)),
             "cf": Case(maneuver="f16-fig1", duration_s=sim_s, command_filter=True, initial_wu_fraction=0.1)}
    u_ls = fly(cases["ls"])[0].u
    plant = JSBSimPlant(load_aircraft("f16"), "FC1", 1000.0)
    plant.reset()
    apply, run = plant.apply, plant.fdm.run
    loops = {name: start(case)[0]._run for name, case in cases.items()}

    def open_loop(us):
        for u in us:
            apply(u)
            run()
    times: dict = {"open": [], **{name: [] for name in loops}}
    clock = time.process_time
    for c in range(int(sim_s * 1000) // chunk):
        # a closed loop's chunk driven from C, as Flight.run() drives it
        jobs = [("open", functools.partial(open_loop, u_ls[c * chunk:(c + 1) * chunk]))]
        jobs += [(name, functools.partial(collections.deque, itertools.islice(loop, chunk), maxlen=0))
                 for name, loop in loops.items()]
        for name, job in jobs[c % len(jobs):] + jobs[:c % len(jobs)]:
            c0 = clock()
            job()
            times[name].append((clock() - c0) / chunk * 1e6)
    median = statistics.median
    result = {"open_us": median(times["open"]), "chunks": len(times["open"]), "chunk": chunk}
    for name in loops:
        result[f"{name}_us"] = median(times[name])
        result[f"{name}_ratio"] = median(c / o for c, o in zip(times[name], times["open"]))
    return result


def surrogate_rtf(repeats: int = 3) -> float:
    """Simulated over wall-clock time of one paper-fig1 surrogate run (plant, law, RK4 at 1 ms)."""
    from .case import Case
    from .runner import fly
    rtf = []
    for _ in range(repeats):
        result, _ = fly(Case(plant="surrogate", maneuver="paper-fig1"))
        rtf.append(result.t[-1] / result.loop_wall_s)
    return statistics.median(rtf)


def batch_rates(sizes=(1, 100, 1000, 10000), steps_per_size: float = 2e6) -> dict:
    """Aircraft-steps per second of :func:`simulate_surrogate_batch` (paper-fig1, N perturbed F-16 sets)."""
    from dataclasses import replace
    from . import maneuvers, params
    from .aircraft import load_aircraft
    from .law import LawConfig, initial_state
    from .vectorised import simulate_surrogate_batch
    base = params.load(load_aircraft("f16").params_path("FC1"))
    m = maneuvers.load("paper-fig1")
    rng = np.random.default_rng(0)
    cfg = LawConfig()
    simulate_surrogate_batch([base], m.with_duration(0.01), initial_state(base.wu, 0.1)[None], cfg)
    rates = {}
    for N in sizes:
        duration = min(m.duration_s, max(0.01, steps_per_size / (N * 1000.0)))
        truths = [replace(base, w2=base.w2 * rng.uniform(0.9, 1.1, 14)) for _ in range(N)]
        xi0 = np.tile(initial_state(base.wu, 0.1), (N, 1))
        t0 = time.perf_counter()
        simulate_surrogate_batch(truths, m.with_duration(duration), xi0, cfg)
        wall = time.perf_counter() - t0
        rates[N] = (N * (round(duration * 1000) + 1) / wall, duration)
    return rates


def vector_env_rate(num_envs: int = 1000, steps: int = 200, repeats: int = 3, cpu: bool = False,
                    **options) -> float | None:
    """Environment steps per second of the vectorised surrogate environment (zero residuals,
    f16-fig1, the environment's ``options`` besides), or None without Gymnasium; ``cpu``: per
    second of the process's CPU time, which a shared machine's time-slicing leaves alone."""
    try:
        import gymnasium
    except ImportError:
        return None
    import jsbadapt.envs  # noqa: F401  (registers the ids)
    env = gymnasium.make_vec("jsbadapt/RollCoupledSurrogate-v0", num_envs=num_envs,
                             vectorization_mode="vector_entry_point", **{"maneuver": "f16-fig1", **options})
    env.reset(seed=0)
    actions = np.zeros((num_envs, 3))
    env.step(actions)        # compiled (or loaded from numba's cache) before the clock
    clock = time.process_time if cpu else time.perf_counter
    rates = []
    for _ in range(repeats):
        t0 = clock()
        for _ in range(steps):
            env.step(actions)
        rates.append(num_envs * steps / (clock() - t0))
    return statistics.median(rates)


# issue 15's targets for the doors
TARGET_CLOSED_OVER_OPEN = 1.5
TARGET_VECTOR_ENV_STEPS_S = 5e5


def main() -> int:
    print("jsbadapt benchmark (medians; compare ratios within one run)")
    costs = law_cost()
    for (name, adaptation), (med, p90) in costs.items():
        law_name = "the paper's law" if adaptation == "lyapunov" else "least-squares law"
        ratio = "" if adaptation == "lyapunov" else f"   {med / costs[(name, 'lyapunov')][0]:.2f} x the paper's law's"
        print(f"  law step, {law_name:<17} {name:<15} median {med:6.2f} us   p90 {p90:6.2f} us{ratio}")
    j = jsbsim_ratios()
    print(f"  JSBSim F-16 at 1 kHz, f16-fig1, CPU time a step (medians of {j['chunks']} chunks of {j['chunk']} steps, "
          "interleaved):")
    print(f"    open loop, the surfaces moving as under the least-squares law  {j['open_us']:6.2f} us")
    for name, label in (("ls", "under the least-squares law (jsbadapt fly's)"), ("paper", "under the paper's law"),
                        ("cf", "under the constraint-aware law")):
        target = f"   (target <= {TARGET_CLOSED_OVER_OPEN:g})" if name == "ls" else ""
        print(f"    {label:<62} {j[name + '_us']:6.2f} us   {j[name + '_ratio']:.2f} x open loop{target}")
    print(f"  surrogate paper-fig1 (RK4 at 1 ms): real-time factor {surrogate_rtf():.1f}")
    for N, (rate, duration) in batch_rates().items():
        print(f"  batch surrogate N = {N:5d} ({duration:g} s each): {rate:10.3g} aircraft-steps/s")
    rate = vector_env_rate()
    print("  vectorised surrogate environment N = 1000: " + ("no gymnasium (pip install 'jsbadapt[gym]')"
          if rate is None else f"{rate:10.3g} environment steps/s (target >= {TARGET_VECTOR_ENV_STEPS_S:.0e})"))
    return 0
