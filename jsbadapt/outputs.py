"""The two output sets of the paper: (phi, alpha, beta) and (phi, theta, beta) (its Remark 3).

Both have relative degree one: ``ydot = Phi0(x1) + Phi(x1) w1 + B(x1) omega`` and ``y = C x1``.
Methods take the full state ``x`` (7,) and a :class:`jsbadapt.params.Known`; Jacobians are with
respect to ``x1 = (alpha, beta, phi, theta)`` holding the multiplied vector fixed, shape (3, 4).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError
from .params import Known


class OutputSet:
    """One choice of outputs. Subclasses give C (as indices into x1) and B, Phi, Phi0."""

    name: str
    labels: tuple[str, str, str]
    x1_index: tuple[int, int, int]

    def __init__(self) -> None:
        C = np.zeros((3, 4))
        C[range(3), self.x1_index] = 1.0
        self.C = C
        self.x_index = tuple(3 + i for i in self.x1_index)

    def y(self, x: np.ndarray) -> np.ndarray:
        """Outputs (rad), shape (3,)."""
        return x[list(self.x_index)]

    def trim_y(self, k: Known) -> np.ndarray:
        """Outputs at level trim (rad), shape (3,)."""
        x1 = np.array([k.alpha0, 0.0, 0.0, k.theta0])
        return self.C @ x1

    def __repr__(self) -> str:
        return f"<OutputSet {self.name}>"


def _row_phi(theta: float, phi: float) -> tuple[float, float, float]:
    tt = math.tan(theta)
    return 1.0, tt * math.sin(phi), tt * math.cos(phi)


def _jac_row_phi(theta: float, phi: float, od: np.ndarray) -> tuple[float, float]:
    """d/dphi and d/dtheta of (1, tan th sin phi, tan th cos phi) . od."""
    tt, sp, cp = math.tan(theta), math.sin(phi), math.cos(phi)
    sec2 = 1.0 + tt * tt
    return tt * (cp * od[1] - sp * od[2]), sec2 * (sp * od[1] + cp * od[2])


class PhiAlphaBeta(OutputSet):
    name = "phi-alpha-beta"
    labels = ("phi", "alpha", "beta")
    x1_index = (2, 0, 1)

    def B(self, x: np.ndarray, k: Known) -> np.ndarray:
        beta, phi, theta = x[4], x[5], x[6]
        return np.array([_row_phi(theta, phi),
                         (-beta, 1.0, 0.0),
                         (math.sin(k.alpha0) + x[3] - k.alpha0, 0.0, -math.cos(k.alpha0))])

    def Phi(self, x: np.ndarray, k: Known) -> np.ndarray:
        return np.array([[0.0, 0.0], [x[3] - k.alpha0, 0.0], [0.0, x[4]]])

    def Phi0(self, x: np.ndarray, k: Known) -> np.ndarray:
        phi, theta = x[5], x[6]
        ct = math.cos(theta)
        return np.array([0.0, k.g0_V * (ct * math.cos(phi) - math.cos(k.theta0)), k.g0_V * ct * math.sin(phi)])

    def jac_B(self, x: np.ndarray, od: np.ndarray, k: Known) -> np.ndarray:
        J = np.zeros((3, 4))
        J[0, 2], J[0, 3] = _jac_row_phi(x[6], x[5], od)
        J[1, 1] = -od[0]
        J[2, 0] = od[0]
        return J

    def jac_Phi(self, x: np.ndarray, w1h: np.ndarray, k: Known) -> np.ndarray:
        J = np.zeros((3, 4))
        J[1, 0] = w1h[0]
        J[2, 1] = w1h[1]
        return J

    def jac_Phi0(self, x: np.ndarray, k: Known) -> np.ndarray:
        phi, theta = x[5], x[6]
        st, ct, sp, cp = math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi)
        J = np.zeros((3, 4))
        J[1, 2], J[1, 3] = -k.g0_V * ct * sp, -k.g0_V * st * cp
        J[2, 2], J[2, 3] = k.g0_V * ct * cp, -k.g0_V * st * sp
        return J


class PhiThetaBeta(OutputSet):
    name = "phi-theta-beta"
    labels = ("phi", "theta", "beta")
    x1_index = (2, 3, 1)

    def B(self, x: np.ndarray, k: Known) -> np.ndarray:
        phi, theta = x[5], x[6]
        return np.array([_row_phi(theta, phi),
                         (0.0, math.cos(phi), -math.sin(phi)),
                         (math.sin(k.alpha0) + x[3] - k.alpha0, 0.0, -math.cos(k.alpha0))])

    def Phi(self, x: np.ndarray, k: Known) -> np.ndarray:
        return np.array([[0.0, 0.0], [0.0, 0.0], [0.0, x[4]]])

    def Phi0(self, x: np.ndarray, k: Known) -> np.ndarray:
        return np.array([0.0, 0.0, k.g0_V * math.cos(x[6]) * math.sin(x[5])])

    def jac_B(self, x: np.ndarray, od: np.ndarray, k: Known) -> np.ndarray:
        phi = x[5]
        J = np.zeros((3, 4))
        J[0, 2], J[0, 3] = _jac_row_phi(x[6], phi, od)
        J[1, 2] = -math.sin(phi) * od[1] - math.cos(phi) * od[2]
        J[2, 0] = od[0]
        return J

    def jac_Phi(self, x: np.ndarray, w1h: np.ndarray, k: Known) -> np.ndarray:
        J = np.zeros((3, 4))
        J[2, 1] = w1h[1]
        return J

    def jac_Phi0(self, x: np.ndarray, k: Known) -> np.ndarray:
        phi, theta = x[5], x[6]
        J = np.zeros((3, 4))
        J[2, 2] = k.g0_V * math.cos(theta) * math.cos(phi)
        J[2, 3] = -k.g0_V * math.sin(theta) * math.sin(phi)
        return J


OUTPUT_SETS = {cls.name: cls for cls in (PhiAlphaBeta, PhiThetaBeta)}


def output_set(name: str) -> OutputSet:
    try:
        return OUTPUT_SETS[name]()
    except KeyError:
        raise InputError(f"unknown output set {name!r} (known: {', '.join(OUTPUT_SETS)})") from None
