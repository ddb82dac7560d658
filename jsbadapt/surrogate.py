"""The Eq. 28 model as a plant: the law's exact design model, and the reference for JSBSim.

It implements the plant protocol of :mod:`jsbadapt.runner` (``reset``, ``state``, ``apply``,
``advance``) and, being continuous, also ``xdot`` so that the runner can integrate plant and
law together in continuous time, as the paper does.
"""

from __future__ import annotations

import math

import numpy as np

from . import model
from .params import Known, ParameterSet


class SurrogatePlant:
    """Eq. 28 with the plant-only control forces (``design=True`` drops them)."""

    name = "surrogate"
    continuous = True
    max_step_s = 1e-3   # integration step when stepped with u held (a sampled controller)

    def __init__(self, params: ParameterSet, design: bool = False) -> None:
        self.params = params.design_model() if design else params
        self.k = self.params.known
        self.trim_u = np.radians(self.params.trim_u_deg)
        self.x = model.trim_state(self.params)
        self.u = np.zeros(3)

    # the plant protocol
    def reset(self) -> np.ndarray:
        self.x = model.trim_state(self.params)
        self.u = np.zeros(3)
        return self.x.copy()

    def state(self) -> np.ndarray:
        return self.x.copy()

    def known(self) -> Known:
        """The law's constants; V is constant here."""
        return self.k

    def V_fps(self) -> float:
        return self.params.fc.V_fps

    def apply(self, u: np.ndarray) -> None:
        self.u = np.asarray(u, float).copy()

    def advance(self, dt: float) -> None:
        """``dt`` s with ``u`` held: RK4 in substeps of at most ``max_step_s``."""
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

    def check(self) -> str | None:
        return None

    def xdot(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return model.xdot(x, u, self.params, self.k)
