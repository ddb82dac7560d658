"""Closed-loop simulation of a plant under the law, and its recorded result.

The plant protocol: ``reset() -> x0`` (trimmed state), ``state() -> x``, ``known() -> Known``
(the law's constants, g0/V from the measured speed), ``V_fps()``, ``apply(u)`` (the law's u, rad,
deflection from trim), ``advance(dt)``, ``surface_positions()`` (rad, absolute), ``check()``
(a reason to stop, or None). A continuous plant (``continuous = True``) also has
``xdot(x, u)``: plant, law and command generator are then integrated together by classical RK4
at the loop step (1 ms by default). Otherwise (or with ``sampled=True``) the law runs as a
sampled controller: each step
it reads ``x``, writes ``u`` (held over the step), advances the plant and integrates its own
state by forward Euler and the command generator exactly (its matrix exponential).
"""

from __future__ import annotations

import csv
import json
import math
import time
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import scipy.linalg

from . import command, maneuvers, metrics, params as params_mod
from .aircraft import load_aircraft
from .errors import InputError
from .law import W1H, W2H, WUH, LawConfig, LawOutput, SingularityError, initial_state, law, lyapunov_U2
from .maneuvers import Maneuver
from .outputs import OutputSet, output_set
from .params import W1_NAMES, W2_NAMES, WU_NAMES

ALPHA_DEPARTURE_DEG = 45.0
BETA_DEPARTURE_DEG = 30.0
STATE_NAMES = ("p", "q", "r", "alpha", "beta", "phi", "theta")
STATE_UNITS = ("deg_s", "deg_s", "deg_s", "deg", "deg", "deg", "deg")
ESTIMATE_NAMES = W1_NAMES + W2_NAMES + WU_NAMES


@dataclass(frozen=True)
class RunOptions:
    """How a run is flown.

    ``xi0`` is the law's initial state (26,) (see :func:`jsbadapt.law.initial_state`);
    ``w_true`` (23,), when known, adds the Lyapunov function U2 to the record. ``sampled``
    flies a continuous plant under the sampled law too, as JSBSim is flown.
    """

    xi0: np.ndarray
    law: LawConfig = field(default_factory=LawConfig)
    rate_hz: float = 1000.0
    w_true: np.ndarray | None = None
    sampled: bool = False


@dataclass
class RunResult:
    """Every loop step of a run: arrays with a leading time axis (n,)."""

    plant: str
    maneuver: Maneuver
    outputs: OutputSet
    t: np.ndarray
    x: np.ndarray          # (n, 7) rad, rad/s
    yc: np.ndarray         # (n, 3) rad
    e: np.ndarray          # (n, 3) rad
    u: np.ndarray          # (n, 3) rad, the law's u
    surfaces: np.ndarray   # (n, 3) rad, the deflections the plant applied
    xi: np.ndarray         # (n, 26)
    s: np.ndarray          # (n, 3) the law's surface variable s = e + K0 xs
    omega_t: np.ndarray    # (n, 3) rad/s, omega - omega_d
    V_fps: np.ndarray      # (n,)
    U2: np.ndarray | None
    diverged: bool = False
    reason: str = ""
    diverged_at_s: float | None = None
    wall_time_s: float = 0.0
    dt_s: float = 0.001

    def write_timeseries(self, path: Path, every: int = 1) -> None:
        """``timeseries.csv``: t, state (deg, deg/s), V, commands, errors, u (deg), estimates."""
        labels = self.outputs.labels
        header = (["t"] + [f"{n}_{u}" for n, u in zip(STATE_NAMES, STATE_UNITS)] + ["V_fps"]
                  + [f"{n}_c_deg" for n in labels] + [f"e_{n}_deg" for n in labels]
                  + ["da_deg", "dr_deg", "de_deg", "da_pos_deg", "dr_pos_deg", "de_pos_deg"]
                  + [f"{n}_hat" for n in ESTIMATE_NAMES] + (["U2"] if self.U2 is not None else []))
        cols = [self.t[:, None], np.degrees(self.x), self.V_fps[:, None], np.degrees(self.yc),
                np.degrees(self.e), np.degrees(self.u), np.degrees(self.surfaces), self.xi[:, 3:]]
        if self.U2 is not None:
            cols.append(self.U2[:, None])
        table = np.hstack(cols)
        idx = np.arange(0, len(self.t), max(1, every))
        if len(self.t) and idx[-1] != len(self.t) - 1:
            idx = np.append(idx, len(self.t) - 1)
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(header)
            for row in table[idx]:
                w.writerow([f"{v:.10g}" for v in row])


class _Recorder:
    def __init__(self, n: int, with_U2: bool) -> None:
        self.t = np.empty(n)
        self.x = np.empty((n, 7))
        self.yc = np.empty((n, 3))
        self.e = np.empty((n, 3))
        self.u = np.empty((n, 3))
        self.surfaces = np.empty((n, 3))
        self.xi = np.empty((n, 26))
        self.s = np.empty((n, 3))
        self.omega_t = np.empty((n, 3))
        self.V = np.empty(n)
        self.U2 = np.empty(n) if with_U2 else None
        self.n = 0

    def add(self, t, x, zc, lo: LawOutput, xi, surfaces, V, U2) -> None:
        i = self.n
        self.t[i], self.x[i], self.yc[i], self.e[i], self.u[i] = t, x, zc[0], lo.e, lo.u
        self.surfaces[i], self.xi[i], self.V[i] = surfaces, xi, V
        self.s[i], self.omega_t[i] = lo.s, lo.omega_t
        if self.U2 is not None:
            self.U2[i] = U2
        self.n += 1

    def arrays(self) -> dict:
        n = self.n
        return dict(t=self.t[:n], x=self.x[:n], yc=self.yc[:n], e=self.e[:n], u=self.u[:n],
                    surfaces=self.surfaces[:n], xi=self.xi[:n], s=self.s[:n], omega_t=self.omega_t[:n],
                    V_fps=self.V[:n],
                    U2=None if self.U2 is None else self.U2[:n])


def departure(x: np.ndarray, u: np.ndarray) -> str | None:
    """Why this state ends a run (non-finite, departed), or None."""
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(u))):
        return "non-finite state or control"
    if abs(x[3]) > math.radians(ALPHA_DEPARTURE_DEG):
        return f"departure: |alpha| = {math.degrees(abs(x[3])):.1f} deg > {ALPHA_DEPARTURE_DEG:g} deg"
    if abs(x[4]) > math.radians(BETA_DEPARTURE_DEG):
        return f"departure: |beta| = {math.degrees(abs(x[4])):.1f} deg > {BETA_DEPARTURE_DEG:g} deg"
    return None


def _segment_index(starts: np.ndarray, t: float, dt: float) -> int:
    # targets switch on the loop's grid: the step that starts at (or within half a step of) a switch
    return int(np.searchsorted(starts, t + 0.5 * dt, side="right") - 1)


def simulate(plant, maneuver: Maneuver, options: RunOptions) -> RunResult:
    """Fly ``maneuver`` on ``plant`` under the law; a divergence ends the run and is reported."""
    wall0 = time.perf_counter()
    out = output_set(maneuver.outputs)
    cfg = options.law
    x = plant.reset()
    k = plant.known()
    starts, targets = maneuver.schedule(out.trim_y(k))
    a = maneuver.command_coefficients
    dt = 1.0 / options.rate_hz
    n_steps = int(round(maneuver.duration_s * options.rate_hz))
    zc = command.at_rest(out.y(x))
    xi = np.array(options.xi0, float)
    w_true = options.w_true
    rec = _Recorder(n_steps + 1, w_true is not None)
    reason, t_fail = "", None

    def evaluate(x_, xi_, zc_, k_):
        return law(x_, xi_, zc_, out, k_, cfg)

    continuous = getattr(plant, "continuous", False) and not options.sampled
    if continuous:
        xdot = plant.xdot

        def f(x_, xi_, zc_, ystar):
            lo = evaluate(x_, xi_, zc_, k)
            return xdot(x_, lo.u), lo.xi_dot, command.derivative(zc_, ystar, a), lo
    else:
        # exact discretisation of the linear command generator, one 3x3 map for every channel
        Ac = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-a[0], -a[1], -a[2]]])
        Ad = scipy.linalg.expm(Ac * dt)
        Bd = (Ad - np.eye(3)) @ np.linalg.solve(Ac, np.array([0.0, 0.0, a[0]]))

    for n in range(n_steps + 1):
        t = n * dt
        ystar = targets[_segment_index(starts, t, dt)]
        try:
            if continuous:
                kx1, kxi1, kz1, lo = f(x, xi, zc, ystar)
            else:
                k = plant.known()
                lo = evaluate(x, xi, zc, k)
        except SingularityError as exc:
            reason, t_fail = f"singular: {exc}", t
            break
        why = departure(x, lo.u)
        if why:
            reason, t_fail = why, t
            break
        plant.apply(lo.u)
        rec.add(t, x, zc, lo, xi, plant.surface_positions(), plant.V_fps(),
                lyapunov_U2(lo, xi, w_true, cfg) if w_true is not None else 0.0)
        if n == n_steps:
            break
        try:
            if continuous:
                h = dt
                kx2, kxi2, kz2, _ = f(x + 0.5 * h * kx1, xi + 0.5 * h * kxi1, zc + 0.5 * h * kz1, ystar)
                kx3, kxi3, kz3, _ = f(x + 0.5 * h * kx2, xi + 0.5 * h * kxi2, zc + 0.5 * h * kz2, ystar)
                kx4, kxi4, kz4, _ = f(x + h * kx3, xi + h * kxi3, zc + h * kz3, ystar)
                x = x + h / 6.0 * (kx1 + 2 * kx2 + 2 * kx3 + kx4)
                xi = xi + h / 6.0 * (kxi1 + 2 * kxi2 + 2 * kxi3 + kxi4)
                zc = zc + h / 6.0 * (kz1 + 2 * kz2 + 2 * kz3 + kz4)
            else:
                plant.advance(dt)
                xi = xi + dt * lo.xi_dot
                zc = Ad @ zc + np.outer(Bd, ystar)
                x = plant.state()
                why = plant.check()
                if why:
                    reason, t_fail = why, t + dt
                    break
        except SingularityError as exc:
            reason, t_fail = f"singular: {exc}", t
            break
        except (OverflowError, ValueError) as exc:    # math on an overflowing RK4 stage
            if isinstance(exc, InputError):
                raise
            reason, t_fail = "non-finite state during integration", t
            break
        if not np.all(np.isfinite(x)):
            reason, t_fail = "non-finite state", t + dt
            break

    return RunResult(plant=plant.name, maneuver=maneuver, outputs=out, **rec.arrays(),
                     diverged=bool(reason), reason=reason, diverged_at_s=t_fail,
                     wall_time_s=time.perf_counter() - wall0, dt_s=dt)


# --- a configured case: what `jsbadapt fly` (and a batch) flies ---------------------------------

PAPER_WU_FRACTION = 0.1
JSBSIM_WU_FRACTION = 0.5
LAW_KEYS = {"c11", "c22", "K0", "L1", "L2", "L3", "singular_tol", "initial_wu_fraction", "initial_estimates"}
_ESTIMATE_SLOTS = ({n: W1H.start + i for i, n in enumerate(W1_NAMES)}
                   | {n: W2H.start + i for i, n in enumerate(W2_NAMES)}
                   | {n: WUH.start + i for i, n in enumerate(WU_NAMES)})


@dataclass(frozen=True)
class Case:
    """One flight: plant, aircraft, flight condition, maneuver, law and initial estimates.

    ``fc`` defaults to the maneuver's; ``params`` to the aircraft's set at ``fc`` (the surrogate's
    truth) and, for the initial estimates, its FC1 set (the paper's choice). ``initial_wu_fraction``
    defaults to 0.1 (the paper's) on the surrogate and 0.5 on JSBSim. ``initial_estimates`` sets
    single estimates by parameter name; ``oracle`` starts every estimate at the truth (surrogate).
    """

    plant: str = "jsbsim"
    aircraft: str = "f16"
    fc: str | None = None
    maneuver: str = "f16-fig1"
    params: str | None = None
    rate_hz: float = 1000.0
    duration_s: float | None = None
    initial_wu_fraction: float | None = None
    initial_estimates: dict = field(default_factory=dict)
    law: LawConfig = field(default_factory=LawConfig)
    autothrottle: bool = True
    oracle: bool = False
    sampled: bool = False


def load_law_file(path: str | Path) -> dict:
    """A TOML file of gains and initial estimates (keys ``LAW_KEYS``)."""
    try:
        data = tomllib.loads(Path(path).read_text())
    except OSError as exc:
        raise InputError(f"cannot read law file {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: malformed TOML: {exc}") from None
    unknown = [k for k in data if k not in LAW_KEYS]
    if unknown:
        raise InputError(f"{path}: unknown key {unknown[0]!r} (known: {', '.join(sorted(LAW_KEYS))})")
    return data


def law_config(values: dict, adapt: bool = True) -> LawConfig:
    """A :class:`LawConfig` from gain values by name (unnamed gains keep the paper's)."""
    names = {f.name for f in fields(LawConfig)}
    kw = {k: v for k, v in values.items() if k in names and v is not None}
    kw["adapt"] = adapt and kw.get("adapt", True)
    try:
        return LawConfig(**kw)
    except (TypeError, ValueError) as exc:
        raise InputError(f"bad law option: {exc}") from None


def _initial_xi(case: Case, reference: params_mod.ParameterSet, truth: params_mod.ParameterSet | None):
    fraction = case.initial_wu_fraction
    if fraction is None:
        fraction = JSBSIM_WU_FRACTION if case.plant == "jsbsim" else PAPER_WU_FRACTION
    if isinstance(fraction, bool) or not isinstance(fraction, (int, float)) or not math.isfinite(fraction) \
            or fraction <= 0:
        raise InputError(f"initial_wu_fraction must be a positive number, got {fraction!r}")
    xi0 = initial_state(reference.wu, float(fraction))
    if case.oracle:
        if truth is None:
            raise InputError("--oracle needs the true parameters: it is for the surrogate plant")
        xi0[3:] = truth.w
    for name, value in case.initial_estimates.items():
        if name not in _ESTIMATE_SLOTS:
            raise InputError(f"[initial_estimates]: unknown parameter {name!r}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InputError(f"[initial_estimates] {name} must be a finite number, got {value!r}")
        xi0[_ESTIMATE_SLOTS[name]] = value
    return xi0, float(fraction)


def make_plant(case: Case, ac, fc: str, truth):
    if case.plant == "surrogate":
        from .surrogate import SurrogatePlant
        return SurrogatePlant(truth)
    if case.plant == "jsbsim":
        from .jsbsim_plant import JSBSimPlant
        return JSBSimPlant(ac, fc, case.rate_hz, autothrottle=case.autothrottle)
    raise InputError(f"unknown plant {case.plant!r} (known: jsbsim, surrogate)")


def fly(case: Case) -> tuple[RunResult, dict]:
    """Fly a case: its recorded result and its ``summary.json``."""
    maneuver = maneuvers.load(case.maneuver)
    if case.duration_s is not None:
        maneuver = maneuver.with_duration(case.duration_s)
    if not (isinstance(case.rate_hz, (int, float)) and math.isfinite(case.rate_hz) and case.rate_hz > 0):
        raise InputError(f"the loop rate must be a positive number of Hz, got {case.rate_hz!r}")
    ac = load_aircraft(case.aircraft)
    fc = case.fc or maneuver.fc or "FC1"
    ac.flight_condition(fc)
    if case.params:
        reference = params_mod.load(case.params)
    else:
        reference = params_mod.load(ac.params_path("FC1" if "FC1" in ac.flight_conditions else fc))
    truth = None
    if case.plant == "surrogate":
        truth = reference if case.params else params_mod.load(ac.params_path(fc))
    xi0, fraction = _initial_xi(case, reference, truth)
    plant = make_plant(case, ac, fc, truth)
    result = simulate(plant, maneuver, RunOptions(xi0=xi0, law=case.law, rate_hz=case.rate_hz,
                                                  w_true=None if truth is None else truth.w,
                                                  sampled=case.sampled))
    extra = {"aircraft": ac.name, "fc": fc, "params": str(case.params or ac.params_path(fc)),
             "initial_wu_fraction": fraction,
             "initial_wu_reference": "the params file" if case.params else f"{ac.name} FC1",
             "oracle": case.oracle, "adapt": case.law.adapt, "reference": maneuver.reference,
             "loop": "sampled" if case.sampled or case.plant == "jsbsim" else "continuous"}
    if case.plant == "jsbsim":
        extra["autothrottle"] = case.autothrottle
        extra["saturation"] = metrics.saturation(result.surfaces, result.dt_s, plant.limits_rad,
                                                 plant.rate_limits_rad_s)
    return result, metrics.summary(result, **extra)


def write_run(out: Path, result: RunResult, summary: dict, record_hz: float = 100.0) -> None:
    """``summary.json`` and ``timeseries.csv`` into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    result.write_timeseries(out / "timeseries.csv", every=max(1, int(round(1.0 / (result.dt_s * record_hz)))))
