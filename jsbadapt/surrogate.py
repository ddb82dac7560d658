"""The Eq. 28 model as a plant: the law's exact design model, and the reference for JSBSim.

It implements the plant protocol of :mod:`jsbadapt.loop` (``reset``, ``state``, ``reading``, ``apply``,
``advance``) and, being continuous, also ``xdot`` so that the runner can integrate plant and
law together in continuous time, as the paper does.
"""

from __future__ import annotations

import math

import numpy as np

from . import model
from .params import Known, ParameterSet


def bounds(limits, rates: bool = False) -> np.ndarray:
    """(2, 3) limits from (3,) symmetric ones or (2, 3) given whole: positions (lower = -limit,
    upper) or, with ``rates``, rates (decreasing = increasing, both > 0)."""
    a = np.asarray(limits, float)
    return np.array([a if rates else -a, a]) if a.shape == (3,) else a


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
        """The surfaces' move this step (JSBSim's actuator: rate limit, then position limit)."""
        pos, cmd = self.trim_u + self.u, self.trim_u + self.command
        if self.rate_limits_rad_s is not None:
            decr, incr = self.rate_limits_rad_s
            cmd = pos + np.clip(cmd - pos, -decr * dt, incr * dt)
        if self.limits_rad is not None:
            cmd = np.clip(cmd, *self.limits_rad)
        self.u = cmd - self.trim_u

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

    def _integrate(self, dt: float) -> None:
        n = max(1, math.ceil(dt / self.max_step_s - 1e-9))
        h = dt / n
        x, u = self.x, self.u
        try:
            with np.errstate(all="ignore"):
                for _ in range(n):
                    k1 = self.xdot(x, u)
                    k2 = self.xdot(x + 0.5 * h * k1, u)
                    k3 = self.xdot(x + 0.5 * h * k2, u)
                    k4 = self.xdot(x + h * k3, u)
                    x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
                    if not np.all(np.isfinite(x)):
                        raise OverflowError
        except (OverflowError, ValueError):   # diverged (math.cos of inf): the runner reports it
            x = np.full(7, np.nan)
        self.x = x

    def surface_positions(self) -> np.ndarray:
        """Deflections (rad, absolute): trim plus the applied ``u``."""
        return self.trim_u + self.u

    def xdot(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return model.xdot(x, u, self.params, self.k)
