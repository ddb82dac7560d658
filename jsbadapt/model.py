"""The reduced-order aircraft model of the paper (Eq. 28) in regressor form.

State ``x = (p, q, r, alpha, beta, phi, theta)`` (rad, rad/s), shape (7,); ``omega = x[0:3]``,
``x1 = x[3:7] = (alpha, beta, phi, theta)``; control ``u = (da, dr, de)`` (rad, deflection from
trim), shape (3,). ``k`` is a :class:`jsbadapt.params.Known`.

    omegadot = psi0(x) + psi1(x) w2 + D(x, wu) u,     D(x, wu) u = Psi_u(x, u) wu
    x1dot    = F0(x) + F1(x) w1  (+ the plant-only control forces)
"""

from __future__ import annotations

import math

import numpy as np

from .params import Known, ParameterSet


def gravity_terms(x: np.ndarray, k: Known) -> tuple[float, float]:
    """``(g0/V)(cos theta cos phi - cos theta0)`` and ``(g0/V) cos theta sin phi`` (1/s)."""
    phi, theta = x[5], x[6]
    ct = math.cos(theta)
    return k.g0_V * (ct * math.cos(phi) - math.cos(k.theta0)), k.g0_V * ct * math.sin(phi)


def psi0(x: np.ndarray, k: Known) -> np.ndarray:
    """Inertial coupling, known: ``(-i1 q r, i2 p r, -i3 p q)`` (rad/s^2), shape (3,)."""
    p, q, r = x[0], x[1], x[2]
    return np.array([-k.i1 * q * r, k.i2 * p * r, -k.i3 * p * q])


def psi1(x: np.ndarray, k: Known) -> np.ndarray:
    """Regressor of ``w2 = (wp, wq, wr)``, shape (3, 14): blockdiag(psi_p, psi_q, psi_r)."""
    p, q, r, alpha, beta = x[0], x[1], x[2], x[3], x[4]
    da = alpha - k.alpha0
    gz, _ = gravity_terms(x, k)
    out = np.zeros((3, 14))
    out[0, 0:6] = (beta, p, q, r, beta * da, r * da)
    out[1, 6:9] = (da, q, gz - p * beta)
    out[2, 9:14] = (beta, r, p, p * da, q)
    return out


def D(x: np.ndarray, wu: np.ndarray, k: Known) -> np.ndarray:
    """Control effectiveness, shape (3, 3), columns (da, dr, de), from ``wu`` (7,)."""
    da = x[3] - k.alpha0
    return np.array([[wu[0] + wu[1] * da, wu[2], 0.0],
                     [0.0, 0.0, wu[3]],
                     [wu[4] + wu[5] * da, wu[6], 0.0]])


def Psi_u(x: np.ndarray, u: np.ndarray, k: Known) -> np.ndarray:
    """Regressor of ``wu`` such that ``D(x, wu) u = Psi_u(x, u) wu``, shape (3, 7)."""
    dal = x[3] - k.alpha0
    a, r, e = u[0], u[1], u[2]
    out = np.zeros((3, 7))
    out[0, 0:3] = (a, a * dal, r)
    out[1, 3] = e
    out[2, 4:7] = (a, a * dal, r)
    return out


def F0(x: np.ndarray, k: Known) -> np.ndarray:
    """Known part of ``x1dot = (alphadot, betadot, phidot, thetadot)`` (rad/s), shape (4,)."""
    p, q, r, alpha, beta, phi, theta = x
    gz, gy = gravity_terms(x, k)
    tt = math.tan(theta)
    sp, cp = math.sin(phi), math.cos(phi)
    return np.array([
        q - p * beta + gz,
        p * (math.sin(k.alpha0) + alpha - k.alpha0) - r * math.cos(k.alpha0) + gy,
        p + q * tt * sp + r * tt * cp,
        q * cp - r * sp,
    ])


def F1(x: np.ndarray, k: Known) -> np.ndarray:
    """Regressor of ``w1 = (z_alpha, y_beta)`` in ``x1dot``, shape (4, 2)."""
    out = np.zeros((4, 2))
    out[0, 0] = x[3] - k.alpha0
    out[1, 1] = x[4]
    return out


def plant_only_x1dot(u: np.ndarray, plant_only: np.ndarray) -> np.ndarray:
    """Control forces the design neglects: ``z_delta_e de`` in alphadot, ``y_delta_a da + y_delta_r dr`` in betadot."""
    y_da, y_dr, z_de = plant_only
    return np.array([z_de * u[2], y_da * u[0] + y_dr * u[1], 0.0, 0.0])


def xdot(x: np.ndarray, u: np.ndarray, params: ParameterSet, k: Known | None = None) -> np.ndarray:
    """The Eq. 28 plant, plant-only terms included: ``dx/dt`` (7,) at state ``x`` under ``u``."""
    k = params.known if k is None else k
    omegadot = psi0(x, k) + psi1(x, k) @ params.w2 + D(x, params.wu, k) @ u
    x1dot = F0(x, k) + F1(x, k) @ params.w1 + plant_only_x1dot(u, params.plant_only)
    return np.concatenate([omegadot, x1dot])


def trim_state(params: ParameterSet) -> np.ndarray:
    """Level trim: ``alpha = alpha0``, ``theta = theta0``, rates, beta and phi zero, shape (7,)."""
    k = params.known
    return np.array([0.0, 0.0, 0.0, k.alpha0, 0.0, 0.0, k.theta0])
