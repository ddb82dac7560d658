"""The Eq. 28 model as a plant: the law's exact design model, and the reference for JSBSim.

It implements the plant protocol of :mod:`jsbadapt.loop` (``reset``, ``state``, ``reading``, ``apply``,
``advance``) and, being continuous, also ``xdot`` so that the runner can integrate plant and
law together in continuous time, as the paper does.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import model
from .params import Known, ParameterSet


def bounds(limits, rates: bool = False) -> np.ndarray:
    """(2, 3) limits from (3,) symmetric ones or (2, 3) given whole: positions (lower = -limit,
    upper) or, with ``rates``, rates (decreasing = increasing, both > 0)."""
    a = np.asarray(limits, float)
    return np.array([a if rates else -a, a]) if a.shape == (3,) else a


def actuator_bounds(limits_rad, rate_limits_rad_s) -> tuple:
    """:func:`actuate_into`'s ``limits`` and ``rate_limits`` from :func:`bounds`' (2, 3) or None (none)."""
    none = np.zeros((0, 3))
    return (none if limits_rad is None else np.ascontiguousarray(limits_rad, float),
            none if rate_limits_rad_s is None else np.ascontiguousarray(rate_limits_rad_s, float))


@njit(cache=True, error_model="numpy", inline="always")      # inlined into the vectorised step
def actuate_into(u, command, trim_u, limits, rate_limits, dt):
    """The surfaces' move over a step of ``dt`` s, in place (JSBSim's actuator: the rate limit, then
    the position limit): their positions ``u`` (3,) rad from the trim deflections ``trim_u`` (3,)
    towards ``command`` (3,) rad from trim, by at most ``rate_limits`` (2, 3: decreasing, increasing,
    rad/s) times dt, within ``limits`` (2, 3: lower, upper, rad, absolute); a bound of 0 rows is none."""
    for i in range(3):
        pos, cmd = trim_u[i] + u[i], trim_u[i] + command[i]
        if rate_limits.shape[0]:
            cmd = pos + min(max(cmd - pos, -rate_limits[0, i] * dt), rate_limits[1, i] * dt)
        if limits.shape[0]:
            cmd = min(max(cmd, limits[0, i]), limits[1, i])
        u[i] = cmd - trim_u[i]


@njit(cache=True, error_model="numpy", inline="always")      # inlined into the vectorised step
def advance_into(x, u, w1, w2, wu, plant_only, known, dt, n_sub, stage, xs):
    """Eq. 28 (parameters ``w1`` (2,), ``w2`` (14,), ``wu`` (7,), ``plant_only`` (3,), constants
    ``known``) advanced ``dt`` s in place from ``x`` (7,: rad/s, rad) under the deflections ``u``
    (3,, rad from trim) held: ``n_sub`` classical RK4 steps, ``stage`` (4, 7) and ``xs`` (7,) their
    scratch. A state gone non-finite is all NaN (the run reports it diverged)."""
    h = dt / n_sub
    for _ in range(n_sub):
        for s in range(4):
            c = 0.0 if s == 0 else (h if s == 3 else 0.5 * h)
            for i in range(7):
                xs[i] = x[i] + (c * stage[s - 1, i] if s > 0 else 0.0)
            model.xdot_into(xs, (u[0], u[1], u[2]), w1, w2, wu, plant_only, known, stage, s, 0,
                            model.trig_t(xs, known))
        for i in range(7):
            x[i] += h / 6.0 * (stage[0, i] + 2.0 * stage[1, i] + 2.0 * stage[2, i] + stage[3, i])
    if not math.isfinite(x[0] + x[1] + x[2] + x[3] + x[4] + x[5] + x[6]):
        x[:] = math.nan


class SurrogatePlant:
    """Eq. 28 with the plant-only control forces (``design=True`` drops them).

    ``limits_rad`` and ``rate_limits_rad_s`` give it actuators as JSBSim's: (3,) symmetric, or (2, 3)
    (lower, upper) and (decreasing, increasing); each step the surfaces (absolute, trim included)
    move towards the command by at most the rate limit times the step and stay within the position
    limits, and act from the next step, as in a JSBSim frame. With them it is a sampled plant only.
    """

    name = "surrogate"
    max_step_s = 1e-3   # integration step when stepped with u held (a sampled controller)

    def __init__(self, params: ParameterSet, design: bool = False, limits_rad=None, rate_limits_rad_s=None) -> None:
        self.params = params.design_model() if design else params
        self.k = self.params.known
        self.trim_u = np.radians(self.params.trim_u_deg)
        self.x = model.trim_state(self.params)
        self.u = np.zeros(3)
        self.limits_rad = None if limits_rad is None else bounds(limits_rad)
        self.rate_limits_rad_s = None if rate_limits_rad_s is None else bounds(rate_limits_rad_s, rates=True)
        self.continuous = self.limits_rad is None and self.rate_limits_rad_s is None
        self._limits, self._rate_limits = actuator_bounds(self.limits_rad, self.rate_limits_rad_s)
        self._stage, self._xs = np.zeros((4, 7)), np.zeros(7)      # advance_into's scratch
        self.command = np.zeros(3)

    # the plant protocol
    def reset(self) -> np.ndarray:
        self.x = model.trim_state(self.params)
        self.u = np.zeros(3)
        self.command = np.zeros(3)
        return self.x.copy()

    def state(self) -> np.ndarray:
        return self.x.copy()

    def known(self) -> Known:
        """The law's constants; V is constant here."""
        return self.k

    def V_fps(self) -> float:
        return self.params.fc.V_fps

    def apply(self, u: np.ndarray) -> None:
        self.command = np.asarray(u, float).copy()
        if self.continuous:
            self.u = self.command

    def _actuate(self, dt: float) -> None:
        """The surfaces' move this step (:func:`actuate_into`)."""
        u = self.u.copy()
        actuate_into(u, self.command, self.trim_u, self._limits, self._rate_limits, dt)
        self.u = u

    def advance(self, dt: float) -> tuple:
        """``dt`` s with the surfaces held: RK4 in substeps of at most ``max_step_s``. With
        actuators, in JSBSim's frame order (its Propagate runs first): the state moves under the
        surfaces of the last step, then the surfaces move towards the command, whose force acts
        from the next step. Returns :meth:`reading`."""
        self._integrate(dt)
        if not self.continuous:
            self._actuate(dt)
        return self.reading()

    def reading(self) -> tuple:
        """x, the surfaces' positions, V and no ground (``record.READ_*``), as a tuple of floats."""
        return (*self.x.tolist(), *self.surface_positions().tolist(), float(self.V_fps()), math.inf)

    def substeps(self, dt: float) -> int:
        """The RK4 steps of :meth:`advance` over ``dt`` s: each at most ``max_step_s``."""
        return max(1, math.ceil(dt / self.max_step_s - 1e-9))

    def _integrate(self, dt: float) -> None:
        x, p = self.x.copy(), self.params
        advance_into(x, np.asarray(self.u, float), p.w1, p.w2, p.wu, p.plant_only, self.k, dt, self.substeps(dt),
                     self._stage, self._xs)
        self.x = x

    def surface_positions(self) -> np.ndarray:
        """Deflections (rad, absolute): trim plus the applied ``u``."""
        return self.trim_u + self.u

    def xdot(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return model.xdot(x, u, self.params, self.k)
