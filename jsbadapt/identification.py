"""Identification of the Eq. 28 parameters by linear least squares.

States are sampled around the maneuver envelope and each is *evaluated*, not flown: the
evaluator returns the angular accelerations and the rates of alpha and beta the plant has
there. For JSBSim (:class:`JSBSimEvaluator`) the pass-through aircraft is trimmed, then each
sample is set through the ``ic/`` properties and ``run_ic()`` (integration suspended) fills
``accelerations/*dot`` and ``aero/alphadot``, ``aero/betadot``. The evaluated aircraft has no surface rate limits, so each
sampled deflection is reached at once; the fit uses the deflections JSBSim reports.
The regressors are those of :mod:`jsbadapt.model`, so a surrogate evaluated as a plant is
recovered exactly (:class:`SurrogateEvaluator`).
"""

from __future__ import annotations

import math

import numpy as np

from . import model
from .schemas import IdentificationEnvelope as Envelope
from .params import (FlightCondition, Known, ParameterSet, known, PLANT_ONLY_NAMES, W1_NAMES, WP_NAMES,
                     WQ_NAMES, WR_NAMES, WU_NAMES)

EQUATIONS = ("pdot", "qdot", "rdot", "alphadot", "betadot")
# a parameter whose relative standard error exceeds this is reported as poorly excited
POORLY_EXCITED = 0.1


def sample_states(n: int, k: Known, limits: np.ndarray, trim_u: np.ndarray, seed: int = 0,
                  env: Envelope = Envelope()) -> tuple[np.ndarray, np.ndarray]:
    """``n`` random states (n, 7) and deflections from trim (n, 3), uniform over ``env`` and the
    surfaces' ``limits`` (2, 3): lower and upper, in the surfaces' units."""
    rng = np.random.default_rng(seed)
    d = np.radians
    x = np.column_stack([
        rng.uniform(-d(env.p_deg_s), d(env.p_deg_s), n),
        rng.uniform(-d(env.q_deg_s), d(env.q_deg_s), n),
        rng.uniform(-d(env.r_deg_s), d(env.r_deg_s), n),
        k.alpha0 + rng.uniform(d(env.alpha_deg[0]), d(env.alpha_deg[1]), n),
        rng.uniform(-d(env.beta_deg), d(env.beta_deg), n),
        rng.uniform(-d(env.phi_deg), d(env.phi_deg), n),
        rng.uniform(d(env.theta_deg[0]), d(env.theta_deg[1]), n),
    ])
    lower, upper = limits
    # about the middle of the range: for symmetric limits, exactly uniform(-1, 1) x limit
    deflection = 0.5 * (upper + lower) + rng.uniform(-1.0, 1.0, (n, 3)) * (0.5 * (upper - lower))
    return x, deflection - trim_u


def regressors(x: np.ndarray, u: np.ndarray, k: Known) -> tuple[list, np.ndarray]:
    """Per equation, the regressor matrix of its unknowns, and the known part of each rate (n, 5)."""
    blocks = [(slice(0, 6), slice(0, 3)), (slice(6, 9), slice(3, 4)), (slice(9, 14), slice(4, 7))]
    X = [[] for _ in EQUATIONS]
    known = np.empty((len(x), 5))
    for j, (xj, uj) in enumerate(zip(x, u)):
        p1, pu, f1 = model.psi1(xj, k), model.Psi_u(xj, uj, k), model.F1(xj, k)
        for i, (wb, ub) in enumerate(blocks):
            X[i].append(np.concatenate([p1[i, wb], pu[i, ub]]))
        X[3].append([f1[0, 0], uj[2]])                 # z_alpha, z_delta_e
        X[4].append([f1[1, 1], uj[0], uj[1]])          # y_beta, y_delta_a, y_delta_r
        known[j, 0:3] = model.psi0(xj, k)
        known[j, 3:5] = model.F0(xj, k)[0:2]
    return [np.array(a) for a in X], known


def fit(x: np.ndarray, u: np.ndarray, rates: np.ndarray, k: Known) -> tuple[dict, dict]:
    """Least-squares fit of every Eq. 28 parameter.

    ``x`` (n, 7), ``u`` (n, 3) deflections from trim (rad), ``rates`` (n, 5) measured
    (pdot, qdot, rdot, alphadot, betadot). Returns the parameter values by name and the fit
    quality: per equation R^2 and relative RMS residual of the measured rate, and per parameter
    its relative standard error (large: poorly excited).
    """
    X, known = regressors(x, u, k)
    names = [WP_NAMES + WU_NAMES[0:3], WQ_NAMES + WU_NAMES[3:4], WR_NAMES + WU_NAMES[4:7],
             (W1_NAMES[0], PLANT_ONLY_NAMES[2]), (W1_NAMES[1],) + PLANT_ONLY_NAMES[0:2]]
    values, quality = {}, {"equations": {}, "rel_std_error": {}}
    for i, eq in enumerate(EQUATIONS):
        target = rates[:, i] - known[:, i]
        coef, *_ = np.linalg.lstsq(X[i], target, rcond=None)
        resid = target - X[i] @ coef
        measured = rates[:, i]
        ss_tot = np.sum((measured - measured.mean()) ** 2)
        dof = max(len(target) - len(coef), 1)
        cov = (resid @ resid / dof) * np.linalg.pinv(X[i].T @ X[i])
        quality["equations"][eq] = {
            "R2": float(1.0 - resid @ resid / ss_tot) if ss_tot > 0 else 1.0,
            "rel_rms_residual": float(np.sqrt(np.mean(resid ** 2)) / max(np.sqrt(np.mean(measured ** 2)), 1e-300)),
        }
        for name, c, var in zip(names[i], coef, np.diag(cov)):
            values[name] = float(c)
            quality["rel_std_error"][name] = float(np.sqrt(max(var, 0.0)) / abs(c)) if c != 0 else float("inf")
    return values, quality


def parameter_set(values: dict, fc: FlightCondition, inertia, trim_u_deg, throttle: float,
                  identification: dict) -> ParameterSet:
    vec = lambda names: np.array([values[n] for n in names])
    return ParameterSet(fc=fc, inertia=np.asarray(inertia, float), w1=vec(W1_NAMES),
                        w2=vec(WP_NAMES + WQ_NAMES + WR_NAMES), wu=vec(WU_NAMES),
                        plant_only=vec(PLANT_ONLY_NAMES), trim_u_deg=np.asarray(trim_u_deg, float),
                        throttle=throttle, identification=identification)


class SurrogateEvaluator:
    """Evaluates the Eq. 28 model itself: fitting it back must return its parameters. ``limits``
    (2, 3): the surfaces' lower and upper limits the samples span (an aircraft's ``limits()``)."""

    def __init__(self, params: ParameterSet, limits) -> None:
        self.params = params
        self.k = params.known
        self.trim_u = np.radians(params.trim_u_deg)
        self.limits = np.asarray(limits, float)

    def evaluate(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rates = np.array([model.xdot(xj, uj, self.params, self.k)[0:5] for xj, uj in zip(x, u)])
        return rates, u


class JSBSimEvaluator:
    """A trimmed JSBSim pass-through aircraft at one flight condition, evaluated state by state."""

    def __init__(self, aircraft, fc_name: str) -> None:
        from .passthrough import new_fdm, trim_level
        self.aircraft = aircraft
        self.fc_spec = aircraft.flight_condition(fc_name)
        self.fdm = new_fdm(aircraft, 1.0 / 1000.0, rate_limited=False)
        self.trim = trim_level(self.fdm, aircraft, self.fc_spec)
        fdm = self.fdm
        ixx, iyy, izz = (fdm[f"inertia/i{a}{a}-slugs_ft2"] for a in "xyz")
        self.inertia = ((izz - iyy) / ixx, (izz - ixx) / iyy, (iyy - ixx) / izz)
        self.fc = FlightCondition(name=fc_name, mach=self.fc_spec.mach, altitude_ft=self.fc_spec.altitude_ft,
                                  V_fps=self.trim["V_fps"], alpha0_deg=math.degrees(self.trim["alpha_rad"]),
                                  theta0_deg=math.degrees(self.trim["theta_rad"]),
                                  g0_fps2=fdm["accelerations/gravity-ft_sec2"])
        self.k = known(*self.inertia, self.trim["alpha_rad"], self.trim["theta_rad"],
                       self.fc.g0_fps2 / self.fc.V_fps)
        self.trim_u = np.array(self.trim["u0_rad"])
        self.limits = aircraft.limits()
        self.envelope = aircraft.identification

    def evaluate(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rates (n, 5) at states ``x`` (n, 7) with deflections from trim ``u`` (n, 3); and the deflections reached."""
        fdm, ac, V = self.fdm, self.aircraft, self.fc.V_fps
        rates, reached = np.empty((len(x), 5)), np.empty((len(x), 3))
        for j, (xj, uj) in enumerate(zip(x, u)):
            p, q, r, alpha, beta, phi, theta = xj
            fdm["ic/u-fps"] = V * math.cos(alpha) * math.cos(beta)
            fdm["ic/v-fps"] = V * math.sin(beta)
            fdm["ic/w-fps"] = V * math.sin(alpha) * math.cos(beta)
            fdm["ic/phi-rad"], fdm["ic/theta-rad"] = phi, theta
            fdm["ic/p-rad_sec"], fdm["ic/q-rad_sec"], fdm["ic/r-rad_sec"] = p, q, r
            for s, d in zip(ac.surfaces, self.trim_u + uj):
                fdm[s.command_property] = d
            # twice: the FCS switches (leading-edge flap schedule) settle on the new state
            fdm.run_ic()
            fdm.run_ic()
            rates[j] = (fdm["accelerations/pdot-rad_sec2"], fdm["accelerations/qdot-rad_sec2"],
                        fdm["accelerations/rdot-rad_sec2"], fdm["aero/alphadot-rad_sec"],
                        fdm["aero/betadot-rad_sec"])
            reached[j] = [fdm[s.position_property] for s in ac.surfaces]
        return rates, reached - self.trim_u


def identify(evaluator, n_samples: int = 3000, seed: int = 0, env: Envelope | None = None,
             fc: FlightCondition | None = None, inertia=None) -> ParameterSet:
    """Sample, evaluate and fit: the identified :class:`ParameterSet` with its fit quality; ``env``
    by default the evaluator's (a JSBSim aircraft's ``[identification]``), else the schema's."""
    k = evaluator.k
    env = env or getattr(evaluator, "envelope", None) or Envelope()
    x, u = sample_states(n_samples, k, evaluator.limits, evaluator.trim_u, seed, env)
    rates, u_reached = evaluator.evaluate(x, u)
    values, quality = fit(x, u_reached, rates, k)
    quality.update(n_samples=n_samples, seed=seed,
                   poorly_excited=sorted(n for n, e in quality["rel_std_error"].items() if e > POORLY_EXCITED))
    if isinstance(evaluator, JSBSimEvaluator):
        fc, inertia = evaluator.fc, evaluator.inertia
        throttle = evaluator.trim["throttle"]
    else:
        fc = fc or evaluator.params.fc
        inertia = evaluator.params.inertia if inertia is None else inertia
        throttle = evaluator.params.throttle
    return parameter_set(values, fc, inertia, np.degrees(evaluator.trim_u), throttle, quality)
