"""Benchmarks, measured in one run on this machine (``jsbadapt bench`` or ``scripts/bench.py``).

Prints the law's cost per step for each output set, JSBSim steps per second open loop and under
the law over the same simulated time (and their ratio), the surrogate's real-time factor, and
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


def jsbsim_rates(sim_s: float = 16.0, repeats: int = 3) -> dict:
    """Steps per second of the JSBSim F-16 at 1 kHz: open loop (surfaces held), under the law,
    under the constraint-aware law and under the least-squares law (f16-fig1; the latter two from
    the paper's 10 %, which they fly); and the closed- over open-loop ratio in CPU time too (the
    wall clock's counts the other jobs of a shared machine)."""
    from .aircraft import load_aircraft
    from .jsbsim_plant import JSBSimPlant
    from .case import Case, law_for
    from .runner import fly, start
    n = int(sim_s * 1000)
    paper_law = law_for("f16", False, {"adaptation": "lyapunov"}, rate_hz=1000.0)
    ls_law = law_for("f16", False, {"adaptation": "ls"}, rate_hz=1000.0)
    open_rates, closed_rates, cf_rates, ls_rates, cpu_ratios = [], [], [], [], []
    for _ in range(repeats):
        plant = JSBSimPlant(load_aircraft("f16"), "FC1", 1000.0)
        plant.reset()
        run = plant.fdm.run
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(n):
            run()
        open_rates.append(n / (time.perf_counter() - t0))
        open_cpu = (time.process_time() - c0) / n
        flight, _ = start(Case(maneuver="f16-fig1", duration_s=sim_s, law=paper_law))
        c0 = time.process_time()
        flight.run()
        cpu_ratios.append((time.process_time() - c0) / (flight.steps + 1) / open_cpu)
        closed_rates.append((flight.steps + 1) / flight.loop_s)
        result, _ = fly(Case(maneuver="f16-fig1", duration_s=sim_s, command_filter=True, initial_wu_fraction=0.1))
        cf_rates.append(len(result.t) / result.loop_wall_s)
        result, _ = fly(Case(maneuver="f16-fig1", duration_s=sim_s, law=ls_law))
        ls_rates.append(len(result.t) / result.loop_wall_s)
    o, c, f = statistics.median(open_rates), statistics.median(closed_rates), statistics.median(cf_rates)
    return {"open_steps_s": o, "closed_steps_s": c, "ratio": o / c, "cpu_ratio": statistics.median(cpu_ratios),
            "cf_steps_s": f, "ls_steps_s": statistics.median(ls_rates)}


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
    j = jsbsim_rates()
    print(f"  JSBSim F-16 at 1 kHz, 16 s: open loop {j['open_steps_s']:9.0f} steps/s "
          f"({1e6 / j['open_steps_s']:.1f} us/step), under the law {j['closed_steps_s']:9.0f} steps/s "
          f"({1e6 / j['closed_steps_s']:.1f} us/step), ratio {j['ratio']:.2f} (target <= {TARGET_CLOSED_OVER_OPEN:g}; "
          f"{j['cpu_ratio']:.2f} in CPU time)")
    print(f"  ... under the constraint-aware law {j['cf_steps_s']:9.0f} steps/s ({1e6 / j['cf_steps_s']:.1f} us/step), "
          f"{j['closed_steps_s'] / j['cf_steps_s']:.2f} x the paper's law's step")
    print(f"  ... under the least-squares law {j['ls_steps_s']:9.0f} steps/s ({1e6 / j['ls_steps_s']:.1f} us/step), "
          f"{j['closed_steps_s'] / j['ls_steps_s']:.2f} x the paper's law's step")
    print(f"  surrogate paper-fig1 (RK4 at 1 ms): real-time factor {surrogate_rtf():.1f}")
    for N, (rate, duration) in batch_rates().items():
        print(f"  batch surrogate N = {N:5d} ({duration:g} s each): {rate:10.3g} aircraft-steps/s")
    rate = vector_env_rate()
    print("  vectorised surrogate environment N = 1000: " + ("no gymnasium (pip install 'jsbadapt[gym]')"
          if rate is None else f"{rate:10.3g} environment steps/s (target >= {TARGET_VECTOR_ENV_STEPS_S:.0e})"))
    return 0
