"""The adaptive backstepping law of Singh and Steinberg (Eq. 13-25), relative degree one.

One pure function, :func:`law`, serves both plants and both output sets:

    (x, xi, command) -> (u, xi_dot, diagnostics)

``x`` is the plant state (7,); ``xi = (xs, w1h, w2h, wuh)`` the law's own state (26,): the
integral of the tracking error and the parameter estimates; ``command`` is the command
generator's ``(yc, ycdot, ycddot)``, shape (3, 3), rad. The equations are those of
``controller.md``; the comments name them.

The docstrings' measurements on JSBSim at sea level (FC2) in turbulence were made in the
turbulence of the ground (JSBSim's at 10 ft), which FC2 met before the plant raised its air
(:func:`jsbadapt.passthrough.air_raised`); a condition's ``turbulence_height_ft = 0`` flies it still.
At its height above the ground, 2000 ft, the turbulence is slower and its rolling moment a
quarter (``scripts/turbulence_bound.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numba
import numpy as np
from numba import njit

from . import model
from .errors import InputError
from .model import _mtv, _mv
from .schemas import MAX_LOOP_GAIN
from .outputs import (PHI_ALPHA_BETA, B_t, OutputSet, Phi0_t, Phi_of, Phi_w_t, PhiT_t, jac_B_t, jac_Phi0_t,
                      jac_Phi_t, y_t)
from .params import WU_NAMES, Known

F8 = np.float64


def _field(layout: np.dtype, name: str) -> int:
    """Where field ``name`` of a float64 ``layout`` starts, in elements (the kernels index flat arrays)."""
    return layout.fields[name][1] // 8


# The law's state xi, one flat vector (an ODE state, integrated as a whole), laid out by record
# dtypes: the kernels take offsets from them, a Python caller may view xi through them
# (``xi.view(XI_LS)[0]["P_roll"]``). The paper's law: the integral of the tracking error and the
# estimates (w1h, w2h, wuh: Eq. 21-25).
XI = np.dtype([("xs", F8, 3), ("w1h", F8, 2), ("w2h", F8, 14), ("wuh", F8, 7)])
XS, W1H, W2H, WUH = (slice(_field(XI, n), _field(XI, n) + XI.fields[n][0].itemsize // 8)
                     for n in ("xs", "w1h", "w2h", "wuh"))
XI_SIZE = XI.itemsize // 8
# The command-filtered law's own states after them: omega_c, its rate, chi1 and chi2 (the
# compensating signals), u_c (the deflections, within their limits) and chi1u, chi1's part that
# the deflections' limits made (the integrator's anti-windup).
XI_CFB = np.dtype(XI.descr + [("omega_c", F8, 3), ("omega_c_dot", F8, 3), ("chi1", F8, 3), ("chi2", F8, 3),
                              ("u_c", F8, 3), ("chi1u", F8, 3)])
XI_CFB_SIZE = XI_CFB.itemsize // 8
CF_WC, CF_WCD, CF_CHI1, CF_CHI2, CF_UC, CF_CHI1U = (_field(XI_CFB, n) for n in
                                                    ("omega_c", "omega_c_dot", "chi1", "chi2", "u_c", "chi1u"))
# The least-squares identifier's own states after the paper's: per axis (roll, pitch, yaw) the
# filtered measurement h (3), the filtered regressors phif (9 + 4 + 8) and the covariances
# (row-major), the actuators' modelled deflections ua (3, rad from trim), the law's clock t (s: the
# identification input's time), the high-pass filter's states of the measurement and regressors,
# the residual estimator's own filters of them (``ls_residual_wn``), and the z_alpha identifier's
# (``ls_w1``): its filtered measurement, regressor, covariance and their high-pass states; the
# output residual estimator's model of dalpha and beta (``ls_output_residual``); the hedge's
# compensating signals chi1 (rad, by output) and chi2 (rad/s, by body rate: ``ls_hedge_wn``); the
# regressor's deflections of the last LS_LATENCY_STEPS law steps, newest first (``ls_latency_s``);
# the last three measured states (tap j of state i at 7 j + i, newest first), the noise
# estimate's clock (s) and each state's noise variance estimated from them (rad^2, (rad/s)^2:
# ``s_knee_noise_sigmas``, ``ls_observer_k_min``); the state estimator's prior, the state it
# expects at the next sample, and its innovations' variance (``ls_observer_k_min``).
LS_SIZES = (9, 4, 8)
LS_LATENCY_STEPS = 101         # predict_s's 0.1 s at a 1 kHz law, and the tap past it to interpolate
XI_LS = np.dtype(XI.descr + [("h", F8, 3), ("phif", F8, 21), ("P_roll", F8, 81), ("P_pitch", F8, 16),
                             ("P_yaw", F8, 64), ("ua", F8, 3), ("t", F8), ("hp_h", F8, 3), ("hp_phif", F8, 21),
                             ("res_h", F8, 3), ("res_phif", F8, 21), ("w1_h", F8), ("w1_phif", F8),
                             ("w1_P", F8), ("w1_hp_h", F8), ("w1_hp_phif", F8), ("ores_h", F8, 2),
                             ("chi1", F8, 3), ("chi2", F8, 3), ("ur_past", F8, 3 * LS_LATENCY_STEPS),
                             ("x_past", F8, 21), ("noise_t", F8), ("noise_var", F8, 7), ("x_prior", F8, 7),
                             ("innovation_var", F8, 7)])
XI_LS_SIZE = XI_LS.itemsize // 8
LS_H, LS_PHI, LS_UA, LS_T, LS_G, LS_GPHI, LS_RH, LS_RPHI = (
    _field(XI_LS, n) for n in ("h", "phif", "ua", "t", "hp_h", "hp_phif", "res_h", "res_phif"))
LS_W1H, LS_W1PHI, LS_W1P, LS_W1G, LS_W1GPHI = (_field(XI_LS, n) for n in ("w1_h", "w1_phif", "w1_P", "w1_hp_h",
                                                                        "w1_hp_phif"))
LS_ORES, LS_CHI1, LS_CHI2, LS_URP, LS_XP, LS_NT, LS_NVAR, LS_XPRIOR, LS_INNOV = (
    _field(XI_LS, n) for n in ("ores_h", "chi1", "chi2", "ur_past", "x_past", "noise_t", "noise_var", "x_prior",
                               "innovation_var"))
LS_P_OFF = tuple(_field(XI_LS, n) for n in ("P_roll", "P_pitch", "P_yaw"))
# (axis, place in the axis's parameters, LS_THETA's order) of the derivatives with a prior of their
# own: l_alpha_delta_a and n_alpha_delta_a (``ls_alpha_p0``; the pitch axis has none); l_beta,
# l_delta_r and n_beta, whose regressors a sideslip's onset and the rudder's answer to it move
# together (``ls_beta_p0``); n_delta_a and n_delta_r, which the first samples of a sideslip's yaw
# moment otherwise take before n_beta can (``ls_yaw_control_p0``)
LS_ALPHA_PLACE = ((0, 7), (2, 6))
LS_BETA_PLACE = ((0, 0), (0, 8), (2, 0))
LS_YAW_CONTROL_PLACE = ((2, 5), (2, 7))
# each prior's option (a LawConfig field and initial_state's keyword) and the places it sets
LS_PRIORS = {"ls_alpha_p0": LS_ALPHA_PLACE, "ls_beta_p0": LS_BETA_PLACE, "ls_yaw_control_p0": LS_YAW_CONTROL_PLACE}
# (axis, place) of the damping derivatives ``ls_damping_bound`` holds at or below zero: l_p (m_q's and
# n_r's signs are as known, but held there they cost more than they gave: modular_gains)
LS_DAMPING_PLACE = ((0, 1),)
# where each axis's parameters sit in xi: roll (wp, l_delta_a, l_alpha_delta_a, l_delta_r), pitch
# (wq, m_delta_e), yaw (wr, n_delta_a, n_alpha_delta_a, n_delta_r): w2h holds wp (6), wq (3), wr (5);
# wuh the roll (3), pitch (1) and yaw (3) effectiveness
LS_THETA = np.concatenate([np.arange(W2H.start, W2H.start + 6), np.arange(WUH.start, WUH.start + 3),
                           np.arange(W2H.start + 6, W2H.start + 9), np.arange(WUH.start + 3, WUH.start + 4),
                           np.arange(W2H.start + 9, W2H.start + 14), np.arange(WUH.start + 4, WUH.start + 7)])

# The compiled law's gains and options (:attr:`LawConfig.gains`, one record): the kernels read them
# by name. ``L`` and ``L_inv`` hold L1, L2, L3 in xi's order of w1h, w2h, wuh (``L[i]`` adapts
# ``xi[W1H.start + i]``); constraint rows are 7 coefficients of wuh then the bound.
MAX_CONSTRAINTS = 24
GAINS = np.dtype([
    ("c11", F8, 3), ("c22", F8, 3), ("K0", F8, 3), ("L", F8, 23), ("L_inv", F8, 23),
    ("adapt", np.bool_), ("singular_tol", F8), ("dh_singular_tol", F8), ("sigma", F8), ("sigma_reference", F8, 23),
    ("n_constraints", np.int64), ("constraints", F8, (MAX_CONSTRAINTS, 8)),
    ("command_filter", np.bool_), ("filter_wn", F8), ("filter_zeta", F8), ("actuator_wn", F8),
    ("omega_max", F8, 3), ("u_lower", F8, 3), ("u_upper", F8, 3), ("u_rate", F8, 3), ("omegadot_max", F8, 3),
    ("allocation_weights", F8, 3),
    ("least_squares", np.bool_), ("ls_filter", F8), ("ls_kappa", F8, 3), ("ls_forgetting", F8), ("ls_pmax", F8),
    ("ls_actuators", np.bool_), ("ls_fdm_steps", F8), ("ls_highpass", F8),
    ("excitation_s", F8), ("excitation_rad", F8, 3), ("excitation_hz", F8, 3), ("predict_s", F8),
    ("ls_residual", F8), ("ls_residual_wn", F8), ("ls_w1", np.bool_), ("w1_kappa", F8), ("w1_highpass", F8),
    ("z_alpha_range", F8, 2),
    ("c11_large", F8, 3), ("s_knee", F8, 3), ("knee_noise_sigmas", F8),
    ("ls_output_residual", F8, 2), ("ls_output_residual_wn", F8), ("output_residual_max", F8, 2),
    ("hedge_wn", F8, 3), ("hedge_rate", F8, 3), ("latency_steps", F8), ("damping_bound", np.bool_),
    ("observer_k_min", F8), ("keep_damping", np.bool_),
], align=True)
# the rule's identification input (identification_input): its frequency (Hz), the least number of
# loop samples a period, the share of each surface's rate limit its amplitude takes, its window (s);
# the identifier's high-pass (rad/s), P0 and normalisation (s) with it
IDENTIFICATION_HZ = 9.0
# the identification input's frequencies, aileron, rudder, elevator: the rule's one frequency (the
# aileron's sine and the rudder's cosine orthogonal, the elevator on its own axis)
EXCITATION_HZ = (IDENTIFICATION_HZ,) * 3
IDENTIFICATION_SAMPLES = 11.0
# the slowest loop the rule serves, at its rate's eleventh where that is below IDENTIFICATION_HZ:
# the rate measured (docs/least-squares-law.md), 4.5 Hz there, above its loops' 7.5 rad/s
IDENTIFICATION_MIN_RATE_HZ = 50.0
IDENTIFICATION_RATE_SHARE = 0.9
# the most the input may move each output (phi, alpha|theta, beta; deg): 15 % of the paper's Fig. 1
# e_m, which the F-16's rate-limited amplitudes stay within (0.0081, 0.0047, 0.0018 deg at FC1)
IDENTIFICATION_RESPONSE_DEG = (0.039, 0.0165, 0.00195)
IDENTIFICATION_S = 3.0
IDENTIFICATION_HIGHPASS = 20.0
IDENTIFICATION_P0 = 1e10
IDENTIFICATION_BETA_P0 = 1e9
IDENTIFICATION_YAW_CONTROL_P0 = 3e9
# the normalisation by axis (roll, pitch, yaw; s): roll slower, whose first samples turbulence tears
IDENTIFICATION_KAPPA = (0.04, 0.02, 0.02)
# the least-squares law's gain rule (modular_gains): rad of surface per rad of output error
GEARING = 8.0
# the sideslip channel's rate loop (rad/s, at most 0.15 x the sample rate) and the knee (deg of s)
# below which its output loop takes the high gain (modular_gains)
SIDESLIP_RATE_LOOP = 15.0
# the sideslip loop's small-error gearing, rad of rudder per rad of sideslip below the knee (about
# c22^2 / b there): the rate loop is at most sqrt(SIDESLIP_GEARING b) (modular_gains)
SIDESLIP_GEARING = 55.0
SIDESLIP_KNEE_DEG = 0.1
# the knee gives up this many of the measured output's noise standard deviations (the rule's
# s_knee_noise_sigmas), the noise variance estimated over this time constant (s; _noise_into)
KNEE_NOISE_SIGMAS = 1.0
NOISE_TAU_S = 0.5
# the state estimator's least gain on a sample's innovation (the rule's ls_observer_k_min; _posterior),
# and the noise it reads as none (deg and deg/s: a tenth of the issue's on the angles; below it the
# third difference is the motion's own, and the gain stays 1)
OBSERVER_K_MIN = 0.2
OBSERVER_NOISE_FLOOR_DEG = 0.005
_OBSERVER_FLOOR_VAR = math.radians(OBSERVER_NOISE_FLOOR_DEG) ** 2
# the residual estimator's bandwidth (rad/s), at most 0.4 x the sample rate (modular_gains)
RESIDUAL_WN = 50.0
# the output residual estimator's bandwidth (rad/s, at most 0.1 x the sample rate) and the bounds
# of the angle of attack's and the sideslip's residuals it cancels (deg/s; modular_gains)
OUTPUT_RESIDUAL_WN = 10.0
OUTPUT_RESIDUAL_MAX_DEG_S = (1.0, 0.2)
# the law's first seconds over which the output residual's cancellation rises from 0 to its share
# (_output_residual)
OUTPUT_RESIDUAL_RAMP_S = 0.5
# the hedge's decay rate, a share of each channel's rate loop (modular_gains)
HEDGE_SHARE = 0.3
# the surfaces whose rate limit the control-power rule's hedge counts (aileron, rudder, elevator):
# the aileron's, where a rate-limited roll loop oscillates (modular_gains)
HEDGE_RATE_SURFACES = (True, False, False)
HEDGE_RAMP_S = 0.5
# the most of the sideslip's rate loop (c22) the damping ls_keep_damping gives back may take: the
# output loop's large-error share of it (modular_gains), several times any identified y_beta
KEEP_DAMPING_SHARE = 0.2
ADAPTATIONS = ("lyapunov", "ls")


def _diag(value, n: int, name: str) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy() if np.ndim(value) == 0 else np.asarray(value, float)
    if arr.shape != (n,):
        raise InputError(f"gain {name} needs 1 or {n} values, got {np.size(value)}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise InputError(f"gain {name} must be positive and finite, got {arr.tolist()}")
    return arr


@dataclass(frozen=True)
class LawConfig:
    """Gains (the paper's Section VI by default) and options of the law.

    ``K0`` (3,), ``L1`` (2,), ``L2`` (14,), ``L3`` (7,) are diagonals; a scalar fills all. ``c11``
    and ``c22`` are the paper's scalars, or one a channel (3,): c11 by output, c22 by body rate (the
    Lyapunov function then falls by s' C11 s + omega_t' C22 omega_t; the command-filtered law takes
    scalars).
    ``adapt=False`` freezes the estimates at their initial values (a dynamic inversion on
    those parameters). ``singular_tol`` is the smallest Hadamard ratio
    ``|det M| / prod(row norms of M)`` (1 for orthogonal rows, 0 for singular) accepted for
    ``B`` and ``Dh`` before the law refuses to invert them: "near singular" is below 0.1 by
    default. Along the paper's maneuvers B stays above 0.38 and Dh, scale-free, near 1; in
    (phi, theta, beta) the ratio of B is about |cos phi| at low pitch, so a bank towards 90 deg
    stops near 84 deg, before the inverse commands huge deflections. ``dh_singular_tol`` is Dh's
    own (none: ``singular_tol``): where Remark 1's set keeps Dh invertible the runner sets it from
    the set's own least ratio (:func:`dh_ratio_floor`), so that the guard refuses no estimate the
    projection admits.

    The paper's Remark 1, selectable: ``constraints`` (m, 8), rows ``a`` (7) and ``b`` of
    ``a . wuh >= b``, keep the control-effectiveness estimates in a convex set by projecting
    their update (see :func:`control_constraints`); ``sigma`` (1/s) leaks every estimate
    towards ``sigma_reference`` (23,), its initial value by default (sigma-modification).

    ``adaptation="ls"`` replaces Eq. 25's updates of w2h and wuh by a least-squares identifier
    (:func:`_ls_into`; its gains ``ls_*``, an identification input ``excitation_deg`` over
    ``excitation_s``, a state predictor ``predict_s``): the modular design (Krstic, Kanellakopoulos
    and Kokotovic 1995, ch. 5-6), the paper's controller unchanged, its estimates from an identifier.
    Its normalisation ``ls_kappa`` (s) is one value or one an axis (roll, pitch, yaw); z_alpha's
    identifier takes the pitch axis's unless given ``ls_w1_kappa``.

    ``command_filter=True`` is the constraint-aware law (command-filtered backstepping, Farrell,
    Polycarpou, Sharma and Dong, IEEE TAC 2009): the virtual control passes a second-order filter
    (``filter_wn``, ``filter_zeta``, magnitudes ``omega_max`` rad/s, rates ``omegadot_max`` rad/s^2)
    whose output rate replaces its
    analytic derivative; the deflections are allocated within what the actuators can reach
    (:func:`allocate`: where the demand cannot be met, the yaw channel first, then pitch, then roll,
    by ``allocation_weights``: a saturated aileron is not answered with rudder) and pass a model of
    the actuators (bandwidth ``actuator_wn``: the loop rate where the runner sets it, else 1 kHz;
    limits ``u_lower``/``u_upper`` rad from trim, ``u_rate`` rad/s; at the loop rate it is exactly
    the rate limiter JSBSim applies each step); the estimates learn from the
    tracking errors less what the filters and limits did (the compensated errors), so saturation
    is not learnt as a parameter error, and the integral of the error leaves out what the
    deflections' limits made (no wind-up). Its Lyapunov function (z1, z2 and the parameter errors)
    never rises on the design model, limits or not.

    ``s_knee_deg`` (1 or 3, deg; 0: the paper's linear loop) makes the output loop's gain on ``s``
    fall from ``c11`` at small errors to ``c11_large`` beyond the knee (:func:`_sigma`): high gain
    where the tracking is fine, bounded demands where a disturbance makes a large error.
    ``s_knee_noise_sigmas`` (least squares; 0: off) narrows each knee by that many standard
    deviations of its output's measurement noise, estimated as the law flies (:func:`_noise_into`):
    an error the size of the noise is not one the high gain can correct, only chase.

    ``ls_observer_k_min`` (least squares; 0: off) puts a state estimator between the sensors and the
    controller (:func:`_posterior`): the state it expects from the last estimate, the design model
    at the current estimates and the modelled deflections, corrected by ``K`` of each sample's
    innovation, ``K = max(ls_observer_k_min, 1 - R / S)`` per state, ``R`` the state's measurement
    noise variance (:func:`_noise_into`) and ``S`` its innovations' (the steady gain of a Kalman
    filter, ``1 - R / S``, read from the flight): 1, the measurement itself, where the sensors are
    clean (a noise read under :data:`OBSERVER_NOISE_FLOOR_DEG` counts as none), less where the
    noise is a large share of what the model does not foresee. The identifier, the noise estimate
    and the residual estimator read the measured state.

    ``ls_output_residual`` (1 or 2 values in [0, 1]: alpha's, beta's equation) cancels that share
    of what the design model misses of ``alpha_dot`` and ``beta_dot`` in the virtual control
    (:func:`_output_residual`, bandwidth ``ls_output_residual_wn`` rad/s, bound
    ``ls_output_residual_max_deg_s``): the side force and the kinematics Eq. 28 leaves out, which
    the output loop otherwise meets only through its gain.

    ``ls_hedge_wn`` (1 or 3 values, rad/s; 0: none) hedges the least-squares law against its
    actuators' limits (:func:`_hedge_into`): the law tracks the error less ``chi1``, the part the
    limits made, which it hands back to the loop at ``ls_hedge_wn``. Where no limit binds, the law
    is the unhedged one. The limits it counts are the surfaces' travel; ``ls_hedge_rate`` (one
    value, or one a surface: aileron, rudder, elevator) adds their rate limits, as the identifier
    models them.

    ``ls_latency_s`` (s; none: 0) is the sensors' latency the identifier knows: it pairs each
    measurement with the deflections that latency earlier (:func:`_ls_into`), at most 0.1 s (as
    ``predict_s``) and ``LS_LATENCY_STEPS - 1`` law steps at the loop rate ``actuator_wn`` (bounded
    once that is set: the runner sets it to the loop rate).

    ``ls_damping_bound`` holds the identifier's roll damping l_p at or below zero
    (:data:`LS_DAMPING_PLACE`): the damping derivatives' sign is as known as the control
    derivatives' (every identified set of the onboarded aircraft has l_p, m_q and n_r negative), and
    the projection is Remark 1's, in the axis's covariance metric (:func:`_project_ls_rate`); an
    estimate a step carried past zero is set back to it (:func:`project_estimates`).

    ``ls_keep_damping`` gives the sideslip's output loop back, on s, the damping that cancelling
    ``y_beta_hat beta`` (Eq. 13's Phi w1h) takes: its gain on s grows by ``max(0, -y_beta_hat)``, at
    most :data:`KEEP_DAMPING_SHARE` of the sideslip's c22, and omega_d's derivative carries that
    gain's rate. The loop then damps the sideslip as much whatever
    y_beta_hat knows: from the paper's start (y_beta_hat 0) the airframe's own damping is left in
    place, from the identified set it was cancelled. ``V`` falls by ``|y_beta_hat| s_beta^2`` more.
    """

    c11: float | np.ndarray = 12.726
    c22: float | np.ndarray = 5.0
    K0: np.ndarray = field(default=81.0)
    L1: np.ndarray = field(default=10.0)
    L2: np.ndarray = field(default=10.0)
    L3: np.ndarray = field(default=10.0)
    adapt: bool = True
    singular_tol: float = 0.1
    dh_singular_tol: float | None = None
    sigma: float = 0.0
    constraints: np.ndarray | None = None
    sigma_reference: np.ndarray | None = None
    command_filter: bool = False
    filter_wn: float = 300.0
    filter_zeta: float = 0.9
    actuator_wn: float | None = None
    omega_max: np.ndarray = field(default=5.0)
    omegadot_max: np.ndarray = field(default=50.0)
    allocation_weights: np.ndarray = field(default=(1.0, 1e3, 1e6))
    u_lower: np.ndarray = field(default=-np.inf)
    u_upper: np.ndarray = field(default=np.inf)
    u_rate: np.ndarray = field(default=np.inf)
    adaptation: str = "lyapunov"
    ls_filter: float = 10.0
    ls_kappa: float | tuple = 0.02
    ls_forgetting: float = 0.0
    ls_p0: float = 1e8
    ls_alpha_p0: float | None = None
    ls_beta_p0: float | None = None
    ls_yaw_control_p0: float | None = None
    ls_pmax: float = 1.1e9
    ls_actuators: bool = False
    ls_fdm_steps: float = 1.0
    excitation_deg: np.ndarray = field(default=0.0)
    excitation_s: float = 2.0
    excitation_hz: tuple = EXCITATION_HZ
    predict_s: float = 0.0
    ls_residual: float = 0.0
    ls_highpass: float = 1.0
    ls_residual_wn: float = 0.0
    ls_w1: bool = False
    ls_w1_p0: float | None = None
    ls_w1_kappa: float | None = None
    ls_w1_highpass: float | None = None
    z_alpha_range: tuple = (-np.inf, np.inf)
    c11_large: float | np.ndarray | None = None
    s_knee_deg: float | np.ndarray = 0.0
    s_knee_noise_sigmas: float = 0.0
    ls_observer_k_min: float = 0.0
    ls_output_residual: float | np.ndarray = 0.0
    ls_output_residual_wn: float = OUTPUT_RESIDUAL_WN
    ls_output_residual_max_deg_s: float | np.ndarray = math.inf
    ls_hedge_wn: float | np.ndarray = 0.0
    ls_hedge_rate: bool | tuple = False
    ls_latency_s: float | None = None
    ls_damping_bound: bool = False
    ls_keep_damping: bool = False

    def __post_init__(self) -> None:
        for name, n in (("K0", 3), ("L1", 2), ("L2", 14), ("L3", 7)):
            object.__setattr__(self, name, _diag(getattr(self, name), n, name))
        for name in ("c11", "c22"):        # a scalar, or one a channel: (phi, alpha|theta, beta), (p, q, r)
            v = getattr(self, name)
            if np.ndim(v) == 0:
                if not np.isfinite(v) or v <= 0:
                    raise InputError(f"gain {name} must be positive and finite, got {v}")
                object.__setattr__(self, name, float(v))
            else:
                object.__setattr__(self, name, _diag(v, 3, name))
        for name in ("c11", "c22", "K0"):
            if np.any(np.asarray(getattr(self, name)) > MAX_LOOP_GAIN):
                raise InputError(f"gain {name} must be at most {MAX_LOOP_GAIN:g} (a loop past that closes at no "
                                 f"sample rate), got {np.asarray(getattr(self, name)).tolist()}")
        c1, c2 = (np.broadcast_to(np.asarray(getattr(self, n), float), (3,)).copy() for n in ("c11", "c22"))
        if self.command_filter and (np.ptp(c1) > 0 or np.ptp(c2) > 0):
            raise InputError("the command-filtered law takes one c11 and one c22 for all channels")
        if not 0 <= self.singular_tol < 1:
            raise InputError(f"singular_tol must be in [0, 1), got {self.singular_tol}")
        if self.dh_singular_tol is not None and not 0 <= self.dh_singular_tol < 1:
            raise InputError(f"dh_singular_tol must be in [0, 1), got {self.dh_singular_tol}")
        if not (math.isfinite(self.sigma) and self.sigma >= 0):
            raise InputError(f"sigma must be a non-negative number, got {self.sigma}")
        rows = np.zeros((MAX_CONSTRAINTS, 8))
        m = 0
        if self.constraints is not None:
            c = np.atleast_2d(np.asarray(self.constraints, float))
            if c.shape[1] != 8 or len(c) > MAX_CONSTRAINTS or not np.all(np.isfinite(c)):
                raise InputError(f"constraints: at most {MAX_CONSTRAINTS} finite rows of 7 coefficients and a bound")
            # the least-squares identifier's projection (_project_ls_rate) works in one axis's covariance
            for j, row in enumerate(c if self.adaptation == "ls" else ()):
                if len({WU_AXIS[i] for i in range(7) if row[i] != 0.0}) > 1:
                    names = ", ".join(WU_NAMES[i] for i in range(7) if row[i] != 0.0)
                    raise InputError(f"constraints: row {j} ({names}) spans several axes; the least-squares "
                                     "identifier's projection takes rows of one axis's control derivatives")
            m = len(c)
            rows[:m] = c
        ref = np.zeros(23) if self.sigma_reference is None else np.asarray(self.sigma_reference, float)
        cf = [np.broadcast_to(np.asarray(getattr(self, n), float), (3,)).copy()
              for n in ("omega_max", "u_lower", "u_upper", "u_rate", "omegadot_max", "allocation_weights")]
        if np.any(cf[0] <= 0) or np.any(cf[1] >= 0) or np.any(cf[2] <= 0) or np.any(cf[3] <= 0) or np.any(cf[4] <= 0) \
                or not np.all(np.isfinite(cf[5]) & (cf[5] > 0)):
            raise InputError("command filter: omega_max, omegadot_max, u_rate and allocation_weights positive, "
                             "u_lower < 0 < u_upper")
        if self.adaptation not in ADAPTATIONS:
            raise InputError(f"adaptation must be one of {', '.join(ADAPTATIONS)}, got {self.adaptation!r}")
        if self.adaptation == "ls" and self.command_filter:
            raise InputError("the least-squares adaptation flies the law without the command filter")
        kappa = np.asarray(self.ls_kappa)
        if kappa.dtype.kind not in "iuf" or kappa.ndim > 1 or kappa.size not in (1, 3):
            raise InputError(f"ls_kappa: one value, or one an axis (roll, pitch, yaw), got {self.ls_kappa!r}")
        kappa = np.broadcast_to(kappa.astype(float).ravel(), (3,)).copy()
        ls = (self.ls_filter, *kappa, self.ls_forgetting, self.ls_p0, self.ls_pmax, self.ls_highpass)
        if not all(math.isfinite(v) for v in ls) or min(ls) < 0 or self.ls_filter <= 0 or self.ls_p0 <= 0 \
                or self.ls_pmax <= self.ls_p0:
            raise InputError("least squares: ls_filter, ls_p0 > 0, ls_kappa, ls_forgetting >= 0, ls_pmax > ls_p0")
        for name in LS_PRIORS:
            p0 = getattr(self, name)
            if p0 is not None and not (math.isfinite(p0) and 0 < p0 < self.ls_pmax):
                raise InputError(f"{name} must be a positive covariance below ls_pmax, got {p0!r}")
        if not (self.ls_fdm_steps >= 1 and float(self.ls_fdm_steps).is_integer()):
            raise InputError(f"ls_fdm_steps must be a whole number of FDM steps a law step, at least 1, "
                             f"got {self.ls_fdm_steps!r}")
        exc = np.broadcast_to(np.asarray(self.excitation_deg, float), (3,)).copy()
        exc_hz = np.asarray(self.excitation_hz, float)
        if not (np.all(np.isfinite(exc)) and np.all(exc >= 0) and math.isfinite(self.excitation_s)
                and self.excitation_s > 0 and exc_hz.shape == (3,) and np.all(np.isfinite(exc_hz))
                and np.all(exc_hz > 0)):
            raise InputError("identification input: excitation_deg 1 or 3 amplitudes >= 0, excitation_s > 0, "
                             "excitation_hz 3 frequencies > 0")
        tau = self.predict_s
        if not (math.isfinite(tau) and 0.0 <= tau <= 0.1):
            raise InputError(f"predict_s must be between 0 and 0.1 s, got {tau!r}")
        if tau > 0 and self.adaptation != "ls":
            raise InputError("the state predictor (predict_s) serves the least-squares law, whose actuator model it uses")
        if not (math.isfinite(self.ls_residual) and 0.0 <= self.ls_residual <= 1.0):
            raise InputError(f"ls_residual must be between 0 and 1, got {self.ls_residual!r}")
        if not (math.isfinite(self.ls_residual_wn) and self.ls_residual_wn >= 0):
            raise InputError(f"ls_residual_wn must be a non-negative number of rad/s, got {self.ls_residual_wn!r}")
        za_lo, za_hi = (float(v) for v in self.z_alpha_range)
        if not za_lo < za_hi:       # (false for a NaN bound too)
            raise InputError(f"z_alpha_range: a lower and a higher bound, got {self.z_alpha_range!r}")
        w1_own = [getattr(self, n) for n in ("ls_w1_p0", "ls_w1_kappa", "ls_w1_highpass")]
        if not all(v is None or (math.isfinite(v) and v >= 0) for v in w1_own) or w1_own[0] == 0 or w1_own[1] == 0:
            raise InputError("z_alpha's identifier: ls_w1_p0, ls_w1_kappa > 0, ls_w1_highpass >= 0 (none: the "
                             "moments' identifier's)")
        if self.ls_w1 and self.adaptation != "ls":
            raise InputError("ls_w1 (w1 from the identifier) serves the least-squares adaptation")
        if self.ls_residual > 0 and self.adaptation != "ls":
            raise InputError("the residual compensation (ls_residual) uses the least-squares identifier's filters")
        if np.any(exc > 0) and self.adaptation != "ls":
            raise InputError("the identification input (excitation_deg) serves the least-squares adaptation")
        large = c1 if self.c11_large is None else np.broadcast_to(np.asarray(self.c11_large, float), (3,)).copy()
        knee = np.broadcast_to(np.asarray(self.s_knee_deg, float), (3,)).copy()
        if not (np.all(np.isfinite(large)) and np.all(large > 0) and np.all(large <= c1)
                and np.all(np.isfinite(knee)) and np.all(knee >= 0)):
            raise InputError("the output loop's large-error gain: 0 < c11_large <= c11, s_knee_deg >= 0 (1 or 3 "
                             "values each)")
        if not (math.isfinite(self.s_knee_noise_sigmas) and self.s_knee_noise_sigmas >= 0):
            raise InputError(f"s_knee_noise_sigmas must be a non-negative number, got {self.s_knee_noise_sigmas!r}")
        if self.s_knee_noise_sigmas > 0 and self.adaptation != "ls":
            raise InputError("the knee's noise estimate (s_knee_noise_sigmas) is the least-squares law's")
        if not (math.isfinite(self.ls_observer_k_min) and 0.0 <= self.ls_observer_k_min <= 1.0):
            raise InputError(f"ls_observer_k_min must be between 0 (no state estimator) and 1, got "
                             f"{self.ls_observer_k_min!r}")
        if self.ls_observer_k_min > 0 and self.adaptation != "ls":
            raise InputError("the state estimator (ls_observer_k_min) serves the least-squares law, whose model it runs")
        ores = np.broadcast_to(np.asarray(self.ls_output_residual, float), (2,)).copy()
        if not (np.all(np.isfinite(ores)) and np.all((ores >= 0) & (ores <= 1))
                and math.isfinite(self.ls_output_residual_wn) and self.ls_output_residual_wn > 0):
            raise InputError("the output residual: ls_output_residual 1 or 2 shares in [0, 1] (alpha, beta), "
                             "ls_output_residual_wn > 0 rad/s")
        ocap = np.broadcast_to(np.asarray(self.ls_output_residual_max_deg_s, float), (2,)).copy()
        if not np.all(ocap > 0):      # (false for a NaN too)
            raise InputError("the output residual's bound ls_output_residual_max_deg_s: 1 or 2 values > 0 deg/s")
        if np.any(ores > 0) and self.adaptation != "ls":
            raise InputError("the output residual (ls_output_residual) serves the least-squares law")
        hedge = np.broadcast_to(np.asarray(self.ls_hedge_wn, float), (3,)).copy()
        if not (np.all(np.isfinite(hedge)) and np.all(hedge >= 0)):
            raise InputError("the hedge's bandwidth ls_hedge_wn: 1 or 3 values >= 0 rad/s (0: no hedge)")
        if np.any(hedge > 0) and self.adaptation != "ls":
            raise InputError("the hedge (ls_hedge_wn) serves the least-squares law, whose actuator model it uses")
        rate_hedged = np.asarray(self.ls_hedge_rate)
        if rate_hedged.dtype != bool or rate_hedged.size not in (1, 3):
            raise InputError(f"ls_hedge_rate: true or false, or one a surface (aileron, rudder, elevator), "
                             f"got {self.ls_hedge_rate!r}")
        if not isinstance(self.ls_damping_bound, (bool, np.bool_)):
            raise InputError(f"ls_damping_bound must be true or false, got {self.ls_damping_bound!r}")
        if self.ls_damping_bound and self.adaptation != "ls":
            raise InputError("the damping bound (ls_damping_bound) serves the least-squares identifier")
        if not isinstance(self.ls_keep_damping, (bool, np.bool_)):
            raise InputError(f"ls_keep_damping must be true or false, got {self.ls_keep_damping!r}")
        if self.ls_keep_damping and self.adaptation != "ls":
            raise InputError("ls_keep_damping serves the least-squares law (the paper's law stays the paper's)")
        if np.any(knee > 0) and self.command_filter:
            raise InputError("the command-filtered law takes the linear output loop (no s_knee_deg)")
        wa = 1000.0 if self.actuator_wn is None else self.actuator_wn
        if not (self.filter_wn > 0 and 0 < self.filter_zeta and wa > 0):
            raise InputError("command filter: filter_wn, filter_zeta and actuator_wn must be positive")
        latency = self.ls_latency_s or 0.0
        lat = latency * wa
        top = LS_LATENCY_STEPS - 1
        if not (math.isfinite(lat) and 0.0 <= latency <= 0.1 and (self.actuator_wn is None or lat <= top)):
            steps = "" if self.actuator_wn is None else f" and at most {top} law steps ({top / wa:g} s at {wa:g} Hz)"
            raise InputError(f"ls_latency_s must be between 0 and 0.1 s{steps}, got {self.ls_latency_s!r}")
        if lat > 0 and self.adaptation != "ls":
            raise InputError("the identifier's latency (ls_latency_s) serves the least-squares law")
        gains = np.zeros(1, GAINS)          # one record: numba reads a record array's fields by name
        L = np.concatenate([self.L1, self.L2, self.L3])
        for name, value in (("c11", c1), ("c22", c2), ("K0", self.K0), ("L", L), ("L_inv", 1.0 / L),
                            ("adapt", self.adapt), ("singular_tol", self.singular_tol),
                            ("dh_singular_tol", self.guard(2)), ("sigma", self.sigma),
                            ("sigma_reference", ref), ("n_constraints", m), ("constraints", rows),
                            ("command_filter", self.command_filter), ("filter_wn", self.filter_wn),
                            ("filter_zeta", self.filter_zeta), ("actuator_wn", wa),
                            ("least_squares", self.adaptation == "ls"), ("ls_filter", self.ls_filter),
                            ("ls_kappa", kappa), ("ls_forgetting", self.ls_forgetting),
                            ("ls_pmax", self.ls_pmax), ("ls_actuators", self.ls_actuators),
                            ("ls_fdm_steps", self.ls_fdm_steps),
                            ("ls_highpass", self.ls_highpass), ("excitation_s", self.excitation_s),
                            ("excitation_rad", np.radians(exc)), ("excitation_hz", exc_hz), ("predict_s", tau),
                            ("ls_residual", self.ls_residual), ("ls_residual_wn", self.ls_residual_wn),
                            ("ls_w1", self.ls_w1),
                            ("w1_kappa", kappa[1] if self.ls_w1_kappa is None else self.ls_w1_kappa),
                            ("w1_highpass", self.ls_highpass if self.ls_w1_highpass is None else self.ls_w1_highpass),
                            ("z_alpha_range", (za_lo, za_hi)), ("c11_large", large),
                            ("s_knee", np.radians(knee)), ("knee_noise_sigmas", self.s_knee_noise_sigmas),
                            ("ls_output_residual", ores),
                            ("ls_output_residual_wn", self.ls_output_residual_wn),
                            ("output_residual_max", np.radians(ocap)), ("hedge_wn", hedge),
                            ("hedge_rate", np.broadcast_to(rate_hedged.ravel(), (3,)).astype(float)),
                            ("latency_steps", lat), ("damping_bound", self.ls_damping_bound),
                            ("observer_k_min", self.ls_observer_k_min), ("keep_damping", self.ls_keep_damping),
                            *zip(("omega_max", "u_lower", "u_upper", "u_rate", "omegadot_max", "allocation_weights"), cf)):
            gains[name] = value
        if numba.config.DISABLE_JIT:     # plain numpy: a record's fields by attribute need a recarray
            gains = gains.view(np.recarray)
        object.__setattr__(self, "gains", gains)

    def guard(self, status: int) -> float:
        """The least Hadamard ratio accepted of B (``status`` 1) or Dh (2)."""
        return self.dh_singular_tol if status == 2 and self.dh_singular_tol is not None else self.singular_tol

    @property
    def xi_size(self) -> int:
        """The length of the law's state under these options."""
        return XI_CFB_SIZE if self.command_filter else XI_LS_SIZE if self.adaptation == "ls" else XI_SIZE



class SingularityError(ArithmeticError):
    """B or Dh is too close to singular to invert; ``which`` names it, ``ratio`` is its measure."""

    def __init__(self, which: str, ratio: float, tol: float) -> None:
        super().__init__(f"{which} is singular (Hadamard ratio {ratio:.3g} < {tol:g})")
        self.which, self.ratio = which, ratio


class LawOutput(NamedTuple):
    u: np.ndarray        # (3,) rad: da, dr, de
    xi_dot: np.ndarray   # (26,)
    e: np.ndarray        # (3,) rad: y - yc
    s: np.ndarray        # (3,)
    omega_d: np.ndarray  # (3,) rad/s
    omega_t: np.ndarray  # (3,) rad/s: omega - omega_d
    psi0d: np.ndarray    # (3,)   omega_d_dot = psi0d - psi1d w1 (Eq. 17)
    psi1d: np.ndarray    # (3, 2)


def initial_state(wu_reference: np.ndarray, wu_fraction: float = 0.1, command_filter: bool = False,
                  ls_p0: float | None = None, ls_w1_p0: float | None = None,
                  **priors: float | None) -> np.ndarray:
    """``xi(0)``: xs = 0, w1h = 0, w2h = 0, wuh = ``wu_fraction`` x the reference wu (the paper's);
    with the command filter, its states at rest after them; with ``ls_p0`` the least-squares
    identifier's: filters at rest (the aircraft starts trimmed), covariances ``ls_p0 I`` (z_alpha's
    ``ls_w1_p0`` where given, l_alpha_delta_a's and n_alpha_delta_a's ``ls_alpha_p0``, l_beta's,
    l_delta_r's and n_beta's ``ls_beta_p0``, n_delta_a's and n_delta_r's ``ls_yaw_control_p0``:
    ``priors`` by the names of :data:`LS_PRIORS`, none for ``ls_p0``)."""
    unknown = set(priors) - set(LS_PRIORS)
    if unknown:
        raise TypeError(f"initial_state() got an unexpected keyword argument {sorted(unknown)[0]!r}")
    xi = np.zeros(XI_CFB_SIZE if command_filter else XI_SIZE if ls_p0 is None else XI_LS_SIZE)
    xi[WUH] = wu_fraction * np.asarray(wu_reference, float)
    if ls_p0 is not None:
        for n, o in zip(LS_SIZES, LS_P_OFF):
            xi[o:o + n * n] = (ls_p0 * np.eye(n)).ravel()
        for name, places in LS_PRIORS.items():
            p0 = priors.get(name)
            for a, j in places if p0 is not None else ():
                xi[LS_P_OFF[a] + j * LS_SIZES[a] + j] = p0
        xi[LS_W1P] = ls_p0 if ls_w1_p0 is None else ls_w1_p0
    return xi


# law_into's row of output: u (rad), e (rad), s, omega_d, omega_t (rad/s), psi0d, psi1d (3 x 2,
# row-major), then xi_dot (as long as xi)
OUT = np.dtype([("u", F8, 3), ("e", F8, 3), ("s", F8, 3), ("omega_d", F8, 3), ("omega_t", F8, 3),
                ("psi0d", F8, 3), ("psi1d", F8, 6)])
OUT_U, OUT_E, OUT_S, OUT_OD, OUT_OT, OUT_P0D, OUT_P1D = (_field(OUT, n) for n in OUT.names)
OUT_XID = OUT.itemsize // 8


@njit(cache=True, error_model="numpy")
def _mv3(M, v):
    return (M[0] * v[0] + M[1] * v[1] + M[2] * v[2], M[3] * v[0] + M[4] * v[1] + M[5] * v[2],
            M[6] * v[0] + M[7] * v[1] + M[8] * v[2])


@njit(cache=True, error_model="numpy")
def _mtv3(M, v):
    return (M[0] * v[0] + M[3] * v[1] + M[6] * v[2], M[1] * v[0] + M[4] * v[1] + M[7] * v[2],
            M[2] * v[0] + M[5] * v[1] + M[8] * v[2])


@njit(cache=True, error_model="numpy")
def _det9(M):
    return (M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6])
            + M[2] * (M[3] * M[7] - M[4] * M[6]))


@njit(cache=True, error_model="numpy")
def _ratio2_9(M):
    """The square of the Hadamard ratio of a row-major 3 x 3 tuple (no square roots in the loop)."""
    denom = ((M[0] ** 2 + M[1] ** 2 + M[2] ** 2) * (M[3] ** 2 + M[4] ** 2 + M[5] ** 2)
             * (M[6] ** 2 + M[7] ** 2 + M[8] ** 2))
    return _det9(M) ** 2 / denom if denom > 0 else 0.0


@njit(cache=True, error_model="numpy")
def _inv9(M):
    d = 1.0 / _det9(M)
    return ((M[4] * M[8] - M[5] * M[7]) * d, (M[2] * M[7] - M[1] * M[8]) * d, (M[1] * M[5] - M[2] * M[4]) * d,
            (M[5] * M[6] - M[3] * M[8]) * d, (M[0] * M[8] - M[2] * M[6]) * d, (M[2] * M[3] - M[0] * M[5]) * d,
            (M[3] * M[7] - M[4] * M[6]) * d, (M[1] * M[6] - M[0] * M[7]) * d, (M[0] * M[4] - M[1] * M[3]) * d)


@njit(cache=True, error_model="numpy")
def _t9(M):
    """A 3 x 3 array as the row-major tuple the tuple helpers take."""
    return M[0, 0], M[0, 1], M[0, 2], M[1, 0], M[1, 1], M[1, 2], M[2, 0], M[2, 1], M[2, 2]


@njit(cache=True, error_model="numpy")
def hadamard_ratio(M):
    """``|det M| / prod(row norms)`` of a 3 x 3 array: 0 singular, 1 orthogonal rows."""
    return math.sqrt(_ratio2_9(_t9(M)))


@njit(cache=True, error_model="numpy")
def _inv3(M):
    """Inverse of a 3 x 3 array by its cofactors (the caller has checked it is well conditioned)."""
    return np.array(_inv9(_t9(M))).reshape(3, 3)


@njit(cache=True, error_model="numpy")
def _cfb_into(x, xi, e, s, B, omega_d, output_set, known, g, rows, row):
    """The command-filtered rest of the law (its own function: it allocates, the paper's law does not)."""
    status, ratio, u, xi_dot, _, z1, omega_d0, z2, _, _ = _command_filtered(
        x, xi, np.array(e), np.array(s), np.array(B).reshape(3, 3), Phi_of(output_set, x, known), np.array(omega_d),
        known, g)
    for i in range(3):
        rows[row, OUT_U + i], rows[row, OUT_S + i] = u[i], z1[i]
        rows[row, OUT_OD + i], rows[row, OUT_OT + i] = omega_d0[i], z2[i]
    for i in range(len(xi)):
        rows[row, OUT_XID + i] = xi_dot[i]
    return status, ratio


@njit(cache=True, error_model="numpy")
def law_into(x, xi, command, output_set, known, gains, rows, row, trig):
    """The law, compiled and allocation-free: writes row ``row`` of ``rows`` (layout :data:`OUT`:
    u, e, s, omega_d, omega_t, psi0d, psi1d, then xi_dot) and returns ``(status, ratio)``; ``trig``
    is :func:`jsbadapt.model.trig_t` of ``x`` (the plant's derivative shares it). It takes no slice
    of an array (a view costs two atomic reference counts in numba).

    ``status`` 0 ok (``ratio`` 1), 1 B singular, 2 Dh singular (``ratio`` is then its Hadamard
    ratio). Compiled with fast-math flags, it does not test for non-finite values: its callers do
    (:func:`law_kernel` and the loop kernels). Arguments as :func:`law`: ``command`` (3, 3) the
    command generator's (yc, ycdot, ycddot), ``output_set`` the output set's id, ``known`` the
    :class:`~jsbadapt.params.Known`, ``gains`` :attr:`LawConfig.gains`. The comments name the
    paper's equations.
    """
    g = gains[0]
    c1, c2, K0 = g.c11, g.c22, g.K0             # by channel
    adapt, tol, sigma, Li = g.adapt, g.singular_tol, g.sigma, g.L_inv
    n = len(xi)
    xm, trig_m = x, trig        # the measured state: the identifier's
    observing = g.least_squares and g.observer_k_min > 0.0
    if observing:               # the controller acts on the state estimator's posterior
        x = _posterior(xm, xi, g)
        trig = model.trig_t(x, known)
    xo, trig_o = x, trig
    predicting = g.least_squares and g.predict_s > 0.0
    if predicting:              # the controller acts on the state its command will meet
        x = _predicted(x, xi, known, g, trig)
        trig = model.trig_t(x, known)
    y = y_t(output_set, x)
    e = (y[0] - command[0, 0], y[1] - command[0, 1], y[2] - command[0, 2])
    hedged = g.least_squares and g.ls_actuators and (g.hedge_wn[0] > 0.0 or g.hedge_wn[1] > 0.0
                                                     or g.hedge_wn[2] > 0.0)
    kh = g.hedge_wn
    chi1 = (xi[LS_CHI1], xi[LS_CHI1 + 1], xi[LS_CHI1 + 2]) if hedged else (0.0, 0.0, 0.0)
    ec = (e[0] - chi1[0], e[1] - chi1[1], e[2] - chi1[2])      # the error less what the limits made
    s = (ec[0] + K0[0] * xi[0], ec[1] + K0[1] * xi[1], ec[2] + K0[2] * xi[2])
    k1 = (_output_loop(0, s[0], xi, g, 5), _output_loop(1, s[1], xi, g, 3 if output_set == PHI_ALPHA_BETA else 6),
          _output_loop(2, s[2], xi, g, 4))
    w1h = (xi[3], xi[4])
    # the sideslip's own damping, y_beta's, which Phi w1h cancels, given back on s where the
    # estimate says it damps: the loop damps as much whatever the estimate knows (ls_keep_damping);
    # at most KEEP_DAMPING_SHARE of the rate loop, Eq. 21's y_beta_hat having no range of its own
    gb_max = KEEP_DAMPING_SHARE * c2[2]
    gb = min(max(0.0, -w1h[1]), gb_max) if g.least_squares and g.keep_damping else 0.0
    k1 = (k1[0], k1[1], (k1[2][0] + gb * s[2], k1[2][1] + gb))
    c1d = (k1[0][1], k1[1][1], k1[2][1])        # the output loop's gain on s: its slope at s
    for i in range(3):
        rows[row, OUT_E + i] = e[i]
        rows[row, OUT_S + i] = s[i]
    B = B_t(output_set, x, known, trig)
    ratio2 = _ratio2_9(B)
    if not ratio2 >= tol * tol:
        return 1, math.sqrt(ratio2)
    Binv = _inv9(B)
    Pw = Phi_w_t(output_set, x, w1h, known)
    P0 = Phi0_t(output_set, x, known, trig)
    pab = output_set == PHI_ALPHA_BETA                  # y = (phi, alpha|theta, beta) selects x1 columns
    out_res = g.least_squares and adapt and (g.ls_output_residual[0] > 0.0 or g.ls_output_residual[1] > 0.0)
    dya, dyb = _output_residual(xm, xi, known, g) if out_res else (0.0, 0.0)     # rad/s: dalpha's, beta's
    a = (-k1[0][0] - Pw[0] - (P0[0] - command[1, 0] + K0[0] * ec[0]) - kh[0] * chi1[0],
         -k1[1][0] - Pw[1] - (P0[1] - command[1, 1] + K0[1] * ec[1]) - (dya if pab else 0.0) - kh[1] * chi1[1],
         -k1[2][0] - Pw[2] - (P0[2] - command[1, 2] + K0[2] * ec[2]) - dyb - kh[2] * chi1[2])
    od = _mv3(Binv, a)                                                              # Eq. 13
    if g.command_filter:
        return _cfb_into(x, xi, e, s, B, od, output_set, known, g, rows, row)
    for i in range(3):
        rows[row, OUT_OD + i] = od[i]

    # G = -(c11 I + K0) C - J[Phi w1h] - J[Phi0] - J[B omega_d]   (3 x 4, row-major)
    JP, J0 = jac_Phi_t(output_set, x, w1h, known), jac_Phi0_t(output_set, x, known, trig)
    JB = jac_B_t(output_set, x, od, known, trig)
    cK0, cK1, cK2 = c1d[0] + K0[0], c1d[1] + K0[1], c1d[2] + K0[2]
    G = (-(JP[0] + J0[0] + JB[0]), -(JP[1] + J0[1] + JB[1]), -(JP[2] + J0[2] + JB[2]) - cK0,
         -(JP[3] + J0[3] + JB[3]),
         -(JP[4] + J0[4] + JB[4]) - (cK1 if pab else 0.0), -(JP[5] + J0[5] + JB[5]), -(JP[6] + J0[6] + JB[6]),
         -(JP[7] + J0[7] + JB[7]) - (0.0 if pab else cK1),
         -(JP[8] + J0[8] + JB[8]), -(JP[9] + J0[9] + JB[9]) - cK2, -(JP[10] + J0[10] + JB[10]),
         -(JP[11] + J0[11] + JB[11]))
    dal, beta = x[3] - known.alpha0, x[4]
    gf1a = (G[0] * dal, G[4] * dal, G[8] * dal)         # G F1: F1's only entries are dalpha, beta
    gf1b = (G[1] * beta, G[5] * beta, G[9] * beta)
    p1a, p1b = _mv3(Binv, gf1a), _mv3(Binv, gf1b)
    psi1d = (-p1a[0], -p1b[0], -p1a[1], -p1b[1], -p1a[2], -p1b[2])                 # Eq. 17
    ot = (x[0] - od[0], x[1] - od[1], x[2] - od[2])
    w1d0, w1d1 = 0.0, 0.0
    if adapt:
        PTs = PhiT_t(output_set, x, s, known)
        w1d0 = (PTs[0] + psi1d[0] * ot[0] + psi1d[2] * ot[1] + psi1d[4] * ot[2]) * Li[0]   # Eq. 21
        w1d1 = (PTs[1] + psi1d[1] * ot[0] + psi1d[3] * ot[1] + psi1d[5] * ot[2]) * Li[1]
        if g.least_squares and g.ls_w1:
            w1d0 = _ls_w1_into(xm, xi, model.F0_t(xm, known, trig_m), xm[3] - known.alpha0, g, rows, row, OUT_XID)
        if sigma > 0.0:
            w1d0 -= sigma * (xi[3] - g.sigma_reference[0])
            w1d1 -= sigma * (xi[4] - g.sigma_reference[1])
        if g.least_squares and g.ls_w1:     # the range holds the leak too: it pulls towards the start, 0
            w1d0 = _z_alpha_held(w1d0, xi, g)
    f0 = model.F0_t(x, known, trig)
    f0 = (f0[0] + dya, f0[1] + dyb, f0[2], f0[3])     # x1's rate as the law models it, its residual too
    Pwd = Phi_w_t(output_set, x, (w1d0, w1d1), known)
    gf0 = (G[0] * f0[0] + G[1] * f0[1] + G[2] * f0[2] + G[3] * f0[3],
           G[4] * f0[0] + G[5] * f0[1] + G[6] * f0[2] + G[7] * f0[3],
           G[8] * f0[0] + G[9] * f0[1] + G[10] * f0[2] + G[11] * f0[3])
    chi1d = (0.0, 0.0, 0.0)
    if hedged:
        Bc = _mv3(B, (xi[LS_CHI2], xi[LS_CHI2 + 1], xi[LS_CHI2 + 2]))
        chi1d = (Bc[0] - kh[0] * chi1[0], Bc[1] - kh[1] * chi1[1], Bc[2] - kh[2] * chi1[2])
    # the damping given back moves with its estimate, -d(gb)/dt s, but not where the bound holds it
    gd = w1d1 * s[2] if 0.0 < gb < gb_max else 0.0
    rhs = (gf0[0] + cK0 * command[1, 0] - c1d[0] * K0[0] * ec[0] - Pwd[0] + command[2, 0] + (cK0 - kh[0]) * chi1d[0],
           gf0[1] + cK1 * command[1, 1] - c1d[1] * K0[1] * ec[1] - Pwd[1] + command[2, 1] + (cK1 - kh[1]) * chi1d[1],
           gf0[2] + cK2 * command[1, 2] - c1d[2] * K0[2] * ec[2] - Pwd[2] + command[2, 2] + (cK2 - kh[2]) * chi1d[2]
           + gd)
    psi0d = _mv3(Binv, rhs)
    p0 = model.psi0_t(x, known)
    psi_rows = model.psi_rows_t(x, known, trig)
    pp, pq, pr = psi_rows
    p1w = model.rows_w_t(psi_rows, xi, W2H.start)
    Bts = _mtv3(B, s)
    v = (-Bts[0] - (p0[0] - psi0d[0] + psi1d[0] * xi[3] + psi1d[1] * xi[4] + p1w[0]) - c2[0] * ot[0],
         -Bts[1] - (p0[1] - psi0d[1] + psi1d[2] * xi[3] + psi1d[3] * xi[4] + p1w[1]) - c2[1] * ot[1],
         -Bts[2] - (p0[2] - psi0d[2] + psi1d[4] * xi[3] + psi1d[5] * xi[4] + p1w[2]) - c2[2] * ot[2])
    Dh = model.D_t(x, (xi[19], xi[20], xi[21], xi[22], xi[23], xi[24], xi[25]), known)
    ratio2 = _ratio2_9(Dh)
    if not ratio2 >= g.dh_singular_tol * g.dh_singular_tol:
        for i in range(3):
            rows[row, OUT_OT + i], rows[row, OUT_P0D + i] = ot[i], psi0d[i]
        return 2, math.sqrt(ratio2)
    res = (0.0, 0.0, 0.0)
    if g.least_squares and adapt and g.ls_residual > 0.0:
        res = _residual(xm, xi, g)      # what the identified model misses of omega_dot, cancelled
        v = (v[0] - g.ls_residual * res[0], v[1] - g.ls_residual * res[1], v[2] - g.ls_residual * res[2])
    u = _mv3(_inv9(Dh), v)                                                         # Eq. 21
    if g.least_squares:
        u = _excited(u, xi[LS_T], g)
    for i in range(3):
        rows[row, OUT_U + i], rows[row, OUT_OT + i], rows[row, OUT_P0D + i] = u[i], ot[i], psi0d[i]
    for i in range(6):
        rows[row, OUT_P1D + i] = psi1d[i]

    xd = OUT_XID
    for i in range(3):
        rows[row, xd + i] = ec[i]
    if not adapt:
        for i in range(3, n):
            rows[row, xd + i] = 0.0
    else:
        rows[row, xd + 3], rows[row, xd + 4] = w1d0, w1d1
        for i in range(6):                                                          # Eq. 25
            rows[row, xd + 5 + i] = pp[i] * ot[0] * Li[2 + i]
        for i in range(3):
            rows[row, xd + 11 + i] = pq[i] * ot[1] * Li[8 + i]
        for i in range(5):
            rows[row, xd + 14 + i] = pr[i] * ot[2] * Li[11 + i]
        pu = (u[0] * ot[0], u[0] * dal * ot[0], u[1] * ot[0], u[2] * ot[1],          # Eq. 25 (L3, as Eq. 38)
              u[0] * ot[2], u[0] * dal * ot[2], u[1] * ot[2])
        for i in range(7):
            rows[row, xd + 19 + i] = pu[i] * Li[16 + i]
        if out_res:
            _output_residual_into(xm, xi, model.F0_t(xm, known, trig_m), known, g, rows, row, xd)
        if predicting:              # the identifier replaces Eq. 25's w2h and wuh updates
            _ls_into(xm, u, xi, model.psi0_t(xm, known), model.psi_rows_t(xm, known, model.trig_t(xm, known)),
                     xm[3] - known.alpha0, g, rows, row, xd)
        elif g.least_squares:
            _ls_into(x, u, xi, p0, psi_rows, dal, g, rows, row, xd)
        if sigma > 0.0:
            for i in range(W2H.start, WUH.stop):
                rows[row, xd + i] -= sigma * (xi[i] - g.sigma_reference[i - W1H.start])
        if g.least_squares:
            _project_ls_rate(rows, row, xd, xi, g)
        else:
            _project_rate(rows, row, xd + WUH.start, xi, g)
    if g.least_squares:
        _noise_into(xm, xi, g, rows, row, xd)
    if observing:
        _observer_into(xm, xo, trig_o, res, xi, known, g, rows, row, xd)
    elif g.least_squares:
        for i in range(7):
            rows[row, xd + LS_XPRIOR + i], rows[row, xd + LS_INNOV + i] = 0.0, 0.0
    if hedged:
        _hedge_into(xi, u, Dh, chi1d, c2, g, rows, row, xd)
    return 0, 1.0


@njit(cache=True, error_model="numpy")
def _hedge_into(xi, u, Dh, chi1d, c22, g, out, r, xd):
    """The hedge's compensating signals' rates into row ``r`` of ``out`` (from column ``xd``):
    ``chi2_dot = -c22 chi2 + Dh (u_r - u)``, ``u_r`` the deflections (rad from trim) the actuators
    reach of ``u``: ``u`` within the position limits (on a surface ``hedge_rate`` names also within
    ``u_rate / actuator_wn`` of the identifier's modelled deflection ``ua``, a law step of the rate
    limiter),
    and ``chi1_dot`` (3,), the caller's ``B chi2 - hedge_wn chi1``. The law tracks ``e - chi1``, the error less the part the actuators'
    limits made, so that a demand the aileron cannot meet does not raise the demand further
    (pseudo-control hedging, Johnson and Calise, JGCD 2003, in Farrell et al.'s compensated errors);
    where the limits do not bind ``u_r = u`` and both signals decay to zero: the law is the
    unhedged one. The shortfall's input rises over the law's first ``HEDGE_RAMP_S``: from 10 %
    estimates ``Dh`` is ten times wrong, and the aircraft meets more of the demand than ``Dh u_r``
    says. The command (row ``r``'s ``u``) is held within the surfaces' travel: a deflection past
    it is not one the law sends (the rate limit is left to the actuators, whose position the
    model only estimates)."""
    ramp = min(1.0, xi[LS_T] / HEDGE_RAMP_S)
    short = _mv3(Dh, (ramp * _beyond_reach(u[0], xi, 0, g), ramp * _beyond_reach(u[1], xi, 1, g),
                      ramp * _beyond_reach(u[2], xi, 2, g)))
    for j in range(3):
        out[r, OUT_U + j] = min(max(u[j], g.u_lower[j]), g.u_upper[j])     # the command within the travel
    for i in range(3):
        out[r, xd + LS_CHI1 + i] = chi1d[i]
        out[r, xd + LS_CHI2 + i] = -c22[i] * xi[LS_CHI2 + i] + short[i]


@njit(cache=True, error_model="numpy")
def _reached(uj, ua, j, g):
    """The deflection (rad from trim) surface ``j`` reaches in one law step from ``ua`` under the
    command ``uj``: JSBSim's rate limiter, ``u_rate / actuator_wn`` a law step, within the
    position limits (the identifier's actuator model, and the hedge's with ``hedge_rate``)."""
    step = min(max(uj - ua, -g.u_rate[j] / g.actuator_wn), g.u_rate[j] / g.actuator_wn)
    return min(max(ua + step, g.u_lower[j]), g.u_upper[j])


@njit(cache=True, error_model="numpy")
def _beyond_reach(uj, xi, j, g):
    """``u_r - u`` of surface ``j`` (rad): its command ``uj`` within the position limits, with
    ``hedge_rate[j]`` what the rate limiter reaches of it from the modelled deflection (:func:`_reached`)."""
    if g.hedge_rate[j] > 0.0:
        return _reached(uj, xi[LS_UA + j], j, g) - uj
    return min(max(uj, g.u_lower[j]), g.u_upper[j]) - uj


@njit(cache=True, error_model="numpy")
def _sigma(s, c11, c11_large, knee):
    """The output loop's feedback on one channel's ``s`` and its slope: ``c11 s`` (the paper's) for
    ``knee = 0``; else ``c11_large s + (c11 - c11_large) knee tanh(s / knee)``, slope ``c11`` at small
    ``|s|`` and ``c11_large`` beyond ``knee`` (rad), so that a small error meets the high gain and a
    crosswind's step of sideslip only the low one. ``s sigma(s) >= min(c11, c11_large) s^2``: the
    Lyapunov function of ``s`` falls as with the smaller linear gain."""
    if not knee > 0.0:
        return c11 * s, c11
    th = math.tanh(s / knee)
    return c11_large * s + (c11 - c11_large) * knee * th, c11_large + (c11 - c11_large) * (1.0 - th * th)


@njit(cache=True, error_model="numpy")
def _output_loop(i, s, xi, g, state):
    """Channel ``i``'s output loop on ``s``, its feedback and slope (:func:`_sigma`), at its knee
    ``s_knee`` less ``knee_noise_sigmas`` standard deviations of its output's measurement noise
    (:func:`_noise_into`'s of the state ``state``, the output's place in x); a knee the noise takes
    whole leaves the linear loop at ``c11_large``. The knee's own rate enters omega_d's derivative as
    zero: the estimate moves over ``NOISE_TAU_S``."""
    knee = g.s_knee[i]
    if knee > 0.0 and g.least_squares and g.knee_noise_sigmas > 0.0:
        knee -= g.knee_noise_sigmas * math.sqrt(max(xi[LS_NVAR + state], 0.0))
        if not knee > 0.0:
            return g.c11_large[i] * s, g.c11_large[i]
    return _sigma(s, g.c11[i], g.c11_large[i], knee)


@njit(cache=True, error_model="numpy")
def _noise_into(xm, xi, g, out, r, xd):
    """The rates of the measurement noise's estimate (``knee_noise_sigmas`` or ``observer_k_min``;
    else zeros) into row ``r`` of ``out`` (from column ``xd``): for each measured state ``xm`` (7,,
    rad/s and rad) the third difference of its last four samples, ``d = x - 3 x1 + 3 x2 - x3``
    (``x_past``, a register :func:`_shift_taps` shifts by one law step, ``1 / actuator_wn``), whose
    mean square is 20 sigma^2 for white noise of standard deviation sigma, while a smooth signal's
    is its third derivative times dt^3: at 100 Hz a 3 Hz motion's third difference is 0.7 % of its
    amplitude, a 9 Hz one's 18 %. The variance ``noise_var`` follows ``d^2 / 20`` with the time
    constant ``NOISE_TAU_S`` from the fourth sample on (the first three fill the taps; the estimate
    keeps its own clock, ``noise_t``, so it runs with the adaptation off too). The sampled loop's
    estimate: on the continuous path (RK4, no sensor noise) the taps lag rather than shift."""
    wa = g.actuator_wn
    running = g.knee_noise_sigmas > 0.0 or g.observer_k_min > 0.0
    out[r, xd + LS_NT] = 1.0 if running else 0.0
    filled = xi[LS_NT] * wa > 2.5
    for i in range(7):
        if running:
            _shift_taps(xm[i], i, LS_XP, 7, 2, xi, wa, out, r, xd)
        else:
            for j in range(3):
                out[r, xd + LS_XP + 7 * j + i] = 0.0
        d = xm[i] - 3.0 * xi[LS_XP + i] + 3.0 * xi[LS_XP + 7 + i] - xi[LS_XP + 14 + i]
        out[r, xd + LS_NVAR + i] = (d * d / 20.0 - xi[LS_NVAR + i]) / NOISE_TAU_S if running and filled else 0.0


@njit(cache=True, error_model="numpy")
def _observer_gain(i, xi, g):
    """The state estimator's gain on state ``i``'s innovation: ``max(observer_k_min, 1 - R / S)``,
    ``R`` the state's noise variance, ``S`` its innovations' (1 until the estimates have five samples,
    and where the noise read is under :data:`OBSERVER_NOISE_FLOOR_DEG`)."""
    S = xi[LS_INNOV + i]
    if not (xi[LS_NT] * g.actuator_wn > 4.5 and S > 0.0 and xi[LS_NVAR + i] > _OBSERVER_FLOOR_VAR):
        return 1.0
    return min(1.0, max(g.observer_k_min, 1.0 - xi[LS_NVAR + i] / S))


@njit(cache=True, error_model="numpy")
def _posterior(xm, xi, g):
    """The state the controller acts on (7,): the estimator's prior ``x_prior`` corrected by
    :func:`_observer_gain` of the measured ``xm``'s innovation, each state's; ``xm`` itself at the
    first sample, before there is a prior."""
    x = np.empty(7)
    first = not xi[LS_NT] * g.actuator_wn > 0.5
    for i in range(7):
        x[i] = xm[i] if first else xi[LS_XPRIOR + i] + _observer_gain(i, xi, g) * (xm[i] - xi[LS_XPRIOR + i])
    return x


@njit(cache=True, error_model="numpy")
def _observer_into(xm, x, trig, res, xi, k, g, out, r, xd):
    """The state estimator's rates into row ``r`` of ``out`` (from ``xd``): the next prior, the
    posterior ``x`` (7,; ``trig`` its :func:`jsbadapt.model.trig_t`) a law step on by the design
    model under the modelled deflections (:func:`_model_rates`) and the share ``ls_residual`` of
    ``res`` (3,), the residual estimate of what the model misses of ``omega_dot`` the law cancels
    (zeros where it cancels none); and the innovations' variance, ``(xm - x_prior)^2`` followed
    over ``NOISE_TAU_S``."""
    wa = g.actuator_wn
    f = _model_rates(x, xi, k, trig)
    warm = xi[LS_NT] * wa > 2.5
    for i in range(7):
        rate = f[i] + (g.ls_residual * res[i] if i < 3 else 0.0)
        out[r, xd + LS_XPRIOR + i] = rate + (x[i] - xi[LS_XPRIOR + i]) * wa
        nu = xm[i] - xi[LS_XPRIOR + i]
        out[r, xd + LS_INNOV + i] = (nu * nu - xi[LS_INNOV + i]) / NOISE_TAU_S if warm else 0.0


@njit(cache=True, error_model="numpy")
def _model_rates(x, xi, k, trig):
    """The design model's state derivative (7,) at ``x`` (7,), the current estimates and the
    identifier's modelled deflections ``ua`` (``trig``: :func:`jsbadapt.model.trig_t` of ``x``)."""
    d = np.zeros((1, 7))
    w1h = np.array([xi[3], xi[4]])
    w2h = np.empty(14)
    for i in range(14):
        w2h[i] = xi[5 + i]
    wuh = np.empty(7)
    for i in range(7):
        wuh[i] = xi[19 + i]
    model.xdot_into(x, (xi[LS_UA], xi[LS_UA + 1], xi[LS_UA + 2]), w1h, w2h, wuh, np.zeros(3), k, d, 0, 0, trig)
    return d[0]


@njit(cache=True, error_model="numpy")
def _predicted(x, xi, k, g, trig):
    """The state ``g.predict_s`` seconds ahead of the measured ``x`` (7,), by one Euler step of the
    design model at the current estimates under the identifier's modelled deflections ``ua``: the
    predictor that compensates the delay between a measurement and the command acting on the
    aircraft (a sensor's latency, JSBSim's one FDM step, half the hold of a sampled law). Off by
    default (``predict_s = 0``): measured on JSBSim at 100 Hz from 10 %, paper-fig3 with a 10 ms
    sensor delay flies at ``predict_s = 0.016`` (e_max 0.21, 0.19, 0.031 deg) and diverges at 0 or
    0.01, but at 0.006 in calm air f16-fig1 diverges at 10.8 s: the one-step prediction at the
    early, wrong estimates costs more than the delay it removes."""
    d = _model_rates(x, xi, k, trig)
    xp = np.empty(7)
    for i in range(7):
        xp[i] = x[i] + g.predict_s * d[i]
    return xp


@njit(cache=True, error_model="numpy")
def _excited(u, t, g):
    """``u`` plus the identification input at the law's time ``t`` (s): on each surface
    ``a_i sin(2 pi f_i t) sin^2(pi t / T)`` for ``t < T`` (the window starts and ends it smoothly),
    the rudder's a cosine (orthogonal to the aileron's sine at one frequency), amplitudes ``a_i``
    (rad) and frequencies ``f_i`` (``excitation_hz``; :func:`identification_input`). It gives the identifier
    what a smooth maneuver does not: in a steady roll roll damping and aileron move together, in a
    slow pull the elevator and alpha (m_delta_e and m_alpha are then one regressor direction)."""
    T = g.excitation_s
    if not t < T:
        return u
    w = math.sin(math.pi * t / T) ** 2
    a, f = g.excitation_rad, g.excitation_hz
    return (u[0] + a[0] * math.sin(2.0 * math.pi * f[0] * t) * w,
            u[1] + a[1] * math.cos(2.0 * math.pi * f[1] * t) * w,
            u[2] + a[2] * math.sin(2.0 * math.pi * f[2] * t) * w)


@njit(cache=True, error_model="numpy")
def _residual(x, xi, g):
    """The identifier's estimate of what its model misses of ``omega_dot`` (3,), rad/s^2: per axis
    ``lambda (omega_a - h_a - phif_a . theta_hat_a)``, the residual ``omega_dot - psi0 - phi . theta_hat``
    through ``lambda / (s + lambda)`` (unit gain at low frequency; :func:`_ls_into`'s filters, so no
    derivative of a measured rate). Subtracted from the rate loop's demand (``ls_residual`` of it),
    it cancels a moment the model lacks (JSBSim's aerodynamics beyond Eq. 28, a gust's) and the part
    of the control-effectiveness error the estimates have not yet removed, within the filter's
    bandwidth: an uncertainty and disturbance estimator (Zhong and Rees, 2004) on the identifier's
    own states, or with ``ls_residual_wn > 0`` on filters of its own at that bandwidth (the same
    equations, ``lambda = ls_residual_wn``), so that it can be fast while the identifier's filter
    stays slow (a fast filter shrinks the filtered regressors, so the identifier's information)."""
    return (_residual_axis(x, xi, g, 0, 0), _residual_axis(x, xi, g, 1, LS_SIZES[0]),
            _residual_axis(x, xi, g, 2, LS_SIZES[0] + LS_SIZES[1]))


@njit(cache=True, error_model="numpy")
def _residual_axis(x, xi, g, a, off):
    own = g.ls_residual_wn > 0.0
    h, phif = (LS_RH, LS_RPHI) if own else (LS_H, LS_PHI)
    r = x[a] - xi[h + a]
    for i in range(LS_SIZES[a]):
        r -= xi[phif + off + i] * xi[LS_THETA[off + i]]
    return (g.ls_residual_wn if own else g.ls_filter) * r


@njit(cache=True, error_model="numpy")
def _output_residual(x, xi, k, g):
    """What the design model misses of ``alpha_dot`` and ``beta_dot`` (rad/s), as the law cancels
    it: per equation ``ls_output_residual`` of ``lambda (y - z)``, ``y`` dalpha or beta, ``z`` its
    model (:func:`_output_residual_into`), so the residual through ``lambda / (s + lambda)``
    (``lambda = ls_output_residual_wn``; no derivative of a measured angle), held within
    ``ls_output_residual_max_deg_s`` (turbulence's sideslip rates are not chased) and rising from
    nothing over the law's first :data:`OUTPUT_RESIDUAL_RAMP_S`: from the paper's 10 % the first
    commands' side force would be cancelled through a Dh still ten times wrong (measured at 100 Hz:
    roll e_max at 0.1-0.4 s 0.070 deg in paper-fig3 and 0.048 in f16-fig1 with the cancellation from
    the start, 0.050 and 0.029 with the ramp, 0.055 and 0.031 without any). y_beta is Eq. 21's, not
    identified; what Eq. 28's beta_dot = y_beta beta + p sin alpha - r cos alpha + g/V cos theta
    sin phi then misses (the side force of the rates and surfaces, the kinematics' linearisation,
    V's fall) is what f16-fig1's roll reversal met: 0.25 deg/s of beta_dot at 9.6 s (JSBSim, 1 kHz),
    which drove both the sideslip error and, through omega_d's derivative, the yaw rate's (beta
    e_max 0.015 deg, 0.0044 with it cancelled). Its own rate enters omega_d's derivative as zero."""
    lam, w, cap = g.ls_output_residual_wn, g.ls_output_residual, g.output_residual_max
    da = lam * (x[3] - k.alpha0 - xi[LS_ORES])
    db = lam * (x[4] - xi[LS_ORES + 1])
    ramp = min(1.0, xi[LS_T] / OUTPUT_RESIDUAL_RAMP_S)
    return ramp * w[0] * min(max(da, -cap[0]), cap[0]), ramp * w[1] * min(max(db, -cap[1]), cap[1])


@njit(cache=True, error_model="numpy")
def _output_residual_into(x, xi, f0, k, g, out, r, xd):
    """The rates of the output residual estimator's states (:func:`_output_residual`): ``z_dot =
    f + lambda (y - z)`` for ``y`` dalpha and beta, ``f`` the design model's rate of each
    (``f0_alpha + z_alpha_hat dalpha``, ``f0_beta + y_beta_hat beta``; ``f0`` :func:`jsbadapt.model.F0_t`
    at ``x``), so that ``y - z`` follows ``y_dot - f`` through ``1 / (s + lambda)``; from a
    trimmed start both are zero."""
    lam = g.ls_output_residual_wn
    dal = x[3] - k.alpha0
    out[r, xd + LS_ORES] = f0[0] + xi[W1H.start] * dal + lam * (dal - xi[LS_ORES])
    out[r, xd + LS_ORES + 1] = f0[1] + xi[W1H.start + 1] * x[4] + lam * (x[4] - xi[LS_ORES + 1])


@njit(cache=True, error_model="numpy")
def _ls_w1_into(x, xi, f0, dal, g, out, r, xd):
    """z_alpha from the identifier (``ls_w1``): Eq. 28's angle of attack equation
    ``alpha_dot = f0_alpha + z_alpha dalpha`` (f0 :func:`jsbadapt.model.F0_t`), filtered and
    high-passed as :func:`_ls_into` does the moments and fitted by the same normalised least
    squares, with its own ``ls_w1_kappa``, ``ls_w1_highpass`` and ``ls_w1_p0`` where given (the
    identification input's rule keeps them at the law's defaults: its fast settings on z_alpha
    read vertical gusts as lift, f16-fig1 in light turbulence with noise at 100 Hz, alpha e_max
    0.57-0.60 deg against 0.47 and 0.30, seeds 14 and 5). Writes its states' rates into row ``r`` of ``out`` (from column ``xd``) and returns
    ``z_alpha_hat_dot`` (the caller holds it within the range: :func:`_z_alpha_held`). Eq. 21 moves w1h only as far as the tracking error pushes it, which lags
    a long alpha ramp by a steady error (f16-fig1 at 100 Hz: 0.28 deg at 2.9 s, z_alpha_hat still
    near 0; 0.051 deg with this). y_beta stays Eq. 21's: its regressor, beta, is kept near zero, and
    a gust's sideslip rate read as y_beta pulled the estimate about (measured: light turbulence
    with noise, paper-fig3's roll e_max 0.7-1.9 deg against 0.3). ``z_alpha_range`` (the rule's:
    0.5 to 2 times the reference condition's z_alpha) keeps it physical: in f16-fig1's moderate
    turbulence (seed 8, 100 Hz) a vertical gust drove the unbounded estimate to +8 (an unstable lift
    slope) in the first half second and the pitch loop departed at 6.3 s; with 0.05 to 5 times, one
    of the 20 flights with every disturbance together (seed 15) still diverged (Dh singular at 7.9 s).
    An estimate past a bound (the paper's start, 0, is above the range) moves only towards it, and
    no update carries it further in a law step (``1 / actuator_wn``, the loop rate) than onto a
    bound: held by its sign alone, a forward-Euler step of a fast identifier had crossed it (from
    10 %, paper-fig3 at 100 Hz in light turbulence, seed 5: -3.41 at 0.34 s against the range's
    -1.99; f16-fig1 in moderate turbulence, seed 8: -2.17 at 0.71 s)."""
    lam, kap, mu, beta_f, pmax = g.ls_filter, g.w1_kappa, g.w1_highpass, g.ls_forgetting, g.ls_pmax
    h, pf, P = xi[LS_W1H], xi[LS_W1PHI], xi[LS_W1P]
    out[r, xd + LS_W1H] = -lam * h + lam * x[3] + f0[0]
    out[r, xd + LS_W1PHI] = -lam * pf + dal
    yf = x[3] - h
    out[r, xd + LS_W1G] = -mu * xi[LS_W1G] + yf
    out[r, xd + LS_W1GPHI] = -mu * xi[LS_W1GPHI] + pf
    pg = pf - mu * xi[LS_W1GPHI]
    eps = yf - mu * xi[LS_W1G] - pg * xi[W1H.start]
    m2 = 1.0 + kap * P * pg * pg
    out[r, xd + LS_W1P] = beta_f * (1.0 - P / pmax) * P - P * P * pg * pg / m2
    return P * pg * eps / m2


@njit(cache=True, error_model="numpy")
def _z_alpha_held(rate, xi, g):
    """z_alpha_hat's rate ``rate`` (1/s^2: the identifier's, less any leak) held by ``z_alpha_range``
    (:func:`_ls_w1_into`): an estimate past a bound moves only towards it, and no law step (``1 /
    actuator_wn``) carries it further than onto a bound, so a gust read as lift cannot flip its sign."""
    lo, hi = g.z_alpha_range[0], g.z_alpha_range[1]
    z = xi[W1H.start]
    rate = min(rate, max(hi - z, 0.0) * g.actuator_wn)
    return max(rate, min(lo - z, 0.0) * g.actuator_wn)


@njit(cache=True, error_model="numpy")
def _ls_into(x, u, xi, p0, psi_rows, dal, g, out, r, xd):
    """The least-squares identifier of the modular design: writes the rates of w2h, wuh and of its
    own states into row ``r`` of ``out`` (from column ``xd``, xi's layout ``LS_*``).

    Per axis a (roll, pitch, yaw) Eq. 28 is ``omegadot_a = psi0_a + phi_a . theta_a`` with
    ``phi_a = (psi_a, Psi_u,a)`` and ``theta_a = (w2_a, wu_a)``. Both sides pass ``1 / (s + lambda)``:
    ``h_dot = -lambda h + lambda omega_a + psi0_a`` and ``phif_dot = -lambda phif + phi_a``, so that
    ``omega_a - h = phif . theta_a`` holds exactly from a trimmed start (its error decays as
    exp(-lambda t)) and no derivative of a measured rate is needed. The prediction error
    ``eps = omega_a - h - phif . theta_hat`` drives normalised least squares with forgetting
    (Ioannou and Sun, Robust Adaptive Control, 4.3.6):

        theta_hat_dot = P phif eps / m2,   P_dot = beta (1 - tr P / pmax) P - P phif phif^T P / m2,
        m2 = 1 + kappa phif^T P phif

    ``kappa`` (s, one an axis: ``ls_kappa``) bounds the speed of adaptation along any regressor
    direction to 1/kappa (so a forward-Euler step of the law, dt < kappa, cannot overshoot); the
    forgetting keeps the identifier alert to a parameter the regressors stop exciting, and tr P
    stays below pmax.
    The regressors need the deflections the surfaces make, not the ones commanded: a ten-fold
    command of a 10 % start runs into the rate limits, and a regressor of commands would read that
    as a weak surface. With ``ls_actuators`` the identifier models the actuators as JSBSim moves
    them, the rate limiter ``ua_next = clip(ua + clip(u - ua, +-u_rate / actuator_wn), u_lower,
    u_upper)`` a law step (``actuator_wn`` the loop rate; its state ``ua``), and its regressor
    deflection over the step is ``ua + share (ua_next - ua)``: the mean position over the
    ``ls_fdm_steps`` FDM steps of a law step (:func:`_held_share`). Without, ``u`` itself (the
    continuous surrogate's ideal surfaces). A measurement ``latency_steps`` law steps old (the
    sensors' latency, ``ls_latency_s``) is paired with the deflection as old, from the last
    ``LS_LATENCY_STEPS`` (``ur_past``, a shift register at the loop rate), interpolated between
    steps: a regressor of today's deflection against a rate measured 10 ms ago is 32 deg out of
    phase at the identification input's 9 Hz, and the fit moves that into the other surfaces'
    and the damping's columns (measured on JSBSim, paper-fig3 at FC2, 100 Hz, calm air, a 10 ms
    sensor delay, at 3 s: l_delta_r 1.26 and n_delta_a 0.32 against 7.63 and 1.76 without the
    delay, n_r +7.7 against +0.23).
    """
    lam, beta, pmax = g.ls_filter, g.ls_forgetting, g.ls_pmax
    pp, pq, pr = psi_rows
    out[r, xd + LS_T] = 1.0
    if g.ls_actuators:
        wa, nf = g.actuator_wn, g.ls_fdm_steps
        ur = np.empty(3)
        for i in range(3):
            ua = xi[LS_UA + i]
            nxt = _reached(u[i], ua, i, g)
            out[r, xd + LS_UA + i] = wa * (nxt - ua)
            ur[i] = ua + _held_share(abs(nxt - ua) * wa * nf / g.u_rate[i], nf) * (nxt - ua)
        u = (ur[0], ur[1], ur[2])
    lat = g.latency_steps
    if lat > 0.0:               # the deflections as old as the measurement
        u = (_late(u[0], 0, lat, xi, g.actuator_wn, out, r, xd), _late(u[1], 1, lat, xi, g.actuator_wn, out, r, xd),
             _late(u[2], 2, lat, xi, g.actuator_wn, out, r, xd))
    phi = np.empty(21)
    for i in range(6):
        phi[i] = pp[i]
    phi[6], phi[7], phi[8] = u[0], u[0] * dal, u[1]
    for i in range(3):
        phi[9 + i] = pq[i]
    phi[12] = u[2]
    for i in range(5):
        phi[13 + i] = pr[i]
    phi[18], phi[19], phi[20] = u[0], u[0] * dal, u[1]
    lr = g.ls_residual_wn
    if lr > 0.0:                # the residual estimator's own filters (else they stay at rest)
        for a in range(3):
            out[r, xd + LS_RH + a] = -lr * xi[LS_RH + a] + lr * x[a] + p0[a]
        for i in range(21):
            out[r, xd + LS_RPHI + i] = -lr * xi[LS_RPHI + i] + phi[i]
    pf = np.empty(9)
    mu = g.ls_highpass
    pg = np.empty(21)           # the regressors the identifier fits: filtered, then high-passed
    for i in range(21):
        lp = xi[LS_GPHI + i]
        out[r, xd + LS_GPHI + i] = -mu * lp + xi[LS_PHI + i]
        pg[i] = xi[LS_PHI + i] - mu * lp
    off = 0
    for a in range(3):
        n, po = LS_SIZES[a], LS_P_OFF[a]
        h = xi[LS_H + a]
        out[r, xd + LS_H + a] = -lam * h + lam * x[a] + p0[a]
        yf = x[a] - h
        out[r, xd + LS_G + a] = -mu * xi[LS_G + a] + yf
        eps = yf - mu * xi[LS_G + a]
        for i in range(n):
            eps -= pg[off + i] * xi[LS_THETA[off + i]]
            out[r, xd + LS_PHI + off + i] = -lam * xi[LS_PHI + off + i] + phi[off + i]
        pphi = 0.0
        trace = 0.0
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += xi[po + i * n + j] * pg[off + j]
            pf[i] = acc
            pphi += acc * pg[off + i]
            trace += xi[po + i * n + i]
        m2 = 1.0 + g.ls_kappa[a] * pphi
        forget = beta * (1.0 - trace / pmax)
        for i in range(n):
            out[r, xd + LS_THETA[off + i]] = pf[i] * eps / m2
            for j in range(n):
                out[r, xd + po + i * n + j] = forget * xi[po + i * n + j] - pf[i] * pf[j] / m2
        off += n


@njit(cache=True, error_model="numpy")
def _shift_taps(newest, i, base, stride, n, xi, wa, out, r, xd):
    """Write into row ``r`` of ``out`` (from ``xd``) the rates that shift channel ``i``'s taps 0 to
    ``n`` of the register at ``base`` (tap j at ``base + stride j + i``, newest first) by one law step
    (``1 / wa``): tap 0 takes ``newest``, tap j tap j - 1's value (exact under forward Euler; on the
    continuous path's RK4 a lag, not a shift)."""
    newer = newest
    for j in range(n + 1):
        older = xi[base + stride * j + i]
        out[r, xd + base + stride * j + i] = wa * (newer - older)
        newer = older


@njit(cache=True, error_model="numpy")
def _late(ui, i, lat, xi, wa, out, r, xd):
    """Surface ``i``'s regressor deflection ``lat`` law steps ago: this step's ``ui`` and the
    register's taps (``ur_past``, newest first) interpolated; writes the rates that shift the taps
    it reads, 0 to int(lat), by one law step (1 / ``wa``) into row ``r`` of ``out`` (from ``xd``)."""
    n = int(lat)
    f = lat - n
    _shift_taps(ui, i, LS_URP, 3, n, xi, wa, out, r, xd)
    at_n = ui if n == 0 else xi[LS_URP + 3 * (n - 1) + i]
    return at_n if f == 0.0 else (1.0 - f) * at_n + f * xi[LS_URP + 3 * n + i]


@njit(cache=True, error_model="numpy")
def _held_share(m, n):
    """The share of a move of the surface over one law step that the aircraft meets on average over
    its ``n`` FDM steps: JSBSim's rate limiter moves the surface at most ``u_rate`` a step, so a move
    of ``m`` FDM steps' travel (``m <= n``) ramps over the first ``m`` updates and then holds, and the
    first FDM step still flies the old position (JSBSim's frame order: the aerodynamics read the
    surface before the actuator moves it). The aircraft meets ``min(k / m, 1)`` of the move in
    step ``k + 1``: the mean over ``k = 0 .. n - 1`` is ``(j (j + 1) / (2 m) + n - 1 - j) / n``, ``j =
    min(n - 1, floor(m))``: ``(n - 1) / (2 n)`` for a move at the rate limit all the step (m = n),
    ``(n - 1) / n`` for a small one that the first update completes, 0 at the FDM's rate (n = 1: a
    command acts from the next step). The full-rate share for every move modelled a small move 4.5
    ms late at 100 Hz (n = 10), which a 9 Hz input's rudder turns into n_delta_a (13-16 % per ms)."""
    if not m > 0.0:
        return (n - 1.0) / n
    j = min(n - 1.0, math.floor(m))
    return (j * (j + 1.0) / (2.0 * m) + n - 1.0 - j) / n


@njit(cache=True)
def law_kernel(x, xi, command, output_set, known, gains):
    """:func:`law_into` returning arrays: ``(status, ratio, u, xi_dot, e, s, omega_d, omega_t, psi0d, psi1d)``;
    status 3: a non-finite state, estimate or control."""
    out2 = np.zeros((1, OUT_XID + len(xi)))
    if not (math.isfinite(np.sum(x)) and math.isfinite(np.sum(xi))):
        status, ratio = 3, math.nan
    else:
        status, ratio = law_into(x, xi, command, output_set, known, gains, out2, 0, model.trig_t(x, known))
        if status == 0 and not math.isfinite(np.sum(out2[0, OUT_U:OUT_U + 3])):
            status, ratio = 3, math.nan
    out = out2[0]
    return (status, ratio, out[OUT_U:OUT_U + 3].copy(), out[OUT_XID:].copy(), out[OUT_E:OUT_E + 3].copy(),
            out[OUT_S:OUT_S + 3].copy(), out[OUT_OD:OUT_OD + 3].copy(), out[OUT_OT:OUT_OT + 3].copy(),
            out[OUT_P0D:OUT_P0D + 3].copy(), out[OUT_P1D:OUT_P1D + 6].copy().reshape(3, 2))


@njit(cache=True, error_model="numpy")
def allocate(D, v, lo, hi, w, exact):
    """Deflections ``u`` (3,) within ``lo <= u <= hi`` that minimise ``sum(w (D u - v)^2)``.

    ``D`` (3, 3) maps deflections to the roll, pitch and yaw accelerations, ``v`` (3,) is the
    demand, ``w`` (3,) the channels' weights, ``exact`` (3,) is ``D^-1 v`` (the caller has it).
    Where ``exact`` is within the box it is the answer; otherwise every active set with a bound
    (each deflection free or at one of its bounds: 26) is solved and the feasible one of least cost
    kept, so a demand beyond the aileron's reach is met in yaw and pitch and falls short in roll
    (with the default weights), instead of being shared out by the inverse into a rudder
    deflection that only cancels a yaw the clipped aileron no longer makes.
    """
    inside = True
    for i in range(3):
        if exact[i] < lo[i] - 1e-12 or exact[i] > hi[i] + 1e-12:
            inside = False
    if inside:
        return exact.copy()
    u = np.zeros(3)
    best = np.inf
    for code in range(1, 27):
        c = code
        free = np.zeros(3, dtype=np.bool_)
        cand = np.zeros(3)
        for i in range(3):
            m = c % 3
            c //= 3
            free[i] = m == 0
            cand[i] = lo[i] if m == 1 else hi[i]
        idx = np.nonzero(free)[0]
        nf = len(idx)
        if nf > 0:
            # the free deflections solve the weighted normal equations for what the fixed leave
            rem = v - _mv(D, cand * ~free)
            A = np.zeros((nf, nf))
            b = np.zeros(nf)
            for a_ in range(nf):
                for k_ in range(3):
                    b[a_] += D[k_, idx[a_]] * w[k_] * rem[k_]
                    for c_ in range(nf):
                        A[a_, c_] += D[k_, idx[a_]] * w[k_] * D[k_, idx[c_]]
            if nf == 1:
                if not abs(A[0, 0]) > 0.0:
                    continue
                sol = b / A[0, 0]
            else:
                det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
                if not abs(det) > 1e-12 * (abs(A[0, 0] * A[1, 1]) + 1e-300):
                    continue
                sol = np.array([A[1, 1] * b[0] - A[0, 1] * b[1], A[0, 0] * b[1] - A[1, 0] * b[0]]) / det
            ok = True
            for a_ in range(nf):
                i = idx[a_]
                if sol[a_] < lo[i] - 1e-12 or sol[a_] > hi[i] + 1e-12:
                    ok = False
                cand[i] = sol[a_]
            if not ok:
                continue
        r = _mv(D, cand) - v
        cost = w[0] * r[0] ** 2 + w[1] * r[1] ** 2 + w[2] * r[2] ** 2
        if cost < best:
            best = cost
            u = cand.copy()
    return u


@njit(cache=True, error_model="numpy")
def _command_filtered(x, xi, e, s, B, Phi, omega_d0, k, g):
    """The rest of the law, command filtered (Farrell et al. 2009), from the raw virtual control."""
    c11, c22, L = g.c11[0], g.c22[0], g.L
    L1, L2, L3 = L[0:2], L[2:16], L[16:23]
    adapt, tol, sigma = g.adapt, g.singular_tol, g.sigma
    wn, zeta, wa = g.filter_wn, g.filter_zeta, g.actuator_wn
    omax, ulo, uhi, urate = g.omega_max, g.u_lower, g.u_upper, g.u_rate
    odmax, weights = g.omegadot_max, g.allocation_weights
    w2h, wuh = xi[W2H], xi[WUH]
    wc, wcd, chi1 = xi[CF_WC:CF_WC + 3], xi[CF_WCD:CF_WCD + 3], xi[CF_CHI1:CF_CHI1 + 3]
    chi2, uc = xi[CF_CHI2:CF_CHI2 + 3], xi[CF_UC:CF_UC + 3]
    xi_dot = np.zeros(len(xi))
    psi0d = np.zeros(3)
    psi1d = np.zeros((3, 2))
    z1 = s - chi1
    omega_t = x[0:3] - wc
    z2 = omega_t - chi2
    psi1 = model.psi1(x, k)
    Dh = model.D(x, wuh, k)
    ratio = hadamard_ratio(Dh)
    if not ratio >= tol:
        return 2, ratio, uc.copy(), xi_dot, e, z1, omega_d0, z2, psi0d, psi1d
    v = -_mtv(B, z1) - model.psi0(x, k) - _mv(psi1, w2h) + wcd - c22 * omega_t
    u0 = _mv(_inv3(Dh), v)
    for i in range(3):
        target = min(max(omega_d0[i], -omax[i]), omax[i])
        xi_dot[CF_WC + i] = wcd[i]                                           # omega_c
        # Farrell et al.'s filter: magnitude limited, then rate limited, second order
        rate = min(max(wn / (2.0 * zeta) * (target - wc[i]), -odmax[i]), odmax[i])
        xi_dot[CF_WCD + i] = 2.0 * zeta * wn * (rate - wcd[i])
    # what the actuators reach within their time constant 1/wa (at wa = the loop rate: this step)
    reach_lo = np.maximum(ulo, uc - urate / wa)
    reach_hi = np.minimum(uhi, uc + urate / wa)
    ua = allocate(Dh, v, reach_lo, reach_hi, weights, u0)
    # u_c: the actuators' model, whose state is the deflection reached; ua is applied now (so at
    # wa = the loop rate the command is the rate limiter's output this step, not the next's)
    xi_dot[CF_UC:CF_UC + 3] = wa * (ua - uc)
    # anti-windup: the integral of e less chi1u, the part of chi1 the deflections' limits made, and
    # chi1 less K0 chi1u: s and chi1 change alike, z1 (so the Lyapunov function) not at all
    K0, chi1u = g.K0, xi[CF_CHI1U:CF_CHI1U + 3]
    xi_dot[CF_CHI1U:CF_CHI1U + 3] = -(c11 + K0) * chi1u + _mv(B, chi2)
    xi_dot[CF_CHI1:CF_CHI1 + 3] = -c11 * chi1 + _mv(B, wc - omega_d0) + _mv(B, chi2) - K0 * chi1u   # chi1
    xi_dot[CF_CHI2:CF_CHI2 + 3] = -c22 * chi2 + _mv(Dh, ua - u0)                                  # chi2
    xi_dot[XS] = e - chi1u
    if adapt:
        xi_dot[W1H] = _mtv(Phi, z1) / L1
        xi_dot[W2H] = _mtv(psi1, z2) / L2
        xi_dot[WUH] = _mtv(model.Psi_u(x, ua, k), z2) / L3
        if sigma > 0.0:
            xi_dot[W1H.start:WUH.stop] -= sigma * (xi[W1H.start:WUH.stop] - g.sigma_reference)
        _project_rate(xi_dot.reshape((1, len(xi))), 0, WUH.start, xi, g)
    # the Lyapunov function's errors take the places of s and omega_t
    return 0, ratio, ua, xi_dot, e, z1, omega_d0, z2, psi0d, psi1d


@njit(cache=True, error_model="numpy")
def _project_rate(d, r, o, xi, g):
    """Remark 1: on an active constraint ``a . wuh <= b``, remove the outward part of the update
    ``d[r, o:o + 7]`` (in place), in the metric of the adaptation gain, so U2 still cannot rise."""
    rows, L3 = g.constraints, g.L[16:23]
    for j in range(g.n_constraints):
        slack, push, norm = -rows[j, 7], 0.0, 0.0
        for i in range(7):
            slack += rows[j, i] * xi[WUH.start + i]
            push += rows[j, i] * d[r, o + i]
            norm += rows[j, i] * rows[j, i] / L3[i]
        if slack <= 0.0 and push < 0.0 and norm > 0.0:
            for i in range(7):
                d[r, o + i] -= push * rows[j, i] / L3[i] / norm


# where each of wuh's 7 entries sits in the identifier's parameters: its axis (roll, pitch, yaw) and
# its place in that axis's theta (LS_THETA's order)
WU_AXIS = (0, 0, 0, 1, 2, 2, 2)
WU_PLACE = (6, 7, 8, 3, 5, 6, 7)
LS_OFFSETS = (0, LS_SIZES[0], LS_SIZES[0] + LS_SIZES[1])


@njit(cache=True, error_model="numpy")
def _project_ls_rate(d, r, xd, xi, g):
    """Remark 1 for the least-squares identifier: on an active constraint, remove the outward part
    of the update of the constraint's axis (all of its theta, w2h's entries with wuh's) in the
    metric of that axis's covariance P (Ioannou and Sun, Robust Adaptive Control, 4.10: projection
    of least squares). The gradient law's projection (:func:`_project_rate`) stops only the wuh
    entries, which for least squares leaves the coupled w2h entries moving as if the bounded one
    still did: measured on the T-38 (paper-fig3-like fig3 at FC2), l_p_hat ran from 2 to 1e7 within
    0.4 s of l_delta_r_hat reaching its ceiling. Rows ``rows[j, 0:7]`` of ``g.constraints`` touch one
    axis each (those :func:`control_constraints` writes); ``d[r, xd + i]`` is xi_dot[i]."""
    rows = g.constraints
    for j in range(g.n_constraints):
        slack = -rows[j, 7]
        axis = -1
        for i in range(7):
            slack += rows[j, i] * xi[WUH.start + i]
            if axis < 0 and rows[j, i] != 0.0:
                axis = WU_AXIS[i]
        if slack > 0.0 or axis < 0:
            continue
        c = np.zeros(LS_SIZES[axis])
        for i in range(7):
            if WU_AXIS[i] == axis:
                c[WU_PLACE[i]] = rows[j, i]
        _project_axis(d, r, xd, xi, axis, c)
    if g.damping_bound:
        for a, place in LS_DAMPING_PLACE:       # the constraint -theta[place] >= 0, its normal -e_place
            if xi[LS_THETA[LS_OFFSETS[a] + place]] < 0.0:
                continue
            c = np.zeros(LS_SIZES[a])
            c[place] = -1.0
            _project_axis(d, r, xd, xi, a, c)


@njit(cache=True, error_model="numpy")
def _project_axis(d, r, xd, xi, axis, c):
    """On an active constraint ``c . theta >= b`` of ``axis`` (``c`` in the axis's theta
    coordinates), remove from row ``r``'s update of that theta (``d[r, xd + i]`` is xi_dot[i]) its
    part out of the set, along ``P c`` (``P`` the axis's covariance): the update then keeps
    ``c . theta_dot = 0``."""
    n, off, po = LS_SIZES[axis], LS_OFFSETS[axis], LS_P_OFF[axis]
    push = 0.0
    for k in range(n):
        push += c[k] * d[r, xd + LS_THETA[off + k]]
    if not push < 0.0:
        return
    Pc = np.zeros(n)
    cPc = 0.0
    for k in range(n):
        for m in range(n):
            Pc[k] += xi[po + k * n + m] * c[m]
        cPc += c[k] * Pc[k]
    if cPc > 0.0:
        for k in range(n):
            d[r, xd + LS_THETA[off + k]] -= push * Pc[k] / cPc


@njit(cache=True, error_model="numpy")
def project_estimates(xi, gains):
    """Bring ``wuh`` back onto the constraints (``gains``: :attr:`LawConfig.gains`) an integration
    step overshot, and with ``damping_bound`` the bounded damping derivatives back to zero (in place)."""
    g = gains[0]
    if g.damping_bound:
        for a, place in LS_DAMPING_PLACE:
            i = LS_THETA[LS_OFFSETS[a] + place]
            xi[i] = min(xi[i], 0.0)
    rows, L3 = g.constraints, g.L[16:23]
    for j in range(g.n_constraints):
        slack = -rows[j, 7]
        for i in range(7):
            slack += rows[j, i] * xi[WUH.start + i]
        if not slack < 0.0:
            continue        # the constraint holds (or NaN): its norm's 7 divisions, a step, are saved
        norm = 0.0
        for i in range(7):
            norm += rows[j, i] * rows[j, i] / L3[i]
        if norm > 0.0:
            for i in range(7):
                xi[WUH.start + i] -= slack * rows[j, i] / L3[i] / norm


def modular_gains(rate_hz: float, noise_deg: float = 0.0, control_power=None, rate_limits_rad_s=None,
                  share: float = 0.5, gearing: float = GEARING) -> dict:
    """The backstepping gains of the least-squares (modular) law at a loop rate of ``rate_hz``.

    Without a design noise (``noise_deg = 0``) the gains follow each channel's control power
    ``control_power`` (3,): |l_delta_a|, |m_delta_e|, |n_delta_r| (rad/s^2 per rad), by output
    (phi, alpha|theta, beta) and body rate (p, q, r). At high frequency an output error e_i asks
    for about ``c22_i (c11_i + K0_i) e_i / b_i`` of its surface; the rule holds that to ``gearing``
    (rad of surface per rad of error, 8 by default) with equal bandwidths in the two loops:
    ``c22_i = c11_i + K0_i = w_i = min(sqrt(gearing b_i), 0.15 rate_hz)``, split ``c11 : K0 = 1 : 4``.
    The cap keeps the fastest poles (rad/s) at a seventh of the sample rate (Hz) or less, where a
    sampled and held law loses little phase. Sideslip, whose surface is the weakest (the F-16's
    rudder: 3 per rad s^2, w 4.9 rad/s) and whose error a crosswind steps, takes a nonlinear output
    loop instead (:func:`_sigma`): its rate loop ``c22 = min(15, 0.15 rate_hz, sqrt(55 b))``
    (:data:`SIDESLIP_GEARING`), beyond the knee (``s`` of 0.1 deg) ``c11_large + K0 = min(gearing b
    / c22, c22)`` (the same gearing, split 1 : 4), below it ``c11 = c22``: calm-air sideslip tracks
    with the high gain (f16-fig1 at 100 Hz from 10 %: beta e_max 0.015 deg against 0.26 with the
    linear rule) while a crosswind's 1.8 deg step meets the gearing. Below the knee the rudder is
    geared at about ``c22^2 / b``, 55 rad per rad at most (the F-16: c22 12.9 rad/s at 100 Hz and 1
    kHz, 7.5 at 50 Hz). Before, at a fixed 15 rad/s (75 on the F-16; 179-445 on the F-80C's,
    Concorde's and T-38's weaker rudders, 1.26 and 1.22 per rad s^2 and 0.51 per unit of the T-38's
    normalised one), turbulence held the rudder at its rate limit most of the time, and its roll
    coupling was the roll error's source: the F-16 in light turbulence at 100 Hz, the rudder at its
    rate limit 61-68 % of the steps (median of 10 seeds), 52-56 % at 55, 43-45 % at 40, 27-30 % at
    20; the three weaker rudders 70-90 %. Measured on JSBSim, the gearing 75 -> 55 -> 40, p95 (deg)
    over ``scripts/law_comparison.toml``'s 418 least-squares flights (20 turbulence seeds, with
    noise 4 draws): f16-fig1's roll in light turbulence with noise 0.37 -> 0.23 -> 0.18, moderate
    0.41 -> 0.23 -> 0.21, every disturbance together 0.47 -> 0.35 -> 0.34; paper-fig3's roll in
    light turbulence 0.70 -> 0.57 -> 0.47, moderate 1.8 -> 1.5 -> 1.6, every disturbance 3.1 -> 2.8
    -> 2.8, light turbulence with noise 0.79 -> 0.78 -> 0.78 (one of its 80 flights 1.02 deg at 55).
    What it costs is sideslip: the gust 0.60 -> 0.64 -> 0.67 (f16-fig1) and 1.0 -> 1.1 -> 1.1,
    f16-fig1's moderate 0.88 -> 0.91 -> 0.96, calm paper-fig3 at 1 kHz 0.0055 -> 0.0060 -> 0.0066
    (the paper's e_m 0.0074; at 20 0.0081, past it); the control derivatives at 3 s moved by half a
    point at most. On the weaker rudders (``scripts/fleet_turbulence.toml``, each onboarded
    aircraft's fig1 at FC1 and fig3 at FC2 at 100 Hz, roll p95 in light turbulence with noise): the
    T-38 1.6 -> 0.13 and 1.4 -> 0.43, the F-80C 1.8 -> 0.18 and 2.5 -> 0.19, the Concorde 1.5 ->
    0.16 and 3.3 -> 0.49 over 80 flights a cell (the Concorde's fig3 in moderate turbulence 5.3 ->
    0.77), on their maneuvers onboarded again, which the calmer sideslip loop slowed (the T-38's
    four, to 0.48-0.64 of the paper's poles, and the F-80C's fig3 at FC2) so that they fly within
    e_m.
    The knee narrows by ``s_knee_noise_sigmas`` (:data:`KNEE_NOISE_SIGMAS`, 1) standard deviations
    of the sideslip's measurement noise as the law reads it (:func:`_noise_into`): under the issue's
    0.05 deg it halves, in calm air it stays (the noise read under 0.001 deg). Within the noise the
    high gain cannot tell an error from the noise; it only chased it, and the rudder's chatter
    rolled the aircraft. Measured on JSBSim (``scripts/law_comparison.toml``'s 418 least-squares
    flights, p95 e_max in deg, knee kept -> narrowed): f16-fig1's roll with the issue's noise and
    delay 0.20 -> 0.15 (sideslip 0.097 -> 0.082), in light turbulence with them 0.23 -> 0.16, in
    moderate turbulence 0.24 -> 0.16, with every disturbance 0.35 -> 0.31; paper-fig3's roll in
    light turbulence with noise 0.78 -> 0.66 and alpha 0.13 -> 0.10, in light turbulence 0.57 ->
    0.44, in moderate 1.5 -> 1.3; the rudder at its rate limit (median share of the steps) 79 -> 72
    % and 73 -> 63 % in light turbulence with noise, 55 -> 44 % in f16-fig1's moderate turbulence
    (the turbulence's own fast sideslip reads as noise: 0.013-0.025 deg at 20,000 ft, 0.02-0.12 at
    sea level). What it costs is f16-fig1's sideslip in turbulence: light 0.37 -> 0.39, with noise
    0.40 -> 0.45 (the issue's 0.5), moderate 0.90 -> 1.0; and a crosswind's onset, a step of
    sideslip, reads as noise for a moment (f16-fig1's roll 0.14 -> 0.16). At two standard
    deviations (the knee gone under the issue's noise) the rudder's shares fell further, to 62 and
    57 %, f16-fig1's roll with noise to 0.13, but its sideslip rose to 0.48 (2 of the 80 flights
    past 0.5) and on the onboarded fleet's fig1 at 20,000 ft by up to 33 % (the F-15's 0.49 ->
    0.65; at one, 0.54). Calm air flies as before at 1 kHz and 100 Hz.
    A state estimator stands between the sensors and the controller (``ls_observer_k_min``,
    :data:`OBSERVER_K_MIN`, 0.2; :func:`_posterior`): each state the model's prediction corrected by
    ``max(0.2, 1 - R / S)`` of the sample's innovation, 1 where the sensors are clean. Measured on
    JSBSim at 100 Hz from 10 % (light turbulence with the issue's noise and delay, 10 seeds at one
    noise draw, p95; the surfaces' median rate-limit shares): f16-fig1 roll 0.165 -> 0.127, alpha
    0.424 -> 0.409, sideslip 0.468 -> 0.448, the aileron, rudder and elevator at their rate limits
    55, 72, 64 -> 42, 65, 55 %; paper-fig3 roll 0.19 -> 0.153, alpha 0.111 -> 0.090, sideslip 1.006
    -> 1.012, 57, 61, 54 -> 44, 53, 34 %; calm air, the crosswind and the gust as before (to the
    third digit). A fixed gain of 0.3 took a little more noise off (the rudder 62 and 49 %) but
    raised calm air's roll error by half on f16-fig1 (0.025 against 0.017 deg) and doubled it on
    paper-fig3 (0.052 against 0.025): where the sensors are clean the early, wrong model's
    prediction then weighs. The least gain at 0.1 or 0.05 moves nothing, 1 - R / S being above it.
    The sideslip loop gives back the damping its cancellation of ``y_beta_hat beta`` takes
    (``ls_keep_damping``, on). y_beta stays Eq. 21's, which from the paper's start leaves it near 0,
    so the 10 % start kept the airframe's sideslip damping (y_beta -0.49 /s at FC2) and the
    identified start cancelled it. Measured on JSBSim (``scripts/better_knowledge.toml``, 836
    flights), the identified start against the 10 % start: the sideslip's flight-against-flight
    median ratios over the disturbed rows fell from up to 1.046 to at most 1.011, and paper-fig3's p95
    in light turbulence with noise from 1.031 to 0.970 (moderate 1.073 -> 1.005, f16-fig1's moderate
    1.022 -> 0.987); 13 of the 60 figures worse, against 16. What it costs is the identified start's
    roll in paper-fig3's crosswind, 0.028 -> 0.041 deg (the 10 % start's 0.022). The 10 % start flies
    as before. Given back on alpha too (z_alpha's, which both starts learn), f16-fig1's moderate
    turbulence from 10 % rolled 0.25 deg against 0.17, alpha 0.95 against 0.82: not taken.
    Roll and pitch keep the linear loop: the same knee there cost more under the issue's sensor
    noise than it gained (measured at 100 Hz: f16-fig1 in light turbulence with noise and delay,
    roll e_max 0.5-1.2 deg against 0.14-0.39; a pitch knee (c11 12) diverged).
    The residual is cancelled at ``ls_residual_wn = min(50, 0.4 rate_hz)`` rad/s (one Euler step of
    the law moves its filters by at most 0.4 of their gap), on filters of its own: the identifier's
    stays at 10 rad/s, which learns faster. The output equations' residuals (cancelled by
    :func:`jsbadapt.case.law_for`: ``ls_output_residual`` (1, 1)) are estimated
    at ``min(10, 0.1 rate_hz)`` rad/s and cancelled within
    :data:`OUTPUT_RESIDUAL_MAX_DEG_S`, 1 deg/s of alpha_dot and 0.2 of beta_dot. Sideslip's:
    f16-fig1's roll reversal needs up to
    0.27 deg/s in calm air, and through the rate loop the bound asks for at most ``c22 0.2 deg/s /
    b`` (1 deg) of rudder, so turbulence's sideslip rates, which the bound clips, move the rudder
    little. Measured on JSBSim (law_comparison.toml's 172 least-squares flights): bounded at 0.3
    deg/s one of the 20 flights with every disturbance together diverged (B singular at 9.5 s); at
    1.5 deg/s (what the knee's high gain supplies) 6 of them, 1 of 20 in moderate turbulence and 1
    of 20 in light turbulence with noise. Alpha's: unbounded it halved f16-fig1's alpha e_max in
    calm air (0.019 deg against 0.041) but 6 of 20 flights with every disturbance and 5 of 20 in
    moderate turbulence diverged; within 1 deg/s (about 0.7 deg of the F-16's elevator through the
    rate loop) none of the 172 diverge, f16-fig1's calm alpha is 0.026 deg at 1 kHz, and the T-38's
    fig1 at FC1 0.088 deg against 0.30 (0.27 within 0.2 deg/s). On the F-16 (FC1 control power) at
    100 Hz and 1 kHz:
    roll w 12.8, pitch 11.2 rad/s, sideslip c22 12.9, c11 12.9 below the knee, c11_large + K0 1.9
    beyond it; at 50 Hz roll and pitch 7.5, sideslip c22 7.5, c11_large + K0 3.2. Beyond the knee
    the 1.8 deg of sideslip a 30 ft/s crosswind makes at FC1 asks for about 15 deg of the 30 deg
    rudder, where the paper's gains ask for hundreds (measured on JSBSim: the earlier rule, c11 5, K0 20, c22 15 in
    every channel, diverged in that crosswind, in light turbulence and under 0.05 deg of noise;
    frozen at the identified estimates too, so the limit was the gain against the actuators). The
    precision the lower gains give up is the learned model's to supply (``ls_residual``).

    Both rules hedge the law against the surfaces' travel (``ls_hedge_wn``, :func:`_hedge_into`) at
    ``k_h = HEDGE_SHARE c22`` per channel (0.3: 3.8, 3.4, 4.5 rad/s on the F-16): measured on JSBSim
    at sea level in moderate turbulence (paper-fig3 at 100 Hz, the four seeds the unhedged law lost),
    0.1, 0.3, 0.6 and 1.0 of c22 flew all four with roll e_max 2.2-6.6, 2.3-5.6, 8.8-16 and 18-27 deg:
    the error the limits made comes back to a loop whose surfaces are still at their stops if it
    comes back fast.
    The control-power rule's hedge counts the aileron's rate limit too (``ls_hedge_rate``,
    :data:`HEDGE_RATE_SURFACES`): at sea level in moderate turbulence the roll loop, at its gearing
    of 8, asks the 80 deg/s aileron for a +-15 deg swing at about 1.3 Hz, the surface moves as a
    triangle behind the command, and the roll error swings by up to 5 deg for seconds, where
    cancelling the turbulence's rolling moment up to 3 Hz needs 4.3 deg of aileron at 46 deg/s
    (p95; ``python scripts/turbulence_bound.py --turbulence moderate``). Measured on JSBSim (the
    172 least-squares flights of ``scripts/law_comparison.toml``): paper-fig3's moderate turbulence
    roll p95 5.3 -> 2.0 deg and every disturbance together 6.8 -> 2.9, light turbulence 0.91 ->
    0.77; light turbulence with noise 0.91 -> 0.97 (sensor seeds 0-3: 0.83-1.02 -> 0.91-1.05),
    calm paper-fig3 at 100 Hz 0.022 -> 0.032, f16-fig1's moderate turbulence 0.39 -> 0.45. All
    three surfaces' rates (``ls_hedge_rate = true``) cost more where the sensors' noise keeps the
    rudder and elevator at their rate limits (light turbulence with noise 1.11, f16-fig1 with
    every disturbance 1.01 against 0.45).

    Neither rule holds the identifier's roll damping at or below zero (``ls_damping_bound``, off):
    in turbulence the first samples carry it past (paper-fig3 at sea level in moderate turbulence,
    seed 19: l_p's estimate +14.8 in the first second, a destabilising roll damping), and held
    there the campaign's moderate turbulence roll p95 falls from 2.0 to 1.7 deg and light
    turbulence from 0.77 to 0.65, but over four sensor seeds (0-3, the 80 flights of light
    turbulence with noise) its roll p95 rises from 0.99 to 1.01 (1.02 to 1.13 without the rate
    hedge), and with every disturbance together at sensor seeds 2-5 from 2.6 to 3.0: the campaign's
    one sensor seed had shown 0.97 -> 0.84. m_q and n_r held too moved paper-fig3's n_delta_a at 3 s
    from -19 to -23 % (the issue's 20 %), and m_q held at zero diverged the flight from the
    identified estimates under the first gains (``tests/test_modular.py``: the high-passed fit
    takes m_q to +1.4 there, Eq. 28's misfit).

    With a design noise ``noise_deg`` (the standard deviation of the measured angles, deg) the gains
    follow the sensors and the actuators, channel by channel: white angle noise sigma moves the
    commanded deflection of channel i by about ``(c11_i + K0_i) c22 sigma / b_i`` each sample
    (``b_i`` its control power), and the actuator moves ``R_i / rate_hz`` (``rate_limits_rad_s``
    (3,): aileron, rudder, elevator). Keeping that to ``share`` of a sample's travel gives
    ``c11_i + K0_i = min(5 + min(20, rate_hz / 5), share R_i b_i / (sigma c22 rate_hz))``, split
    1 : 4 as above, with ``c22 = min(8, 0.15 rate_hz)``. On the F-16 at 100 Hz and 0.05 deg: roll (4, 16), pitch
    (2.4, 9.6), sideslip (0.9, 3.6).
    """
    if not (math.isfinite(noise_deg) and noise_deg >= 0):
        raise InputError(f"the design noise must be a non-negative number of deg, got {noise_deg!r}")
    if control_power is None or np.shape(control_power) != (3,):
        raise InputError("the least-squares law's gains need the control power of roll, pitch and yaw (3 values)")
    b = np.abs(np.asarray(control_power, float))
    if not np.all(np.isfinite(b) & (b > 0)):
        raise InputError(f"the least-squares law's gains need a nonzero control power of roll, pitch and yaw, got {b.tolist()}")
    if noise_deg <= 0:
        w = np.minimum(np.sqrt(gearing * b), 0.15 * rate_hz)
        c11, K0, c22 = w / 5.0, 4.0 * w / 5.0, w.copy()
        # sideslip: the rate loop at SIDESLIP_RATE_LOOP, or slower where the rudder is weak
        # (SIDESLIP_GEARING), the output loop's large-error gain holding the gearing, its
        # small-error gain the rate loop's, below the knee
        c22[2] = min(SIDESLIP_RATE_LOOP, 0.15 * rate_hz, math.sqrt(SIDESLIP_GEARING * b[2]))
        total = min(gearing * b[2] / c22[2], c22[2])
        large = c11.copy()
        c11[2], large[2], K0[2] = c22[2], total / 5.0, 4.0 * total / 5.0
        return {"c11": c11.tolist(), "c11_large": large.tolist(), "K0": K0.tolist(), "c22": c22.tolist(),
                "s_knee_deg": [0.0, 0.0, SIDESLIP_KNEE_DEG], "s_knee_noise_sigmas": KNEE_NOISE_SIGMAS,
                "ls_observer_k_min": OBSERVER_K_MIN, "ls_keep_damping": True,
                "ls_residual_wn": min(RESIDUAL_WN, 0.4 * rate_hz),
                "ls_output_residual_wn": min(OUTPUT_RESIDUAL_WN, 0.1 * rate_hz),
                "ls_output_residual_max_deg_s": list(OUTPUT_RESIDUAL_MAX_DEG_S),
                "ls_hedge_wn": (HEDGE_SHARE * c22).tolist(), "ls_hedge_rate": list(HEDGE_RATE_SURFACES)}
    R = np.asarray(rate_limits_rad_s, float)[[0, 2, 1]]     # roll by aileron, pitch by elevator, yaw by rudder
    c22 = min(8.0, 0.15 * rate_hz)
    total = np.minimum(5.0 + min(20.0, rate_hz / 5.0), share * R * b / (math.radians(noise_deg) * c22 * rate_hz))
    return {"c11": (total / 5.0).tolist(), "K0": (4.0 * total / 5.0).tolist(), "c22": c22,
            "ls_hedge_wn": HEDGE_SHARE * c22}


def identification_input(rate_hz: float, rate_limits_rad_s, control_power=None) -> dict:
    """The identification input's options at a loop rate of ``rate_hz`` (``rate_limits_rad_s`` (3,):
    aileron, rudder, elevator; ``control_power`` (3,) as :func:`modular_gains` takes it: |l_delta_a|,
    |m_delta_e|, |n_delta_r|, per rad s^2 of surface), or ``{}`` where the rate is too low for it.

    Above the loop's bandwidth (12-15 rad/s, about 2 Hz) the law fights an input less and the
    outputs answer it as 1/omega^2, the rates (what the identifier fits) as 1/omega: one frequency,
    ``IDENTIFICATION_HZ`` (9 Hz, 57 rad/s), the aileron's sine and the rudder's cosine (orthogonal
    over a period, so the identifier tells the two lateral surfaces apart at one frequency) and the
    elevator's sine; each amplitude ``IDENTIFICATION_RATE_SHARE R_i / (2 pi f)`` (0.9 of its rate
    limit R_i: on the F-16 1.27, 1.91, 0.95 deg), windowed over the first ``IDENTIFICATION_S`` s;
    where ``control_power`` b_i makes that move its output by more than
    :data:`IDENTIFICATION_RESPONSE_DEG` (the output answers about ``b_i A_i / (2 pi f)^2``), the
    amplitude that moves it by that much: the A-4's rudder (n_delta_r 19.7 per rad s^2 at FC1,
    the F-16's 3.0), at 0.9 of its rate limit 2.13 deg, moved its sideslip by 0.013 deg, the
    paper's whole e_m (measured: the A-4's four maneuvers from 10 % at 0.013-0.020 deg of
    sideslip e_max, at the capped 0.32 deg 0.0003-0.0012).
    The moments' identifier with it (z_alpha's keeps its own settings: :func:`_ls_w1_into`): its
    high-pass at ``IDENTIFICATION_HIGHPASS`` (20 rad/s: the slow
    maneuver, where Eq. 28's misfit biases the directions elevator, alpha and pitch rate share,
    weighs less against the input), ``ls_p0`` ``IDENTIFICATION_P0`` (1e10: a degree of input through
    1/(s + 10) at 57 rad/s is a regressor of 3e-4, so 3 s of it is information of about 1e-7, and at
    1e8 the prior 1/P0 still weighed against it) and ``ls_kappa``
    ``IDENTIFICATION_KAPPA`` (0.04 s in roll, 0.02 in pitch and yaw), its ``ls_pmax`` 11 P0 (the
    ceiling of tr P, which the forgetting term ``beta (1 - tr P / pmax)`` needs above the roll
    axis's starting trace, 9 P0; any value above that serves, and with the forgetting off, as by
    default, it does not act: 11 is the law's default ratio, 1.1e9 to its P0 of 1e8, kept). The
    priors' covariances are absolute, not shares of ``ls_p0``: a law file that sets its own
    ``ls_p0`` with the input sets them too, or they keep the rule's. Measured on JSBSim (f16-fig1,
    paper-fig3 from 10 %): at P0 1e8 and kappa 0.05 m_delta_e stayed 25-28 % off at 1 kHz; at P0 1e10
    with the high-pass at 1 rad/s one flight in light turbulence with noise diverged. Roll's 0.04:
    at sea level in light turbulence the first samples, fewer than the roll axis's nine parameters,
    fit the turbulence's moment (paper-fig3, seed 18: l_p +28, l_q -38 and l_delta_a 1.5 times its
    value by 0.4 s, the roll error's peak); at 0.02 in every axis its roll e_max p95 with the issue's
    noise and delay was 0.99 deg over sensor seeds 0-3 (80 flights), at 0.04 in roll 0.78, at 0.04 or
    0.05 in all three 0.83 and 0.81, but m_delta_e then missed the 20 % learning target by 3 s
    (paper-fig3 at 1 kHz: -20.1 and -21.4 %, -15.4 % at 0.02). The two derivatives the input does not
    excite, l_alpha_delta_a and n_alpha_delta_a (their regressor's part not along the aileron's is
    3-6 % of it: the information on them by 3 s, from the covariance at 1e10, 4e-11 to 9e-10 against
    the aileron's 3e-7 to 1e-6, about the prior 1/P0 at 1e10 and under a tenth of it at 1e8), keep the
    law's P0 (``ls_alpha_p0``), so that they stay near
    their start rather than follow the misfit: at 1e10 it drove n_alpha_delta_a to -2 to +3
    times the identified value and, through their covariance's correlation (-0.85), n_delta_a with
    it (paper-fig3 at 1 kHz -37 % at 3 s; -20 % held). l_beta, l_delta_r and n_beta start at
    ``IDENTIFICATION_BETA_P0`` (1e9, a tenth of the others'): a crosswind's or a gust's sideslip and
    the rudder's answer to it step together, so through the filter their columns are one direction
    in the first samples, and at 1e10 those samples split the moment between them at random
    (paper-fig3 at sea level, light turbulence with noise, seed 5: l_delta_r from 0.57 to 28.7, its
    ceiling, in the third sample). At 1e9 the data separate them before the estimates commit, and the
    identification input's 3 s still override the prior (l_delta_r at 3 s within 1 % of where 1e10
    takes it). Measured on JSBSim (paper-fig3 at FC2, 100 Hz, light turbulence with the issue's
    noise and 10 ms delay, 20 seeds, sensor seeds 0 and 1): roll e_max p95 1.25 and 1.76 deg at 1e10
    for all, 0.83 and 0.91 with these three at 1e9; l_delta_r alone 1.09 and 1.04, l_beta and n_beta
    alone 1.21 and 1.11; n_delta_a too 0.86 and 0.93, but n_delta_a's estimate at 3 s then misses
    the 20 % learning target (-20.8 % in paper-fig3 at 1 kHz). n_delta_a and n_delta_r start at
    ``IDENTIFICATION_YAW_CONTROL_P0`` (3e9): with n_beta's prior and theirs at 1e10, a crosswind's
    sideslip step at the start (its yaw moment, with the rudder answering it) is theirs in the first
    samples: f16-fig1 at FC1, 100 Hz, with every disturbance together (turbulence seed 16, sensor
    seed 0), n_delta_r at Remark 1's floor (0.05 of its value) and n_delta_a 4 times its value by
    0.1 s, so the law yawed with the aileron and rolled with the rudder (24 deg): roll e_max 3.1 deg.
    Measured (20 seeds at each of sensor seeds 0-3): that case's roll p95 at sensor seed 0 2.9 deg
    at 1e10, 1.65 with n_delta_r alone at 1e9, 0.47 with both at 3e9 (0.41-0.48 at seeds 1-3, as
    before); paper-fig3's light turbulence with noise 0.78 -> 0.79 over the 80 flights, its every
    disturbance together 2.97 -> 3.05; at 1e9 both, n_delta_a missed the learning target (-20.8 %
    at 3 s, paper-fig3 at 1 kHz; -19.9 at 3e9 as at 1e10). At least ``IDENTIFICATION_SAMPLES``
    (11) loop samples a period: from 99 Hz at 9 Hz; below, down to ``IDENTIFICATION_MIN_RATE_HZ``
    (50 Hz), at ``rate_hz / 11``, the amplitudes by the same rule at that frequency (where the
    response bound then holds them, each output moves by its bound: at 50 Hz on the F-16 the roll
    4.8 and alpha 3.5 times what 9 Hz moves them); none below. The default law flies it from 99 Hz
    only (:data:`jsbadapt.case.IDENTIFICATION_INPUT_FROM_HZ`; at 50 Hz, measured in
    docs/least-squares-law.md, it learns the five within 20 % by 3 s but costs under noise)."""
    if rate_hz < IDENTIFICATION_MIN_RATE_HZ:
        return {}
    f = min(IDENTIFICATION_HZ, rate_hz / IDENTIFICATION_SAMPLES)
    w = 2.0 * math.pi * f
    amp = IDENTIFICATION_RATE_SHARE * np.degrees(np.asarray(rate_limits_rad_s, float)) / w
    if control_power is not None:
        b = np.abs(np.asarray(control_power, float))[[0, 2, 1]]     # aileron rolls, rudder yaws, elevator pitches
        response = np.asarray(IDENTIFICATION_RESPONSE_DEG)[[0, 2, 1]]
        amp = np.minimum(amp, np.divide(response * w * w, b, out=np.full(3, np.inf), where=b > 0))
    return {"excitation_deg": amp.tolist(), "excitation_hz": (f, f, f), "excitation_s": IDENTIFICATION_S,
            "ls_highpass": IDENTIFICATION_HIGHPASS, "ls_p0": IDENTIFICATION_P0, "ls_alpha_p0": LawConfig.ls_p0,
            "ls_beta_p0": IDENTIFICATION_BETA_P0, "ls_yaw_control_p0": IDENTIFICATION_YAW_CONTROL_P0,
            "ls_pmax": 11.0 * IDENTIFICATION_P0, "ls_kappa": list(IDENTIFICATION_KAPPA)}


def control_constraints(signs: dict, alpha_envelope_rad: tuple[float, float], wu_reference: np.ndarray,
                        margin: float = 0.05, ceiling: float = 5.0) -> np.ndarray:
    """Constraint rows (m, 8) that keep ``Dh`` invertible by construction (Remark 1).

    ``signs`` gives the known sign (+1 or -1) of ``l_delta_a``, ``l_delta_r``, ``m_delta_e``,
    ``n_delta_a`` and ``n_delta_r``; ``l_delta_a`` and ``n_delta_a`` hold it with their alpha terms
    (``l_delta_a + l_alpha_delta_a dalpha``) at both ends of the envelope, so over all of it.
    ``m_delta_e``, ``n_delta_r`` and the effective ``l_delta_a`` stay at least ``margin`` times their
    reference magnitude from zero; ``l_delta_r`` and the effective ``n_delta_a`` may reach zero; every
    control estimate stays within ``ceiling`` times its reference magnitude, which bounds the
    conditioning of ``Dh`` as well as its determinant.
    ``det Dh = -m_delta_e (l_a n_delta_r - l_delta_r n_a)``: the signs must make the two products
    of the bracket of opposite sign, or the set would hold a singular Dh. A cross derivative
    (``l_delta_r``, ``n_delta_a``) whose sign is not known is left out of ``signs`` (or None): its
    sign rows are, so Dh's invertibility is then by construction in pitch only, the roll-yaw
    bracket's cross product bounded by the ceilings (the F-15's n_delta_a, poorly identified: its
    m_delta_e estimate, unheld, crossed zero along f15's fig1 at FC2).
    """
    need = ("l_delta_a", "m_delta_e", "n_delta_r")
    missing = [n for n in need if signs.get(n) is None]
    if missing:
        raise InputError(f"control signs: missing {missing[0]!r}")
    sg = {n: int(signs[n]) for n in need + ("l_delta_r", "n_delta_a") if signs.get(n) is not None}
    if any(v not in (1, -1) for v in sg.values()):
        raise InputError("control signs are +1 or -1")
    if len(sg) == 5 and sg["l_delta_a"] * sg["n_delta_r"] != -sg["l_delta_r"] * sg["n_delta_a"]:
        raise InputError("control signs: l_delta_a n_delta_r and l_delta_r n_delta_a have the same sign, "
                         "so the constrained set holds a singular Dh")
    idx = {n: i for i, n in enumerate(WU_NAMES)}
    ref = np.abs(np.asarray(wu_reference, float))
    rows = []

    def row(coefs: dict, bound: float) -> None:
        r = np.zeros(8)
        for name, c in coefs.items():
            r[idx[name]] = c
        r[7] = bound
        rows.append(r)

    for name, alpha_term, strict in (("l_delta_a", "l_alpha_delta_a", True), ("n_delta_a", "n_alpha_delta_a", False)):
        for dal in alpha_envelope_rad if name in sg else ():
            row({name: sg[name], alpha_term: sg[name] * dal}, margin * ref[idx[name]] if strict else 0.0)
    if "l_delta_r" in sg:
        row({"l_delta_r": sg["l_delta_r"]}, 0.0)
    for name in ("m_delta_e", "n_delta_r"):
        row({name: sg[name]}, margin * ref[idx[name]])
    for name in WU_NAMES:      # |estimate| <= ceiling x |reference|
        row({name: 1.0}, -ceiling * ref[idx[name]])
        row({name: -1.0}, -ceiling * ref[idx[name]])
    return np.array(rows)


def dh_ratio_floor(signs: dict, alpha_envelope_rad: tuple[float, float], wu_reference: np.ndarray,
                   margin: float = 0.05, ceiling: float = 5.0) -> float:
    """The least Hadamard ratio of Dh over :func:`control_constraints`' set (same arguments), or 0
    where a cross derivative's sign is not known (the set then holds a singular Dh).

    Dh's pitch row (0, m_delta_e, 0) is orthogonal to the others, so its ratio is the roll-yaw
    block's, ``|l_a n_delta_r - l_delta_r n_a| / (|(l_a, l_delta_r)| |(n_a, n_delta_r)|)``, with
    ``l_a`` and ``n_a`` the aileron's effective derivatives at an angle of attack. With the signs
    the set holds, that is ``(a d + b c) / (|(a, b)| |(d, c)|)`` in the magnitudes ``a = |l_a|``,
    ``b = |l_delta_r|``, ``c = |n_a|``, ``d = |n_delta_r|``: the cosine of the angle between two
    vectors of the first quadrant, least when one lies on its axis and the other is turned by the most
    the set lets it, ``atan(b_max / a_min)`` or ``atan(c_max / d_min)``. ``a_min`` and ``d_min``
    are ``margin`` of their references, ``b_max`` ``ceiling`` of its, ``c_max`` n_delta_a's and
    n_alpha_delta_a's ceilings at the envelope's widest dalpha. On the F-16 (FC1 reference) 0.016:
    the set admits a Dh far nearer singular than ``singular_tol``'s 0.1."""
    if any(signs.get(n) is None for n in ("l_delta_a", "l_delta_r", "n_delta_a", "n_delta_r")):
        return 0.0
    idx = {n: i for i, n in enumerate(WU_NAMES)}
    ref = np.abs(np.asarray(wu_reference, float))
    wide = max(abs(a) for a in alpha_envelope_rad)
    turn_roll = ceiling * ref[idx["l_delta_r"]] / (margin * ref[idx["l_delta_a"]])
    turn_yaw = ceiling * (ref[idx["n_delta_a"]] + ref[idx["n_alpha_delta_a"]] * wide) / (margin * ref[idx["n_delta_r"]])
    return 1.0 / math.sqrt(1.0 + max(turn_roll, turn_yaw) ** 2)


def law(x: np.ndarray, xi: np.ndarray, command: np.ndarray, out: OutputSet, k: Known,
        cfg: LawConfig) -> LawOutput:
    """One evaluation of the law; raises :class:`SingularityError` if B or Dh cannot be inverted."""
    status, ratio, *arrays = law_kernel(x, xi, command, out.id, k, cfg.gains)
    if status == 3:
        raise FloatingPointError("non-finite state or estimate")
    if status:
        raise SingularityError("B" if status == 1 else "Dh", ratio, cfg.guard(status))
    return LawOutput(*arrays)
