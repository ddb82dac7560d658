"""A configured case, what ``jsbadapt fly`` and a campaign fly, and its assembly: the maneuver,
the aircraft, the true parameters (surrogate), the law's gains and initial state, the plant.

:func:`prepare` turns a :class:`Case` into everything but the flight, each problem an
:class:`~jsbadapt.errors.InputError`; :func:`make_plant` builds its plant.
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from . import data_path, maneuvers, params as params_mod, schemas
from .aircraft import load_aircraft
from .errors import InputError
from .files import read_toml
from .law import (IDENTIFICATION_HZ, IDENTIFICATION_MIN_RATE_HZ, IDENTIFICATION_SAMPLES, LS_PRIORS, W1H, W2H, WUH,
                  LawConfig, identification_input, initial_state, modular_gains, project_estimates)
from .maneuvers import Maneuver
from .params import W1_NAMES, W2_NAMES, WU_NAMES

# --- a configured case: what `jsbadapt fly` (and a batch) flies ---------------------------------

PAPER_WU_FRACTION = 0.1
JSBSIM_WU_FRACTION = 0.5
# the least-squares law's identification input (law.identification_input) unless a case names it,
# from this loop rate (its 9 Hz at 11 samples a period); below, a case that names it flies it slower
IDENTIFICATION_INPUT = True
IDENTIFICATION_INPUT_FROM_HZ = IDENTIFICATION_SAMPLES * IDENTIFICATION_HZ
# the identifier's covariances (ls_p0) from a known model: its start weighs against the flight's
# first data (law_for)
KNOWN_MODEL_P0 = 1e5
# the least-squares law guards Dh at this share of the least ratio Remark 1's set admits: the
# projection acts on the estimates' rates, so a law step may carry one a little past a bound
DH_FLOOR_SHARE = 0.5
FLIGHTGEAR_RATE_HZ = 60.0   # FlightGear's own frame rate: faster would only fill its socket
MAX_STEPS = 10_000_000      # every step is recorded, about 400 bytes of it: a 10,000 s flight at 1 kHz
LAW_KEYS = set(schemas.LawFile.model_fields)     # a --law file's keys
_ESTIMATE_SLOTS = ({n: W1H.start + i for i, n in enumerate(W1_NAMES)}
                   | {n: W2H.start + i for i, n in enumerate(W2_NAMES)}
                   | {n: WUH.start + i for i, n in enumerate(WU_NAMES)})


@dataclass(frozen=True)
class Case:
    """One flight: plant, aircraft, flight condition, maneuver, law and initial estimates.

    ``fc`` defaults to the maneuver's; ``params`` to the aircraft's set at ``fc`` (the surrogate's
    truth) and, for the initial estimates, its reference set (FC1's, the paper's choice, where it has one). ``initial_wu_fraction``
    defaults to 0.1 (the paper's) on the surrogate and for the constraint-aware law, 0.5 for the
    paper's law on JSBSim. ``initial_estimates`` sets
    single estimates by parameter name; ``oracle`` starts every estimate at the truth: the
    surrogate's, or on JSBSim the Eq. 28 set at the flight's nominal condition (``params``, else
    the set identified from the aircraft there; its own truth is not Eq. 28's), the issue's "true
    estimates" (``initial_wu_fraction`` then unused). A case with a ``law`` of its own flies it as
    given: :func:`law_for` with ``oracle`` makes the law that trusts such a start.
    """

    plant: str = "jsbsim"
    aircraft: str = "f16"
    fc: str | None = None
    maneuver: str = "f16-fig1"
    params: str | None = None
    rate_hz: float = 1000.0                # the law's sample rate
    fdm_rate_hz: float | None = None       # JSBSim's (None: see jsbsim_plant.fdm_rate_for, 1 kHz)
    duration_s: float | None = None
    initial_wu_fraction: float | None = None
    initial_estimates: dict = field(default_factory=dict)
    law: LawConfig | None = None           # None: :func:`law_for` the aircraft, plant and rate
    autothrottle: bool = True
    oracle: bool = False
    sampled: bool = False
    projection: bool = True                # Remark 1, where the aircraft gives its control signs
    command_filter: bool = False           # the constraint-aware (command-filtered) law
    params_scale: tuple | None = None      # (23,) multipliers of the surrogate's true (w1, w2, wu)
    estimates_scale: tuple | None = None   # (23,) multipliers of the initial estimates
    mach_scale: float = 1.0                # the flight condition's Mach (JSBSim) or V (surrogate)
    turbulence: str | None = None          # JSBSim: light, moderate or severe (MIL-F-8785C, Dryden)
    turbulence_seed: int = 0
    wind_ned_fps: tuple = (0.0, 0.0, 0.0)  # JSBSim: steady wind, north, east, down
    gust_fps: float = 0.0                  # JSBSim: a 1-cosine gust of this magnitude (0: none)
    gust_direction_ned: tuple = (0.0, 1.0, 0.0)   # its direction (normalised): lateral by default
    gust_start_s: float = 1.0
    gust_durations_s: tuple = (0.5, 0.0, 0.5)     # rise, steady, fall
    sensor_noise_deg: tuple | None = None  # (7,) std of the measured p, q, r (deg/s), alpha, beta, phi, theta (deg)
    sensor_delay_s: float = 0.0
    sensor_seed: int = 0
    surface_limits: bool = False           # surrogate: the aircraft's surface position and rate limits (sampled)
    flightgear: tuple | None = None        # JSBSim: (host, port) of JSBSim's FlightGear output, UDP
    realtime: bool = False                 # JSBSim: paced to the wall clock


def load_law_file(path: str | Path) -> dict:
    """A TOML file of gains and initial estimates (keys ``LAW_KEYS``)."""
    return schemas.validate(schemas.LawFile, read_toml(path, "law file"), str(path)).values()


def default_adaptation(plant: str, command_filter: bool) -> str:
    """The law a case flies unless it names one (``adaptation``): the least-squares law on JSBSim,
    the one that flies real air; the paper's (``"lyapunov"``) on the surrogate, its own design
    model, and with the command filter, which takes no other."""
    return "ls" if plant == "jsbsim" and not command_filter else "lyapunov"


def knows_the_model(estimates: dict) -> bool:
    """Whether initial estimates by name start every parameter the identifier learns (w2 and wu):
    a law that starts from an identified model."""
    return all(n in estimates for n in W2_NAMES + WU_NAMES)


def law_for(aircraft: str, command_filter: bool, values: dict | None = None, adapt: bool = True,
            rate_hz: float = 1000.0, plant: str = "jsbsim", initial_estimates: dict | None = None,
            oracle: bool = False) -> LawConfig:
    """The law a case on ``plant`` flies, under ``values`` by name (an ``adaptation`` not named is
    :func:`default_adaptation`'s). Its gains by default: the paper's for its law; for
    the constraint-aware law the aircraft's ``[command_filtered_law]`` (gains that tolerate the
    paper's 10 % estimates on this airframe's actuators), the paper's where it names none; for the
    least-squares adaptation (``adaptation = "ls"``) :func:`jsbadapt.law.modular_gains` at the
    loop rate ``rate_hz``, for the sensors' ``design_noise_deg`` (0 by default), the aircraft's
    actuators and its reference condition's control power, with the identifier's residual cancelled
    (``ls_residual`` 1) and, without a design noise, the angle of attack's and the sideslip equations'
    in the virtual control (``ls_output_residual`` (1, 1)), its normalisation ``ls_kappa`` 0.05 s and z_alpha identified (``ls_w1``)
    within 0.5 to 2 times the reference condition's (``z_alpha_range``: the F-16's FC2 value is 1.6
    times its FC1's), and ``identification_input`` (:data:`IDENTIFICATION_INPUT` by default from
    :data:`IDENTIFICATION_INPUT_FROM_HZ`, 99 Hz) adds :func:`jsbadapt.law.identification_input`'s at
    the loop rate; named below 99 Hz it flies at the rate's eleventh, an :class:`InputError` below
    50 Hz (why not by default there: docs/least-squares-law.md). A law that starts from an identified
    model (``oracle``, or :func:`knows_the_model` of the case's ``initial_estimates``) has nothing to
    probe for: its input is off unless ``identification_input`` is named (measured on JSBSim from
    the identified set, calm air: with the input, 5 of the 12 figures of f16-fig1 and paper-fig3 at
    1 kHz and 100 Hz fly up to 4.3 % worse than from 10 % at c41aa9e's law, because its P0 1e10 lets the first data
    override the start and e_max falls inside its window), and its identifier's covariances start
    at :data:`KNOWN_MODEL_P0` (1e5) instead of 1e8, so that the first data in closed loop, where a
    gust's moment and the surface answering it are correlated, cannot tear the start down (measured
    on JSBSim, paper-fig3 at FC2, 100 Hz, light turbulence with the issue's noise and 10 ms delay:
    at 1e8 l_delta_a fell from the identified 27.0 to 9.2 by 0.36 s (seed 5) and roll e_max p95
    over 20 seeds was 0.92 deg, the 10 % start's 0.91; at 1e5 0.44, at 1e4 0.43, at 1e6 0.60. In
    calm air at 50 Hz 1e8 flew f16-fig1's alpha at 0.074 deg against the 10 % start's 0.044, 1e5 at
    0.035)."""
    ac = load_aircraft(aircraft)
    defaults = ac.command_filtered_law if command_filter else {}
    values = dict(values or {})
    if values.get("adaptation") is None:
        values["adaptation"] = default_adaptation(plant, command_filter)
    noise = values.pop("design_noise_deg", 0.0)
    named = values.pop("identification_input", None)
    if named is not None and not isinstance(named, bool):
        raise InputError(f"identification_input must be true or false, got {named!r}")
    if named and values.get("adaptation") != "ls":
        raise InputError("the identification input (identification_input) serves the least-squares adaptation")
    if isinstance(noise, bool) or not isinstance(noise, (int, float)) or not (math.isfinite(noise) and noise >= 0):
        raise InputError(f"design_noise_deg must be a non-negative number, got {noise!r}")
    if values.get("adaptation") == "ls":
        ref = params_mod.load(ac.params_path(ac.reference_fc))
        power = [ref.wu[WU_NAMES.index(n)] for n in ("l_delta_a", "m_delta_e", "n_delta_r")]
        # kappa 0.05 s: no estimate moves faster than 20 /s, so a gust's moment cannot pull the
        # aileron's estimate to its floor within a tenth of a second (measured: it did at 0.02 s,
        # moderate turbulence seed 19, f16-fig1 at 100 Hz, Dh singular at 0.85 s)
        rule = modular_gains(rate_hz, noise, power, ac.rate_limits().min(axis=0))
        if values.get("c11") is not None and values.get("c11_large") is None and values.get("s_knee_deg") is None:
            # a c11 of one's own is the linear output loop unless a knee is named with it
            rule = {k: v for k, v in rule.items() if k not in ("c11_large", "s_knee_deg")}
        z_alpha = ref.w1[W1_NAMES.index("z_alpha")]
        z_range = tuple(sorted((0.5 * z_alpha, 2.0 * z_alpha))) if z_alpha else (-math.inf, math.inf)
        # the output equations' residuals with the control-power rule, whose bounds it carries
        ores = {} if noise else {"ls_output_residual": [1.0, 1.0]}
        defaults = {**defaults, "ls_residual": 1.0, "ls_kappa": 0.05, "ls_w1": True, "z_alpha_range": z_range,
                    **ores, **rule}
        known = oracle or knows_the_model(initial_estimates or {})
        on = IDENTIFICATION_INPUT and not known and rate_hz >= IDENTIFICATION_INPUT_FROM_HZ if named is None else named
        ident = identification_input(rate_hz, ac.rate_limits().min(axis=0), power) if on else {}
        if on and not ident:
            raise InputError(f"identification_input: a {rate_hz:g} Hz loop is too slow for it (at least "
                             f"{IDENTIFICATION_MIN_RATE_HZ:g} Hz)")
        if ident:
            # z_alpha's identifier keeps the settings it has without the input (law._ls_w1_into)
            keep = {"ls_w1_p0": LawConfig.ls_p0, "ls_w1_kappa": defaults["ls_kappa"],
                    "ls_w1_highpass": LawConfig.ls_highpass}
            defaults = {**defaults, **keep, **ident}
        elif known:
            defaults = {**defaults, "ls_p0": KNOWN_MODEL_P0}
    elif noise:
        raise InputError("design_noise_deg sets the least-squares law's gains: fly it with adaptation = \"ls\"")
    unknown = [k for k in defaults if k not in LAW_KEYS]
    if unknown:
        raise InputError(f"aircraft {aircraft!r} [command_filtered_law]: unknown key {unknown[0]!r}")
    return law_config({**defaults, **values}, adapt)


def law_config(values: dict, adapt: bool = True) -> LawConfig:
    """A :class:`LawConfig` from gain values by name (unnamed gains keep the paper's)."""
    names = {f.name for f in fields(LawConfig)}
    kw = {k: v for k, v in values.items() if k in names and v is not None}
    kw["adapt"] = adapt and kw.get("adapt", True)
    try:
        return LawConfig(**kw)
    except (TypeError, ValueError) as exc:
        raise InputError(f"bad law option: {exc}") from None


def _initial_xi(case: Case, reference: params_mod.ParameterSet, start: params_mod.ParameterSet | None,
                cfg: LawConfig):
    """The law's initial state: wuh from ``reference`` scaled by the case's fraction, or under
    ``oracle`` every estimate from ``start``; then the case's scale and single estimates."""
    fraction = case.initial_wu_fraction if case.initial_wu_fraction is not None else default_wu_fraction(case, cfg)
    if isinstance(fraction, bool) or not isinstance(fraction, (int, float)) or not math.isfinite(fraction) \
            or fraction <= 0:
        raise InputError(f"initial_wu_fraction must be a positive number, got {fraction!r}")
    xi0 = initial_state(reference.wu, float(fraction), case.command_filter,
                        cfg.ls_p0 if cfg.adaptation == "ls" else None, cfg.ls_w1_p0,
                        **{name: getattr(cfg, name) for name in LS_PRIORS})
    if case.oracle:
        xi0[3:26] = start.w
    if case.estimates_scale is not None:
        xi0[3:26] *= _scale(case.estimates_scale, "estimates_scale")
    for name, value in case.initial_estimates.items():
        if name not in _ESTIMATE_SLOTS:
            raise InputError(f"[initial_estimates]: unknown parameter {name!r}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InputError(f"[initial_estimates] {name} must be a finite number, got {value!r}")
        xi0[_ESTIMATE_SLOTS[name]] = value
    return xi0, float(fraction)


def default_wu_fraction(case: Case, cfg: LawConfig) -> float:
    """The fraction of the reference wu the estimates start at unless the case names one."""
    # the plain law on JSBSim needs a better start than the paper's; the constraint-aware law's
    # gains were tuned from the paper's, and the least-squares law learns from it
    return JSBSIM_WU_FRACTION if case.plant == "jsbsim" and not case.command_filter \
        and cfg.adaptation != "ls" else PAPER_WU_FRACTION


def default_law(case: Case) -> LawConfig:
    """The law ``case`` flies unless it carries one: :func:`law_for` its aircraft, plant and rate."""
    return law_for(case.aircraft, case.command_filter, rate_hz=case.rate_hz, plant=case.plant,
                   initial_estimates=case.initial_estimates, oracle=case.oracle)


def _scale(values, name: str) -> np.ndarray:
    arr = np.asarray(values, float)
    if arr.shape != (23,) or not np.all(np.isfinite(arr)):
        raise InputError(f"{name} needs 23 finite multipliers (w1, w2, wu), got {arr.size}")
    return arr


def perturbed(truth: params_mod.ParameterSet, params_scale=None, mach_scale: float = 1.0) -> params_mod.ParameterSet:
    """A surrogate set with its (w1, w2, wu) scaled and its speed (so g0/V) scaled by ``mach_scale``."""
    if params_scale is not None:
        w = truth.w * _scale(params_scale, "params_scale")
        truth = replace(truth, w1=w[0:2], w2=w[2:16], wu=w[16:23])
    if mach_scale != 1.0:
        fc = truth.fc
        truth = replace(truth, fc=replace(fc, mach=fc.mach * mach_scale, V_fps=fc.V_fps * mach_scale))
    return truth


def sensor_options(case: Case) -> dict:
    """The :class:`~jsbadapt.loop.RunOptions` of the case's sensor (noise and delay), checked."""
    if case.sensor_noise_deg is None and not case.sensor_delay_s:
        return {}
    noise = None
    if case.sensor_noise_deg is not None:
        noise = np.broadcast_to(np.radians(np.asarray(case.sensor_noise_deg, float)), (7,)).copy()
        if not np.all(np.isfinite(noise)) or np.any(noise < 0):
            raise InputError(f"sensor noise: 1 or 7 non-negative numbers, got {case.sensor_noise_deg!r}")
    if not (math.isfinite(case.sensor_delay_s) and case.sensor_delay_s >= 0):
        raise InputError(f"sensor delay must be a non-negative number of seconds, got {case.sensor_delay_s!r}")
    # the sensor holds whole loop samples: a delay between them would fly another delay than the
    # predictor and the identifier are told of
    steps = case.sensor_delay_s * case.rate_hz
    if abs(steps - round(steps)) > 1e-6:
        raise InputError(f"--sensor-delay {case.sensor_delay_s:g} s is not a whole number of the {case.rate_hz:g} Hz "
                         f"loop's {1.0 / case.rate_hz:g} s samples: give a multiple of it, or a faster --rate")
    return {"sensor_noise": noise, "sensor_delay_steps": int(round(steps)), "sensor_seed": int(case.sensor_seed)}


def make_plant(case: Case, ac, fc: str, truth):
    if case.plant == "surrogate":
        from .surrogate import SurrogatePlant
        if case.turbulence or any(case.wind_ned_fps) or case.gust_fps:
            raise InputError("turbulence, wind and gusts are JSBSim's: fly them on --plant jsbsim")
        if case.fdm_rate_hz is not None:
            raise InputError("--fdm-rate is JSBSim's: the surrogate integrates at the loop step")
        if case.flightgear or case.realtime:
            raise InputError("--flightgear and --realtime are JSBSim's: fly them on --plant jsbsim")
        if case.surface_limits:
            return SurrogatePlant(truth, limits_rad=ac.limits(), rate_limits_rad_s=ac.rate_limits())
        return SurrogatePlant(truth)
    if case.plant == "jsbsim":
        from .jsbsim_plant import Gust, JSBSimPlant, flightgear_directive
        from .passthrough import cache_root
        durations = tuple(case.gust_durations_s)
        if len(durations) != 3:
            raise InputError(f"gust durations: rise, steady, fall (s), got {durations!r}")
        gust = Gust(case.gust_fps, case.gust_direction_ned, case.gust_start_s, *durations) if case.gust_fps else None
        directive = None
        if case.flightgear:
            (folder := cache_root() / "outputs").mkdir(parents=True, exist_ok=True)
            directive = flightgear_directive(*case.flightgear, FLIGHTGEAR_RATE_HZ, folder)
        return JSBSimPlant(ac, fc, case.rate_hz, autothrottle=case.autothrottle, mach_scale=case.mach_scale,
                           turbulence=case.turbulence, turbulence_seed=case.turbulence_seed,
                           wind_ned_fps=case.wind_ned_fps, fdm_rate_hz=case.fdm_rate_hz, gust=gust,
                           output_directive=directive, realtime=case.realtime)
    raise InputError(f"unknown plant {case.plant!r} (known: jsbsim, surrogate)")


@dataclass
class Prepared:
    """A case made ready to fly: its maneuver, aircraft, truth, initial state and law."""

    case: Case
    maneuver: Maneuver
    aircraft: object
    fc: str
    truth: params_mod.ParameterSet | None
    xi0: np.ndarray
    law: LawConfig
    extra: dict          # the summary's fields beyond the figures


def prepare(case: Case) -> Prepared:
    """Everything about a case but the flying (every problem an :class:`InputError`)."""
    ac = load_aircraft(case.aircraft)
    maneuver = maneuvers.load(case.maneuver, ac.directory)
    if case.duration_s is not None:
        maneuver = maneuver.with_duration(case.duration_s)
    if not (isinstance(case.rate_hz, (int, float)) and math.isfinite(case.rate_hz) and case.rate_hz > 0):
        raise InputError(f"the loop rate must be a positive number of Hz, got {case.rate_hz!r}")
    steps = maneuver.duration_s * case.rate_hz
    if steps < 1:
        raise InputError(f"{maneuver.duration_s:g} s at {case.rate_hz:g} Hz is not one step of the loop")
    if steps > MAX_STEPS:
        raise InputError(f"{maneuver.duration_s:g} s at {case.rate_hz:g} Hz is {steps:.3g} steps, more than the "
                         f"{MAX_STEPS:,} a run records (about 4 GB of memory)")
    fc = case.fc or maneuver.fc or "FC1"
    ac.flight_condition(fc)
    if case.params:
        reference = params_mod.load(case.params)
    else:
        reference = params_mod.load(ac.params_path(ac.reference_fc))
    # the set at the flight's condition, read where the case needs it (a JSBSim condition may have
    # none: an untrimmable one is reported as it flies)
    at_fc = functools.cache(lambda: reference if case.params else params_mod.load(ac.params_path(fc)))
    truth = None
    if case.plant == "surrogate":
        truth = perturbed(at_fc(), case.params_scale, case.mach_scale)
    elif case.params_scale is not None:
        raise InputError("params_scale perturbs the surrogate's parameters: it is for the surrogate plant")
    cfg = case.law if case.law is not None else default_law(case)
    if case.command_filter and cfg.adaptation == "ls":
        raise InputError("the least-squares adaptation flies the law without the command filter")
    # JSBSim's own truth is not Eq. 28's: the nearest the law can know is the set identified at the
    # flight's (nominal) condition
    xi0, fraction = _initial_xi(case, reference, truth if truth is not None or not case.oracle else at_fc(), cfg)
    if case.projection and cfg.adapt:
        constraints = ac.control_constraints(reference.wu)
        if constraints is not None:
            cfg = replace(cfg, constraints=constraints)
            floor = ac.dh_ratio_floor(reference.wu)
            if cfg.adaptation == "ls" and cfg.dh_singular_tol is None and floor > 0:
                # the set keeps Dh invertible: its guard refuses nothing the projection admits
                cfg = replace(cfg, dh_singular_tol=min(cfg.singular_tol, DH_FLOOR_SHARE * floor))
            # initial estimates outside the set start on its boundary (a few passes: the rows interact)
            for _ in range(10):
                project_estimates(xi0, cfg.gains)
    if cfg.adaptation == "ls" and cfg.actuator_wn not in (None, float(case.rate_hz)):
        raise InputError(f"actuator_wn: the least-squares law steps at the loop rate ({case.rate_hz:g} Hz: its "
                         f"actuators' model, z_alpha's hold and the noise estimate), got {cfg.actuator_wn:g}")
    if case.command_filter or cfg.adaptation == "ls":
        # the actuators' models, z_alpha's hold and the noise estimate's taps step at the loop rate
        cfg = replace(cfg, actuator_wn=cfg.actuator_wn or float(case.rate_hz))
    if case.command_filter or (cfg.adaptation == "ls" and (case.plant == "jsbsim" or case.surface_limits)):
        # the actuators' limits about the trim deflections of the set at this condition
        trim_u = np.radians(at_fc().trim_u_deg)
        lower, upper = ac.limits()
        cfg = replace(cfg, command_filter=case.command_filter, u_lower=lower - trim_u, u_upper=upper - trim_u,
                      u_rate=ac.rate_limits().min(axis=0))
        if cfg.adaptation == "ls":
            # the identifier's model of the actuators: N FDM steps a law step (1 on the surrogate)
            from .jsbsim_plant import fdm_rate_for
            n_fdm = round(fdm_rate_for(case.rate_hz, case.fdm_rate_hz) / case.rate_hz) if case.plant == "jsbsim" else 1
            cfg = replace(cfg, ls_actuators=True, ls_fdm_steps=float(n_fdm))
    if cfg.adaptation == "ls" and case.sensor_delay_s:
        # the flight computer knows its sensors' latency: the controller acts on the state now, the
        # identifier pairs each measurement with the deflections that made it
        delay = float(case.sensor_delay_s)
        if not 0.0 <= delay <= 0.1:
            raise InputError(f"the least-squares law predicts a sensor delay of 0 to 0.1 s, got --sensor-delay {delay:g}")
        cfg = replace(cfg, predict_s=cfg.predict_s or delay, ls_latency_s=delay if cfg.ls_latency_s is None else cfg.ls_latency_s)

    if cfg.sigma > 0 and cfg.sigma_reference is None:
        cfg = replace(cfg, sigma_reference=xi0[3:26].copy())
    extra = {"aircraft": ac.name, "fc": fc, "params": str(case.params or ac.params_path(fc)),
             "initial_wu_fraction": None if case.oracle else fraction,     # the oracle starts every estimate
             "initial_wu_reference": "the params file" if case.params else f"{ac.name} {ac.reference_fc}",
             "surface_units": list(ac.units),
             "oracle": case.oracle, "adapt": cfg.adapt, "reference": maneuver.reference,
             "projection": cfg.constraints is not None, "sigma": cfg.sigma, "command_filter": cfg.command_filter,
             "adaptation": cfg.adaptation,
             "gains": {n: np.asarray(getattr(cfg, n)).tolist() for n in ("c11", "c22", "K0", "L1", "L2", "L3",
                                                                         "c11_large", "s_knee_deg",
                                                                         "s_knee_noise_sigmas", "ls_observer_k_min",
                                                                         "ls_keep_damping")},
             # the least-squares law's identification input (law._excited), none where its amplitudes are 0
             "identification_input": {"hz": list(cfg.excitation_hz), "deg": np.asarray(cfg.excitation_deg).tolist(),
                                      "s": cfg.excitation_s}
             if cfg.adaptation == "ls" and np.any(np.asarray(cfg.excitation_deg) > 0) else None,
             "loop": "sampled" if case.sampled or case.surface_limits or case.plant == "jsbsim" else "continuous",
             "surface_limits": case.plant == "jsbsim" or case.surface_limits,
             "surface_limit_deg": np.degrees(ac.limits()).T.tolist(),
             "sensor_noise_deg": None if case.sensor_noise_deg is None else list(np.broadcast_to(
                 np.asarray(case.sensor_noise_deg, float), (7,))),
             "sensor_delay_s": case.sensor_delay_s,
             # the noise's draw, where there is noise to draw
             "sensor_seed": case.sensor_seed if _noisy(case) else None}
    return Prepared(case, maneuver, ac, fc, truth, xi0, cfg, extra)


def run_name(case: Case, prepared: Prepared, prefix: tuple = (), extra: tuple = (), plant: bool = True) -> str:
    """The folder name a command writes ``case`` into by default: ``[prefix-][aircraft-]maneuver
    [-plant]-fc`` (the aircraft's name other than the F-16's, where the maneuver's does not begin
    with it), then, for any flight but the one of
    the package's own aircraft and maneuver under the defaults, tags of what it sets (``100Hz``,
    ``oracle``, ``light-s3``, the command's ``extra``) and a hash of all of it (a gain, a wind's
    direction, the aircraft's folder, the maneuver's file and what it holds), so that another
    flight is another folder.
    An option that changes nothing (a turbulence seed without turbulence, the default fraction or
    FDM rate) changes no name; the hash keys on the options, not the law's numbers they make, so a
    later version's default law writes the same folder."""
    from .jsbsim_plant import fdm_rate_for
    c, p = case, prepared
    base_law = default_law(c)
    law = c.law if c.law is not None else base_law
    quiet = not _noisy(c) and not c.sensor_delay_s
    # the flight's settings, those that change nothing at their defaults
    c = replace(c, flightgear=None, realtime=False, law=None,
                turbulence_seed=c.turbulence_seed if c.turbulence is not None else Case.turbulence_seed,
                sensor_seed=Case.sensor_seed if quiet else c.sensor_seed,
                sensor_noise_deg=None if quiet else c.sensor_noise_deg,
                initial_wu_fraction=None if c.initial_wu_fraction == default_wu_fraction(c, law) or c.oracle
                else c.initial_wu_fraction,
                fdm_rate_hz=None if c.plant != "jsbsim" or c.fdm_rate_hz == fdm_rate_for(c.rate_hz)
                else c.fdm_rate_hz,
                **({} if c.gust_fps else {k: getattr(Case, k) for k in
                                          ("gust_direction_ned", "gust_start_s", "gust_durations_s")}))
    tags = [f"{c.rate_hz:g}Hz"] if c.rate_hz != Case.rate_hz else []
    tags += [f"fdm{c.fdm_rate_hz:g}Hz"] if c.fdm_rate_hz is not None else []
    tags += [f"{c.duration_s:g}s"] if c.duration_s is not None else []
    tags += [f"params-{Path(c.params).stem}"] if c.params is not None else []
    tags += [f"wu{c.initial_wu_fraction:g}"] if c.initial_wu_fraction is not None else []
    tags += [tag for on, tag in ((bool(c.initial_estimates), "estimates"), (c.oracle, "oracle"),
                                 (c.command_filter, "cf"), (not c.projection, "plain"),
                                 (not c.autothrottle, "no-autothrottle"), (c.sampled, "sampled"),
                                 (c.surface_limits, "limits"), (any(c.wind_ned_fps), "wind")) if on]
    tags += [f"{c.turbulence}-s{c.turbulence_seed}"] if c.turbulence is not None else []
    tags += [f"gust{c.gust_fps:g}"] if c.gust_fps != 0.0 else []
    tags += [f"n{c.sensor_seed}"] if c.sensor_noise_deg is not None else []
    tags += [f"delay{c.sensor_delay_s * 1000:g}ms"] if c.sensor_delay_s != 0.0 else []
    own, theirs = _fields_exact(law), _fields_exact(base_law)
    law_set = {k: v for k, v in own.items() if v != theirs[k]}
    tags += ["no-adapt"] if not law.adapt else []
    tags += [law.adaptation if law.adaptation != base_law.adaptation else "law"] \
        if set(law_set) - {"adapt", "adaptation"} or "adaptation" in law_set else []
    tags += list(extra)
    package = data_path.package_data_dir().resolve()
    files = (Path(p.aircraft.directory).resolve(),
             maneuvers.resolve(case.maneuver, p.aircraft.directory).resolve())
    aircraft = Path(case.aircraft).name
    # an onboarded aircraft's own maneuvers carry its name already (A4-fig3-FC2)
    named = aircraft == "f16" or p.maneuver.name.startswith(f"{aircraft}-")
    name = [*prefix, *([] if named else [aircraft]), p.maneuver.name, *([case.plant] if plant else []), p.fc]
    if not tags and all(f.is_relative_to(package) for f in files):
        return "-".join(name)
    # the maneuver as flown (an edited file is another flight), the aircraft by its folder
    key = repr({**_fields_exact(c), "law": law_set, "extra": list(extra), "files": [str(f) for f in files],
                "maneuver": _fields_exact(p.maneuver)})
    return "-".join(name + tags + [hashlib.sha256(key.encode()).hexdigest()[:8]])


def _fields_exact(obj) -> dict:
    """A dataclass's fields by name, arrays as lists (numpy's repr rounds them)."""
    return {f.name: _listed(getattr(obj, f.name)) for f in fields(obj)}


def _listed(value):
    return value.tolist() if isinstance(value, np.ndarray) else value


def conditions(case: Case, turbulence_height_ft: float | None = None) -> str:
    """The disturbances ``case`` flies in, as a heading says them (empty in calm air, no sensor model):
    ``light turbulence (seed 5) at 2000 ft above the ground, gust 30 ft/s at 1 s, sensor noise 0.1
    deg/s, 0.05 deg (seed 0), 10 ms delay`` (the turbulence's height where given, as its summary's
    ``turbulence_height_ft``; the noise's standard deviations on the rates p, q, r and on alpha,
    beta, phi, theta, one number where a group's are equal)."""
    c = case
    height = "" if turbulence_height_ft is None else f" at {turbulence_height_ft:g} ft above the ground" + (
        " (JSBSim's floor, 10 ft)" if turbulence_height_ft < 10.0 else "")
    parts = [f"{c.turbulence} turbulence (seed {c.turbulence_seed}){height}"] if c.turbulence else []
    parts += [f"wind {', '.join(f'{v:g}' for v in c.wind_ned_fps)} ft/s NED"] if any(c.wind_ned_fps) else []
    parts += [f"gust {c.gust_fps:g} ft/s at {c.gust_start_s:g} s"] if c.gust_fps else []
    if _noisy(c):
        sigma = np.broadcast_to(np.asarray(c.sensor_noise_deg, float), (7,))
        size = ", ".join(f"{', '.join(f'{v:g}' for v in (group[:1] if np.all(group == group[0]) else group))} {unit}"
                         for group, unit in ((sigma[:3], "deg/s"), (sigma[3:], "deg")))
        parts.append(f"sensor noise {size} (seed {c.sensor_seed})")
    parts += [f"{c.sensor_delay_s * 1000:g} ms delay"] if c.sensor_delay_s else []
    return ", ".join(parts)


def _noisy(case: Case) -> bool:
    """Whether the case's sensors add noise (a noise of zeros adds none)."""
    return case.sensor_noise_deg is not None and bool(np.any(np.asarray(case.sensor_noise_deg, float)))
