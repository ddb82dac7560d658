"""One schema per file kind: what a maneuver, a parameter set, an aircraft file and a run directory
may hold, checked at the door (pydantic, strict: no type is coerced but an integer to a float;
unknown keys are refused).

Every reader calls :func:`validate`, which turns the first problem into one :class:`InputError`
line naming the file, the key and what was expected. :func:`format_reference` writes the format
reference (``docs/file-formats.md``) from these same models, so the two cannot drift apart.
"""

from __future__ import annotations

import difflib
import math
import types
import typing
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model, field_validator, model_validator

from .errors import InputError
from .names import FC_NUMBERS, INERTIA_NAMES, PLANT_ONLY_NAMES, W1_NAMES, WP_NAMES, WQ_NAMES, WR_NAMES, WU_NAMES

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Three = Annotated[list[Positive], Field(min_length=3, max_length=3)]
# faster than this, a command generator is no schedule the aircraft can follow, and at 1 kHz its
# integration is no longer accurate: the flight would end in a misleading "B is singular"
MAX_POLE_RAD_S = 100.0
OUTPUT_SET_NAMES = ("phi-alpha-beta", "phi-theta-beta")


class Table(BaseModel):
    """A TOML table: strict types, unknown keys refused."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)
    noun: typing.ClassVar[str] = "key"     # what a key is called in messages

    def values(self) -> dict:
        """The keys the file names, as plain values (for tables whose keys are all optional)."""
        return self.model_dump(exclude_unset=True, exclude_none=True)


# ---- maneuver -------------------------------------------------------------------------------

class Segment(Table):
    """From ``start_s`` on, the command generator is driven to ``target_deg``."""

    start_s: Finite = Field(0.0, ge=0, description="start, s from the maneuver's start")
    target_deg: list[Union[Finite, Literal["trim"]]] = Field(
        description='three targets, deg (or "trim": the output at the trim point)', min_length=3, max_length=3)

    @field_validator("target_deg", mode="before")
    @classmethod
    def _targets(cls, v):
        if isinstance(v, list):
            for t in v:
                if t != "trim" and (isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t)):
                    raise ValueError(f'a target is a finite number of degrees or "trim", got {t!r}')
        return v


class Reference(Table):
    """Published figures shown beside a run's (the paper's, for its maneuvers)."""

    source: str = Field("", description="where the figures come from")
    e_max_deg: Three | None = Field(None, description="largest tracking error of each output, deg")
    u_max_deg: Three | None = Field(None, description="largest deflection from trim (da, dr, de), deg")
    p_max_deg_s: Positive | None = Field(None, description="largest roll rate, deg/s")
    u_bound_deg: Positive | None = Field(None, description="a bound on every deflection, deg")


class ManeuverFile(Table):
    """A maneuver: target schedules ``ystar(t)`` for the command generator (``maneuvers/<name>.toml``)."""

    name: str | None = Field(None, description="name (default: the file's stem)")
    description: str = Field("", description="one line for people")
    outputs: str = Field(description="output set: " + " or ".join(OUTPUT_SET_NAMES))
    duration_s: Positive = Field(description="duration, s")
    fc: str | None = Field(None, description="the flight condition it is meant for (default FC1)")
    command_poles: list[Annotated[list[Finite], Field(min_length=2, max_length=2)]] | None = Field(
        None, description="the command generator's 3 poles as [real, imag] pairs, 1/s (default the paper's "
                          f"-1.5, -1.5 +- 1.06j); stable, in conjugate pairs, within {MAX_POLE_RAD_S:g} 1/s of 0",
        min_length=3, max_length=3)
    segment: list[Segment] = Field(description="the schedule: the first starts at 0 s, starts increase", min_length=1)
    reference: Reference = Field(default_factory=Reference, description="published figures")

    @field_validator("outputs")
    @classmethod
    def _outputs(cls, v):
        if v not in OUTPUT_SET_NAMES:
            raise ValueError(f"unknown output set {v!r} (known: {', '.join(OUTPUT_SET_NAMES)})")
        return v

    @field_validator("duration_s", mode="before")
    @classmethod
    def _duration(cls, v):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ValueError(f"duration must be a positive finite number of seconds, got {v!r}")
        return float(v)

    @field_validator("command_poles")
    @classmethod
    def _poles(cls, v):
        if v is not None and max(math.hypot(re, im) for re, im in v) > MAX_POLE_RAD_S:
            raise ValueError(f"command poles must be within {MAX_POLE_RAD_S:g} rad/s of the origin, got {v}")
        return v

    @model_validator(mode="after")
    def _schedule(self):
        starts = [s.start_s for s in self.segment]
        if starts[0] != 0.0:
            raise ValueError("the first segment must start at 0 s")
        if any(b <= a for a, b in zip(starts, starts[1:])):
            raise ValueError("segment start times must increase")
        if starts[-1] >= self.duration_s:
            raise ValueError(f"segment {len(starts)} starts at {starts[-1]:g} s, not before the end "
                             f"({self.duration_s:g} s)")
        return self


# ---- parameter set --------------------------------------------------------------------------

class ParameterTable(Table):
    noun: typing.ClassVar[str] = "parameter"


def _parameters(name: str, names: tuple, doc: str, required: bool = True):
    fields = {n: (Finite, ... if required else None) for n in names}
    return create_model(name, __base__=ParameterTable, __doc__=doc, **fields)


W1Table = _parameters("W1Table", W1_NAMES, "w1: z_alpha (1/s), y_beta (1/s)")
WpTable = _parameters("WpTable", WP_NAMES, "wp: the rolling-moment parameters (1/s, 1/s^2 per rad)")
WqTable = _parameters("WqTable", WQ_NAMES, "wq: the pitching-moment parameters")
WrTable = _parameters("WrTable", WR_NAMES, "wr: the yawing-moment parameters")
WuTable = _parameters("WuTable", WU_NAMES, "wu: the control effectiveness, 1/s^2 per rad")
PlantOnlyTable = _parameters("PlantOnlyTable", PLANT_ONLY_NAMES, "control forces the design neglects, 1/s per rad")
InertiaTable = _parameters("InertiaTable", INERTIA_NAMES, "inertia ratios (Iz-Iy)/Ix, (Iz-Ix)/Iy, (Iy-Ix)/Iz")


class FlightConditionTable(Table):
    """The flight condition a set was identified at."""

    name: str = Field("", description="its name (FC1, ...)")
    mach: Finite = Field(description="Mach number")
    altitude_ft: Finite = Field(description="altitude, ft")
    V_fps: Positive = Field(description="true airspeed, ft/s")
    alpha0_deg: Finite = Field(description="trim angle of attack, deg")
    theta0_deg: Finite = Field(description="trim pitch angle, deg")
    g0_fps2: Positive = Field(32.174, description="gravity, ft/s^2")


assert set(FlightConditionTable.model_fields) - {"name"} == set(FC_NUMBERS)


class TrimTable(ParameterTable):
    """The deflections at trim: the model's u is measured from them."""

    da0_deg: Finite = 0.0
    dr0_deg: Finite = 0.0
    de0_deg: Finite = 0.0
    throttle: Finite | None = None


class ParameterFile(Table):
    """An Eq. 28 parameter set at one flight condition (``<aircraft>/<FC>.toml``); units 1/s, 1/s^2, per rad."""

    flight_condition: FlightConditionTable
    inertia: InertiaTable
    w1: W1Table
    wp: WpTable
    wq: WqTable
    wr: WrTable
    wu: WuTable
    plant_only: PlantOnlyTable
    trim: TrimTable = Field(default_factory=TrimTable)
    identification: dict[str, Any] = Field(default_factory=dict, description="the fit's quality, as identify wrote it")


# ---- law ------------------------------------------------------------------------------------

# a loop gain past this is no loop a sampled law closes: the flight would end in a misleading
# "B is singular" once the numbers overflow (the law refuses it too, from options)
MAX_LOOP_GAIN = 1e4
LoopGain = Annotated[float, Field(gt=0, le=MAX_LOOP_GAIN, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]


def _per(item, n: int):
    """One value, or one a channel (``n``)."""
    return Union[item, Annotated[list[item], Field(min_length=n, max_length=n)]]


EstimatesTable = create_model(
    "EstimatesTable", __base__=ParameterTable, __doc__="initial estimates by parameter name (1/s, 1/s^2, per rad)",
    **{n: (Finite | None, None) for n in W1_NAMES + WP_NAMES + WQ_NAMES + WR_NAMES + WU_NAMES})


class LawFile(Table):
    """The law's gains and initial estimates: a ``--law`` file, a campaign's ``[run.law]``, an aircraft's
    ``[command_filtered_law]``. Every key is optional: what is not named keeps its default."""

    c11: _per(LoopGain, 3) | None = Field(None, description="output loop gain on s, one or (phi, alpha or theta, beta)"
                                                             " (the paper's 12.726)")
    c22: _per(LoopGain, 3) | None = Field(None, description="rate loop gain on omega_t, one or (p, q, r) (5)")
    c11_large: _per(LoopGain, 3) | None = Field(None, description="output loop gain beyond s_knee_deg (c11)")
    s_knee_deg: _per(NonNegative, 3) | None = Field(None, description="where the output loop's gain falls from "
                                                                      "c11 to c11_large, deg (0: linear)")
    s_knee_noise_sigmas: NonNegative | None = Field(None, description="least squares: each knee narrowed by this "
                                                    "many standard deviations of its output's measured noise "
                                                    "(the rule's 1; 0: off)")
    ls_observer_k_min: Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)] | None = Field(
        None, description="least squares: the state estimator's least gain on a sample's innovation (the rule's "
                          "0.2; 0: no estimator, the controller reads the sensors)")
    K0: _per(LoopGain, 3) | None = Field(None, description="integral gain diagonal (81)")
    L1: _per(Positive, 2) | None = Field(None, description="w1 adaptation: the update divides by it (10)")
    L2: _per(Positive, 14) | None = Field(None, description="w2 adaptation (10)")
    L3: _per(Positive, 7) | None = Field(None, description="wu adaptation (10)")
    singular_tol: Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)] | None = Field(
        None, description="smallest Hadamard ratio of B and Dh accepted (0.1)")
    dh_singular_tol: Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)] | None = Field(
        None, description="Dh's own smallest Hadamard ratio (singular_tol; least squares with Remark 1's set: "
                          "half the set's own least ratio)")
    sigma: NonNegative | None = Field(None, description="sigma-modification leak, 1/s (0)")
    initial_wu_fraction: Positive | None = Field(None, description="wuh(0) as a fraction of the FC1 wu")
    initial_estimates: EstimatesTable | None = Field(None, description="single initial estimates by name")
    filter_wn: Positive | None = Field(None, description="constraint-aware law: command filter bandwidth, rad/s")
    filter_zeta: Positive | None = Field(None, description="constraint-aware law: command filter damping")
    actuator_wn: Positive | None = Field(None, description="constraint-aware law: actuator model bandwidth, rad/s")
    omega_max: _per(Positive, 3) | None = Field(None, description="constraint-aware law: body rate limits, rad/s")
    omegadot_max: _per(Positive, 3) | None = Field(None, description="constraint-aware law: rate limits, rad/s^2")
    allocation_weights: Annotated[list[Positive], Field(min_length=3, max_length=3)] | None = Field(
        None, description="constraint-aware law: roll, pitch, yaw weights of the allocation")
    adaptation: Literal["lyapunov", "ls"] | None = Field(None, description="the paper's update, or least squares")
    ls_filter: Positive | None = Field(None, description="least squares: regressor filter 1/(s + a), rad/s")
    ls_highpass: NonNegative | None = Field(None, description="least squares: high-pass s/(s + b), rad/s")
    ls_kappa: _per(Positive, 3) | None = Field(None, description="least squares: normalisation, s (one, or one "
                                                                 "an axis: roll, pitch, yaw)")
    ls_forgetting: NonNegative | None = Field(None, description="least squares: forgetting, 1/s")
    ls_p0: Positive | None = Field(None, description="least squares: initial covariance")
    ls_alpha_p0: Positive | None = Field(None, description="least squares: the initial covariance of "
                                                           "l_alpha_delta_a and n_alpha_delta_a (none: ls_p0)")
    ls_beta_p0: Positive | None = Field(None, description="least squares: the initial covariance of l_beta, "
                                                          "l_delta_r and n_beta (none: ls_p0)")
    ls_yaw_control_p0: Positive | None = Field(None, description="least squares: the initial covariance of "
                                                                 "n_delta_a and n_delta_r (none: ls_p0)")
    ls_pmax: Positive | None = Field(None, description="least squares: covariance ceiling")
    excitation_deg: _per(NonNegative, 3) | None = Field(None, description="least squares: identification input, deg")
    excitation_s: Positive | None = Field(None, description="least squares: identification input's window, s")
    excitation_hz: Annotated[list[Positive], Field(min_length=3, max_length=3)] | None = Field(None, description="least squares: identification input's "
                                                                      "frequencies (aileron, rudder, elevator), Hz")
    identification_input: bool | None = Field(None, description="least squares: the rule's identification input "
                                                                "(law.identification_input; on by default at 99 Hz and above; true flies it from 50 Hz)")
    predict_s: NonNegative | None = Field(None, description="least squares: state predictor horizon, s "
                                                            "(the sensor's delay by default)")
    ls_residual_wn: NonNegative | None = Field(None, description="least squares: the residual estimator's own "
                                                                 "bandwidth, rad/s (0: the identifier's filter)")
    ls_output_residual: _per(Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)], 2) | None = Field(
        None, description="least squares: share of alpha's and beta's equation residual the virtual control cancels")
    ls_output_residual_max_deg_s: _per(Annotated[float, Field(gt=0)], 2) | None = Field(
        None, description="least squares: the bound of the output residual cancelled, deg/s (alpha, beta)")
    ls_output_residual_wn: Positive | None = Field(None, description="least squares: the output residual "
                                                                     "estimator's bandwidth, rad/s")
    ls_hedge_wn: _per(NonNegative, 3) | None = Field(None, description="least squares: the hedge's decay rate "
                                                                       "(phi, alpha|theta, beta), rad/s (0: off)")
    ls_hedge_rate: _per(bool, 3) | None = Field(None, description="least squares: the hedge counts the surfaces' "
                                                                  "rate limits beside their travel (one value, or "
                                                                  "one a surface: aileron, rudder, elevator; the "
                                                                  "rule's: the aileron's)")
    ls_damping_bound: bool | None = Field(None, description="least squares: the roll damping l_p held at or "
                                                            "below zero (false by default)")
    ls_keep_damping: bool | None = Field(None, description="least squares: the sideslip loop gives back on s the "
                                                           "damping (y_beta's) that cancelling its estimate "
                                                           "takes (the rule's true)")
    ls_latency_s: NonNegative | None = Field(None, description="least squares: the sensors' latency the identifier "
                                                               "aligns its regression with, s (the sensor's delay "
                                                               "by default)")
    ls_w1: bool | None = Field(None, description="least squares: z_alpha from the identifier instead of Eq. 21 "
                                                 "(true by default)")
    ls_w1_p0: Positive | None = Field(None, description="least squares: z_alpha's identifier's initial covariance "
                                                        "(none: ls_p0)")
    ls_w1_kappa: Positive | None = Field(None, description="least squares: z_alpha's identifier's normalisation "
                                                           "(none: the pitch axis's ls_kappa)")
    ls_w1_highpass: NonNegative | None = Field(None, description="least squares: z_alpha's identifier's high-pass, "
                                                                 "rad/s (none: ls_highpass)")
    z_alpha_range: Annotated[list[float], Field(min_length=2, max_length=2)] | None = Field(
        None, description="least squares: the bounds z_alpha's estimate is held within (ls_w1)")
    ls_residual: Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)] | None = Field(
        None, description="least squares: share of the identifier's residual the rate loop cancels (1)")
    design_noise_deg: NonNegative | None = Field(None, description="least squares: design the gains for this "
                                                                   "angle noise, deg")


class BoundsTable(Table):
    """A campaign's pass bounds (``[bounds]``, and a grid's ``[grid.bounds]`` over them)."""

    e_max_paper_factor: Positive | None = Field(None, description="e_max <= factor x the maneuver's published e_m")
    e_max_deg: _per(Positive, 3) | None = Field(None, description="e_max <= this, deg: one, or one an output")
    final_error_deg: Positive | None = Field(None, description="every final error <= this, deg")
    diverged: bool | None = Field(None, description="true: a divergence does not fail the case (default false)")
    saturation_max: Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)] | None = Field(
        None, description="largest share of steps a surface may sit at a limit")


# ---- campaign -------------------------------------------------------------------------------

NonNegativeInt = Annotated[int, Field(ge=0)]
Triple = Annotated[list[Finite], Field(min_length=3, max_length=3)]
# a campaign's settings: what each is, as a value of [run] and as the items of a [[grid]] axis
SETTING_TYPES = {
    "plant": (Literal["jsbsim", "surrogate"], "the plant"),
    "aircraft": (str, "aircraft name"),
    "fc": (str, "flight condition (default: the maneuver's)"),
    "maneuver": (str, "maneuver name or file"),
    "rate_hz": (Positive, "the law's loop rate, Hz (1000)"),
    "initial_wu_fraction": (Positive, "initial control-effectiveness estimates, fraction of the FC1 set's"),
    "turbulence": (Literal["light", "moderate", "severe"], "JSBSim turbulence (MIL-F-8785C)"),
    "turbulence_seed": (NonNegativeInt, "JSBSim turbulence seed"),
    "projection": (bool, "Remark 1's projection (true)"),
    "command_filter": (bool, "the constraint-aware law (false)"),
    "oracle": (bool, "start every estimate at the truth: the surrogate's, on JSBSim the identified set at the case's condition (false)"),
    "fdm_rate_hz": (Positive, "JSBSim's rate, Hz (1000, or the next multiple of rate_hz above it)"),
    "gust_fps": (NonNegative, "JSBSim 1-cosine gust magnitude, ft/s (0: none)"),
    "adaptation": (Literal["lyapunov", "ls"], "the estimates' update (on JSBSim ls, the least-squares law; on the surrogate lyapunov, the paper's)"),
    "wind_ned_fps": (Triple, "JSBSim steady wind, north, east, down, ft/s"),
    "sensor_noise_deg": (Union[NonNegative, Annotated[list[NonNegative], Field(min_length=1, max_length=1)],
                               Annotated[list[NonNegative], Field(min_length=7, max_length=7)]],
                         "sensor noise std: one, or p, q, r (deg/s), alpha, beta, phi, theta (deg)"),
    "sensor_delay_s": (NonNegative, "sensor delay, s"),
    "duration_s": (Positive, "override the maneuvers' durations, s"),
    "autothrottle": (bool, "JSBSim autothrottle (true)"),
    "sampled": (bool, "the law sampled on the surrogate (false: continuous)"),
    "surface_limits": (bool, "the surrogate with the aircraft's surface position and rate limits, the law sampled"),
    "sensor_seed": (NonNegativeInt, "sensor noise seed"),
    "gust_direction_ned": (Triple, "the gust's direction (normalised; lateral 0, 1, 0 by default)"),
    "gust_start_s": (NonNegative, "the gust's start, s (1)"),
    "gust_durations_s": (Annotated[list[NonNegative], Field(min_length=3, max_length=3)],
                         "the gust's rise, steady and fall times, s (0.5, 0, 0.5)"),
}
GRID_AXES = ("plant", "aircraft", "fc", "maneuver", "rate_hz", "initial_wu_fraction", "turbulence",
             "turbulence_seed", "projection", "command_filter", "fdm_rate_hz", "gust_fps", "adaptation",
             "wind_ned_fps", "sensor_noise_deg", "sensor_delay_s", "sensor_seed", "oracle")
RUN_SETTINGS = ("duration_s", "autothrottle", "sampled", "wind_ned_fps", "projection", "command_filter",
                "surface_limits", "sensor_noise_deg", "sensor_delay_s", "sensor_seed", "fdm_rate_hz", "gust_fps",
                "gust_direction_ned", "gust_start_s", "gust_durations_s")

RunTable = create_model(
    "RunTable", __base__=Table, __doc__="``[run]``: options of every case (those of `jsbadapt fly`).",
    timeseries=(bool, Field(False, description="also keep each case's timeseries.csv")),
    record_hz=(Positive, Field(100.0, description="the timeseries' (and the ACMI files') rate, Hz")),
    acmi=(bool, Field(False, description="also write each JSBSim case's Tacview recording, flight.acmi, "
                                          "beside its summary")),
    law=(LawFile | None, Field(None, description="gains, as in a --law file")),
    **{n: (SETTING_TYPES[n][0] | None, Field(None, description=SETTING_TYPES[n][1])) for n in RUN_SETTINGS})

GridTable = create_model(
    "GridTable", __base__=Table,
    __doc__="``[[grid]]``: the product of its axes, each a non-empty list of values; several grids add up.",
    bounds=(BoundsTable | None, Field(None, description="bounds of this grid's cases, over the campaign's")),
    **{n: (Annotated[list[SETTING_TYPES[n][0]], Field(min_length=1)] | None,
           Field(... if n == "maneuver" else None, description=SETTING_TYPES[n][1])) for n in GRID_AXES})


class MonteCarloTable(Table):
    """``[monte_carlo]``: draws of every grid case, each from the seed and the case's own settings."""

    draws: Annotated[int, Field(ge=1)] = Field(1, description="draws of every grid case")
    seed: NonNegativeInt = Field(0, description="the draws' seed")
    params_rel: Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)] = Field(
        0.0, description="surrogate truth: each of w1, w2, wu x U(1 - r, 1 + r)")
    estimates_rel: Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)] = Field(
        0.0, description="initial estimates x U(1 - r, 1 + r)")
    fc_rel: Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)] = Field(
        0.0, description="flight condition: Mach (JSBSim) or V (surrogate) x U(1 - r, 1 + r)")


class CampaignFile(Table):
    """A campaign (``jsbadapt batch FILE``): grids of cases and Monte Carlo draws, their bounds."""

    name: str | None = Field(None, description="name (default: the file's stem)")
    description: str = ""
    run: RunTable = Field(default_factory=RunTable)
    bounds: BoundsTable = Field(default_factory=BoundsTable, description="pass bounds of every case")
    grid: list[GridTable] = Field(min_length=1, description="at least one grid")
    monte_carlo: MonteCarloTable | None = None


# ---- aircraft -------------------------------------------------------------------------------

SURFACE_AXES = ("roll", "yaw", "pitch")     # the law's u = (da, dr, de): the surfaces' order in the file
Pair = Annotated[list[Finite], Field(min_length=2, max_length=2)]
RateLimit = Union[Positive, Annotated[list[Positive], Field(min_length=2, max_length=2)]]


class SurfaceTable(Table):
    """One control channel of the pass-through FCS, in the law's order u = (da, dr, de): the roll,
    yaw and pitch control. An actuator with position and rate limits; the aerodynamics reads its
    position through one output (``output``) or several with gains (``outputs``: two ailerons, a
    differential tail). Its position is in rad (``limit_deg`` or ``limits_deg``) or normalised
    (``limits_norm``, for models whose aerodynamics reads ``*-pos-norm``): the law's u, its control
    derivatives and its rate limits are in those units."""

    name: str = Field(description="the channel's name (letters, digits, - and _): aileron, rudder, elevator, ...")
    output: str | None = Field(None, description="the property the aerodynamics reads (gain 1)")
    outputs: list[tuple[str, Finite]] | None = Field(
        None, description='several: ["property", gain] pairs, each property = gain x the position')
    limit_deg: Positive | None = Field(None, description="position limit, +- deg from zero (a rad surface)")
    limits_deg: Pair | None = Field(None, description="position limits [lower, upper], deg (a rad surface)")
    limits_norm: Pair | None = Field(None, description="position limits [lower, upper] of a normalised surface")
    rate_limit_deg_s: RateLimit | None = Field(
        None, description="rate limit of a rad surface, deg/s: one, or [decreasing, increasing]")
    rate_limit_norm_s: RateLimit | None = Field(
        None, description="rate limit of a normalised surface, 1/s: one, or [decreasing, increasing]")
    trim_inputs: list[tuple[str, Finite]] = Field(
        default_factory=list, description="stock normalised commands JSBSim's trim moves, with their scale to "
                                          "the surface's units")
    sign: str = Field("", description="what a positive deflection does (for people)")

    @field_validator("trim_inputs", "outputs", mode="before")
    @classmethod
    def _pairs(cls, v):
        if v is None:
            return v
        if not isinstance(v, list) or not all(isinstance(p, list) and len(p) == 2 and isinstance(p[0], str)
                                              and not isinstance(p[1], bool) and isinstance(p[1], (int, float))
                                              for p in v):
            raise ValueError('a list of ["property", number] pairs')
        return [tuple(p) for p in v]

    @model_validator(mode="after")
    def _one_of_each(self):
        if not self.name.replace("-", "").replace("_", "").isalnum():
            raise ValueError(f"surface name {self.name!r}: letters, digits, - and _ only")
        if (self.output is None) == (self.outputs is None):
            raise ValueError(f"surface {self.name!r}: give output or outputs, one of them")
        if self.outputs is not None and not self.outputs:
            raise ValueError(f"surface {self.name!r}: outputs is empty")
        limits = [k for k in ("limit_deg", "limits_deg", "limits_norm") if getattr(self, k) is not None]
        if len(limits) != 1:
            raise ValueError(f"surface {self.name!r}: give one of limit_deg, limits_deg, limits_norm")
        rate = "rate_limit_norm_s" if limits[0] == "limits_norm" else "rate_limit_deg_s"
        other = "rate_limit_deg_s" if rate == "rate_limit_norm_s" else "rate_limit_norm_s"
        if getattr(self, rate) is None or getattr(self, other) is not None:
            raise ValueError(f"surface {self.name!r}: {limits[0]} takes {rate} (and not {other})")
        pair = self.limits_deg or self.limits_norm
        if pair is not None and not pair[0] < 0 < pair[1]:
            raise ValueError(f"surface {self.name!r}: limits [lower, upper] with lower < 0 < upper, got {pair}")
        return self


class DerivedProperty(Table):
    """A property the aerodynamics reads, a gain times another."""

    source: str = Field(description="the property copied")
    gain: Finite = Field(1.0, description="its factor")


class IdentificationEnvelope(Table):
    """Where identification samples states, deg and deg/s: alpha from trim, the others about zero (the
    surfaces over their whole range)."""

    alpha_deg: Pair = Field([-5.0, 15.0], description="angle of attack from trim, [low, high]")
    beta_deg: Positive = Field(6.0, description="sideslip, +-")
    p_deg_s: Positive = Field(250.0, description="roll rate, +-")
    q_deg_s: Positive = Field(40.0, description="pitch rate, +-")
    r_deg_s: Positive = Field(50.0, description="yaw rate, +-")
    phi_deg: Positive = Field(180.0, description="bank, +-")
    theta_deg: Pair = Field([-45.0, 60.0], description="pitch attitude, [low, high]")

    @field_validator("alpha_deg", "theta_deg")
    @classmethod
    def _ordered(cls, v):
        if not v[0] < v[1]:
            raise ValueError(f"[low, high] with low < high, got {v}")
        return v


class AircraftFlightCondition(Table):
    """Where to trim in level flight."""

    mach: Positive
    altitude_ft: Finite
    terrain_elevation_ft: Finite = Field(0.0, description="the terrain below the condition's air (lower it to fly sea-level air clear of the runway: flown as the air raised over terrain at sea level, so that the turbulence is that of the height above the ground)")
    turbulence_height_ft: NonNegative | None = Field(
        None, description="the height above the ground whose turbulence the aircraft meets (default its own; JSBSim's floor is 10 ft): a low-level turbulence without the ground near")


class ControlSigns(Table):
    """Remark 1: the known signs of the control effectiveness, and the envelope the projection holds them over.
    Each surface's own derivative (l_delta_a, m_delta_e, n_delta_r) is required; a cross derivative
    (l_delta_r, n_delta_a) may be left out where its sign is not known: the projection then bounds it
    by the ceiling only."""

    l_delta_a: Literal[-1, 1]
    l_delta_r: Literal[-1, 1] | None = None
    m_delta_e: Literal[-1, 1]
    n_delta_a: Literal[-1, 1] | None = None
    n_delta_r: Literal[-1, 1]
    alpha_envelope_deg: Annotated[list[Finite], Field(min_length=2, max_length=2)] = [-6.0, 20.0]
    margin: Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)] = 0.05
    ceiling: Annotated[float, Field(gt=1, allow_inf_nan=False)] = 5.0

    @field_validator("alpha_envelope_deg")
    @classmethod
    def _envelope(cls, v):
        if not v[0] < v[1]:
            raise ValueError(f"[low, high] with low < high, got {v}")
        return v


class AircraftFile(Table):
    """An aircraft (``aircraft/<name>/aircraft.toml``, written by ``jsbadapt onboard MODEL`` or by hand): its
    JSBSim model, the FCS channels the pass-through replaces by one actuator a surface, its three
    surfaces, its flight conditions and, beside it, an identified parameter set ``<FC>.toml`` for each."""

    name: str | None = Field(None, description="name (default: the folder's)")
    description: str = ""
    jsbsim_model: str = Field(description="the JSBSim model's name")
    jsbsim_model_dir: str | None = Field(None, description="a folder of JSBSim models beside this file "
                                                           "(default: the jsbsim package's)")
    remove_channels: list[str] = Field(default_factory=list, description="FCS channels the pass-through removes")
    surface: list[SurfaceTable] = Field(min_length=3, max_length=3,
                                        description="the roll, yaw and pitch controls, in that order")
    derived_properties: dict[str, Union[str, Finite, DerivedProperty]] = Field(
        default_factory=dict, description="properties the aerodynamics reads: a copy of another (a string), a "
                                          "constant, or a gain times another ({ source, gain })")
    initial_properties: dict[str, Finite] = Field(default_factory=dict, description="set once after loading")
    flight_condition: dict[str, AircraftFlightCondition] = Field(default_factory=dict)
    reference_condition: str | None = Field(None, description="the flight condition whose set starts the estimates "
                                                              "(default: FC1 if there is one, else the first)")
    identification: IdentificationEnvelope = Field(default_factory=IdentificationEnvelope,
                                                   description="where identification samples the aircraft")
    control_signs: ControlSigns | None = None
    command_filtered_law: LawFile = Field(default_factory=LawFile,
                                          description="the constraint-aware law's gains on this aircraft")

    @field_validator("surface")
    @classmethod
    def _names(cls, v):
        if len({s.name for s in v}) != len(v):
            raise ValueError("surface names must differ (the roll, yaw and pitch controls, in that order)")
        return v

    @model_validator(mode="after")
    def _reference(self):
        if self.reference_condition is not None and self.reference_condition not in self.flight_condition:
            raise ValueError(f"reference_condition {self.reference_condition!r} is no [flight_condition]")
        return self


# ---- run directory --------------------------------------------------------------------------

class RunSummary(BaseModel):
    """A run directory's ``summary.json``: the keys the figures and reports read (others are kept)."""

    model_config = ConfigDict(extra="allow", strict=True, frozen=True)
    outputs: Annotated[list[Literal["phi", "alpha", "theta", "beta"]], Field(min_length=3, max_length=3)]
    plant: Literal["jsbsim", "surrogate"]
    aircraft: str
    fc: str
    maneuver: str
    diverged: bool
    diverged_at_s: Finite | None = None
    e_max_deg: Annotated[list[Finite | None], Field(min_length=3, max_length=3)]
    params: str | None = None
    surface_units: Annotated[list[Literal["rad", "norm"]], Field(min_length=3, max_length=3)] | None = Field(
        None, description="each surface's units, aileron, rudder, elevator (the time series' da_deg or da_norm)")
    trim_u_deg: Annotated[list[Finite], Field(min_length=3, max_length=3)] | None = Field(
        None, description="the trim deflections da, dr, de, deg (of a normalised surface: its units times "
                          "180/pi; controls.png draws the commands from them)")
    surface_limit_deg: Annotated[list[Annotated[list[Finite], Field(min_length=2, max_length=2)]],
                                 Field(min_length=3, max_length=3)] | None = Field(
        None, description="each surface's lower and upper position limits, deg (of a normalised surface: its "
                          "units times 180/pi; the time series holds that surface in its units, da_norm)")


# ---- the door -------------------------------------------------------------------------------

def _is_table(t) -> bool:
    return isinstance(t, type) and issubclass(t, BaseModel)


def _inner(annotation):
    """The table a field's annotation holds (through lists, tables of tables and None), and whether it
    is a table of them by name (whose next key is a name, not a field)."""
    origin = typing.get_origin(annotation)
    if origin is dict:
        return _inner(typing.get_args(annotation)[1])[0], True
    if origin is not None:
        for arg in typing.get_args(annotation):
            inner, by_name = _inner(arg)
            if _is_table(inner):
                return inner, by_name
        return None, False
    return annotation, False


def _model_at(model, loc: tuple):
    """The table (model class) that holds the key at the end of ``loc``, or None."""
    by_name = False
    for key in loc:
        if isinstance(key, int):
            continue
        if by_name:
            by_name = False
            continue
        if not _is_table(model) or key not in model.model_fields:
            return None
        model, by_name = _inner(model.model_fields[key].annotation)
    return model if _is_table(model) else None


def _where(loc: tuple) -> str:
    parts = []
    for key in loc:
        if isinstance(key, int):
            parts[-1:] = [f"{parts[-1] if parts else ''}[{key + 1}]"]
        else:       # a key of a table of tables may be anything: quoted unless a plain name
            parts.append(key if key.replace("_", "").replace("-", "").replace("/", "").isalnum() else repr(key))
    return ".".join(parts)


def _union_branch(key) -> bool:
    """Whether a location's part names the branch of a union pydantic tried, not a key."""
    return isinstance(key, str) and (key in ("str", "int", "float", "bool", "list")
                                     or key.startswith(("constrained-", "function-", "list[", "literal[", "dict[")))


def _message(model, err: dict) -> str:
    loc = tuple(k for k in err["loc"] if not _union_branch(k))
    kind, got = err["type"], err.get("input")
    here = _where(loc)
    owner = _model_at(model, loc[:-1]) if loc else model
    noun = getattr(owner, "noun", "key")
    if kind == "extra_forbidden":
        table = f" in [{_where(loc[:-1])}]" if loc[:-1] else ""
        names = list(owner.model_fields) if owner is not None else []
        lower = {n.lower(): n for n in names}        # K0 for k0: case is no clue to a misspelling
        near = [lower[m] for m in difflib.get_close_matches(str(loc[-1]).lower(), list(lower), n=1)]
        known = f" ({f'did you mean {near[0]!r}? ' if near else ''}known: {', '.join(names)})" if names else ""
        return f"unknown {noun} {loc[-1]!r}{table}{known}"
    if kind == "missing":
        table = f" in [{_where(loc[:-1])}]" if loc[:-1] else ""
        return f"missing {noun} {loc[-1]!r}{table}"
    if kind == "value_error":
        text = err["msg"].removeprefix("Value error, ")
        return f"{here}: {text}" if here else text
    if kind == "finite_number":
        return f"{here} must be finite, got {got!r}"
    if kind == "float_type":
        return f"{here} must be a number, got {got!r}"
    if kind in ("int_type", "int_from_float"):
        return f"{here} must be an integer, got {got!r}"
    if kind in ("bool_type", "bool_parsing"):
        return f"{here} must be true or false, got {got!r}"
    if kind == "string_type":
        return f"{here} must be a string, got {got!r}"
    if kind in ("model_type", "dict_type", "model_attributes_type"):
        return f"[{here}] must be a table, got {got!r}"
    if kind in ("list_type", "tuple_type"):
        return f"{here} must be a list, got {got!r}"
    if kind == "too_short":
        return f"{here} needs at least {err['ctx']['min_length']} values, got {got!r}"
    if kind == "too_long":
        return f"{here} takes at most {err['ctx']['max_length']} values, got {got!r}"
    return f"{here}: {err['msg'].lower()}, got {got!r}"


def validate(model, data, where: str):
    """``data`` (a parsed file) as an instance of ``model``; the first problem an :class:`InputError`."""
    if not isinstance(data, dict):
        raise InputError(f"{where}: expected a table, got {type(data).__name__}")
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        # a misspelt key is both unknown and missing: the unknown one says what went wrong
        first = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
        loc = tuple(k for k in first["loc"] if not _union_branch(k))
        branches = [e for e in errors if tuple(k for k in e["loc"] if not _union_branch(k)) == loc]
        owner = _model_at(model, loc[:-1]) if loc else None
        if len(branches) > 1 and owner is not None and loc[-1] in owner.model_fields:
            # a value of none of a union's kinds: say the kinds, not the first branch's complaint
            field = owner.model_fields[loc[-1]]
            raise InputError(f"{where}: {_where(loc)} must be {_type_name(field.annotation, field.metadata)}, "
                             f"got {first.get('input')!r}") from None
        raise InputError(f"{where}: {_message(model, first)}") from None


# ---- the format reference ---------------------------------------------------------------------

FILE_KINDS = (("Maneuver", ManeuverFile), ("Parameter set", ParameterFile), ("Law", LawFile), ("Campaign", CampaignFile),
              ("Aircraft", AircraftFile),
              ("Run directory summary", RunSummary))


def _type_name(annotation, metadata=()) -> str:
    """A type as a reader says it: "positive number", "list of 3 number", "table of string or number"."""
    bounds = {type(m).__name__: m for m in metadata}
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin is Annotated:
        return _type_name(args[0], tuple(metadata) + tuple(getattr(args[1], "metadata", ()) or args[1:]))
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in args)
    if origin in (Union, types.UnionType):
        return " or ".join(_type_name(a) for a in args if a is not type(None))
    if origin in (list, tuple):
        n = bounds.get("MinLen")
        count = f"{n.min_length} " if n is not None and bounds.get("MaxLen") and \
            bounds["MaxLen"].max_length == n.min_length else ""
        items = [_type_name(a) for a in args if a is not Ellipsis]
        return f"list of {count}" + ", ".join(f"({t})" if " or " in t else t for t in items)
    if origin is dict:
        return f"table of {_type_name(args[1])}"
    if _is_table(annotation):
        return f"`{annotation.__name__}`"
    if annotation is float:
        kind = "positive number" if "Gt" in bounds else "number"
        return f"{kind} up to {bounds['Le'].le:g}" if "Le" in bounds else kind
    return {str: "string", bool: "boolean", int: "integer", Any: "anything"}.get(annotation, str(annotation))


def _tables(model, seen: list) -> None:
    """``model`` and every table nested in it, depth first, each once."""
    if model in seen:
        return
    seen.append(model)
    for field in model.model_fields.values():
        for sub in _nested(field.annotation):
            _tables(sub, seen)


def _nested(annotation) -> list:
    if _is_table(annotation):
        return [annotation]
    return [m for a in typing.get_args(annotation) for m in _nested(a)]


def format_reference() -> str:
    """The file formats as Markdown, one section a file kind, one table a TOML table."""
    out = ["# File formats", "",
           "Made by `python scripts/file_formats.py` from `jsbadapt/schemas.py`: the schemas every command reads "
           "its files through. Unknown keys are refused; numbers must be finite; an integer is taken where a "
           "number is asked, nothing else is converted.", ""]
    for title, root in FILE_KINDS:
        out += [f"## {title}", "", (root.__doc__ or "").strip(), ""]
        models: list = []
        _tables(root, models)
        for model in models:
            if model is not root:
                out += [f"### `{model.__name__}`", "", (model.__doc__ or "").strip(), ""]
            out += ["| key | type | default | meaning |", "| --- | --- | --- | --- |"]
            for name, field in model.model_fields.items():
                default = "required" if field.is_required() else (
                    "(empty)" if field.default_factory is not None else
                    "none" if field.default is None else repr(field.default))
                kind = _type_name(field.annotation, field.metadata)
                out.append(f"| `{name}` | {kind} | {default} | {field.description or ''} |")
            out.append("")
    return "\n".join(out)
