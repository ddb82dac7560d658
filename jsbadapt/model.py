"""The reduced-order aircraft model of the paper (Eq. 28) in regressor form.

State ``x = (p, q, r, alpha, beta, phi, theta)`` (rad, rad/s), shape (7,); ``omega = x[0:3]``,
``x1 = x[3:7] = (alpha, beta, phi, theta)``; control ``u = (da, dr, de)`` (rad, deflection from
trim), shape (3,). ``k`` is a :class:`jsbadapt.params.Known`.

    omegadot = psi0(x) + psi1(x) w2 + D(x, wu) u,     D(x, wu) u = Psi_u(x, u) wu
    x1dot    = F0(x) + F1(x) w1  (+ the plant-only control forces)

The functions are compiled by numba (they are the law's and the surrogate's inner loop) and are
called from Python like any other: numpy arrays in, numpy arrays out.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# The kernels use numpy's error model: a division by zero gives inf or nan (which the guards
# catch) instead of a test and a Python exception on every division. No fast-math flags: they
# make results depend on how a function was inlined, and a resumed campaign must reproduce a
# fresh one to the last bit.

from .params import Known, ParameterSet


@njit(cache=True, error_model="numpy")
def _mv(A, v):
    """A v for small dense arrays, without a BLAS call."""
    out = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        acc = 0.0
        for j in range(A.shape[1]):
            acc += A[i, j] * v[j]
        out[i] = acc
    return out


@njit(cache=True, error_model="numpy")
def _mtv(A, v):
    """A^T v."""
    out = np.zeros(A.shape[1])
    for j in range(A.shape[1]):
        acc = 0.0
        for i in range(A.shape[0]):
            acc += A[i, j] * v[i]
        out[j] = acc
    return out


@njit(cache=True, error_model="numpy")
def trig_t(x, k):
    """The trigonometry every regressor needs, once: sin phi, cos phi, sin theta, cos theta,
    tan theta, sin alpha0, cos alpha0, cos theta0."""
    sp, cp, st, ct = math.sin(x[5]), math.cos(x[5]), math.sin(x[6]), math.cos(x[6])
    return sp, cp, st, ct, st / ct, k.sin_alpha0, k.cos_alpha0, k.cos_theta0


@njit(cache=True, error_model="numpy")
def gravity_terms_t(k, tr):
    """``(g0/V)(cos theta cos phi - cos theta0)`` and ``(g0/V) cos theta sin phi`` (1/s)."""
    return k.g0_V * (tr[3] * tr[1] - tr[7]), k.g0_V * tr[3] * tr[0]


@njit(cache=True, error_model="numpy")
def gravity_terms(x, k):
    """``(g0/V)(cos theta cos phi - cos theta0)`` and ``(g0/V) cos theta sin phi`` (1/s)."""
    return gravity_terms_t(k, trig_t(x, k))


# Each regressor comes as tuples (``*_t``: register values, no allocation, for the inner loops)
# and as the arrays of the docstring built from them (for Python callers and tests).

@njit(cache=True, error_model="numpy")
def psi0_t(x, k):
    p, q, r = x[0], x[1], x[2]
    return -k.i1 * q * r, k.i2 * p * r, -k.i3 * p * q


@njit(cache=True, error_model="numpy")
def psi_rows_t(x, k, tr):
    """The blocks of psi1: psi_p (6), psi_q (3), psi_r (5)."""
    p, q, r, beta = x[0], x[1], x[2], x[4]
    da = x[3] - k.alpha0
    gz = gravity_terms_t(k, tr)[0]
    return (beta, p, q, r, beta * da, r * da), (da, q, gz - p * beta), (beta, r, p, p * da, q)


@njit(cache=True, error_model="numpy")
def psi1_w_t(x, k, w2, tr):
    """psi1(x) w2 (3)."""
    return rows_w_t(psi_rows_t(x, k, tr), w2, 0)


@njit(cache=True, error_model="numpy")
def rows_w_t(rows, w2, o):
    """psi1 w2 (3) from psi1's blocks, ``w2`` read from ``o`` on."""
    pp, pq, pr = rows
    a = 0.0
    for i in range(6):
        a += pp[i] * w2[o + i]
    b = pq[0] * w2[o + 6] + pq[1] * w2[o + 7] + pq[2] * w2[o + 8]
    c = 0.0
    for i in range(5):
        c += pr[i] * w2[o + 9 + i]
    return a, b, c


@njit(cache=True, error_model="numpy")
def D_t(x, wu, k):
    """D (3 x 3, row-major), columns (da, dr, de)."""
    da = x[3] - k.alpha0
    return wu[0] + wu[1] * da, wu[2], 0.0, 0.0, 0.0, wu[3], wu[4] + wu[5] * da, wu[6], 0.0


@njit(cache=True, error_model="numpy")
def F0_t(x, k, tr):
    p, q, r, alpha, beta = x[0], x[1], x[2], x[3], x[4]
    gz, gy = gravity_terms_t(k, tr)
    sp, cp, tt = tr[0], tr[1], tr[4]
    return (q - p * beta + gz,
            p * (tr[5] + alpha - k.alpha0) - r * tr[6] + gy,
            p + q * tt * sp + r * tt * cp,
            q * cp - r * sp)


@njit(cache=True, error_model="numpy")
def psi0(x, k):
    """Inertial coupling, known: ``(-i1 q r, i2 p r, -i3 p q)`` (rad/s^2), shape (3,)."""
    return np.array(psi0_t(x, k))


@njit(cache=True, error_model="numpy")
def psi1(x, k):
    """Regressor of ``w2 = (wp, wq, wr)``, shape (3, 14): blockdiag(psi_p, psi_q, psi_r)."""
    pp, pq, pr = psi_rows_t(x, k, trig_t(x, k))
    out = np.zeros((3, 14))
    for i in range(6):
        out[0, i] = pp[i]
    for i in range(3):
        out[1, 6 + i] = pq[i]
    for i in range(5):
        out[2, 9 + i] = pr[i]
    return out


@njit(cache=True, error_model="numpy")
def D(x, wu, k):
    """Control effectiveness, shape (3, 3), columns (da, dr, de), from ``wu`` (7,)."""
    return np.array(D_t(x, wu, k)).reshape(3, 3)


@njit(cache=True, error_model="numpy")
def Psi_u(x, u, k):
    """Regressor of ``wu`` such that ``D(x, wu) u = Psi_u(x, u) wu``, shape (3, 7)."""
    dal = x[3] - k.alpha0
    out = np.zeros((3, 7))
    out[0, 0], out[0, 1], out[0, 2] = u[0], u[0] * dal, u[1]
    out[1, 3] = u[2]
    out[2, 4], out[2, 5], out[2, 6] = u[0], u[0] * dal, u[1]
    return out


@njit(cache=True, error_model="numpy")
def F0(x, k):
    """Known part of ``x1dot = (alphadot, betadot, phidot, thetadot)`` (rad/s), shape (4,)."""
    return np.array(F0_t(x, k, trig_t(x, k)))


@njit(cache=True, error_model="numpy")
def F1(x, k):
    """Regressor of ``w1 = (z_alpha, y_beta)`` in ``x1dot``, shape (4, 2)."""
    out = np.zeros((4, 2))
    out[0, 0] = x[3] - k.alpha0
    out[1, 1] = x[4]
    return out


@njit(cache=True, error_model="numpy")
def xdot_into(x, u, w1, w2, wu, plant_only, k, out, r, o, tr):
    """The Eq. 28 plant into ``out[r, o:o + 7]``, under ``u`` (3 values), for parameter vectors
    ``w1`` (2,), ``w2`` (14,), ``wu`` (7,) and the plant-only control forces (y_delta_a, y_delta_r,
    z_delta_e) (3,); ``tr`` is :func:`trig_t` of ``x``."""
    p0 = psi0_t(x, k)
    p1 = psi1_w_t(x, k, w2, tr)
    d = D_t(x, wu, k)
    f0 = F0_t(x, k, tr)
    for i in range(3):
        out[r, o + i] = p0[i] + p1[i] + d[3 * i] * u[0] + d[3 * i + 1] * u[1] + d[3 * i + 2] * u[2]
    out[r, o + 3] = f0[0] + w1[0] * (x[3] - k.alpha0) + plant_only[2] * u[2]
    out[r, o + 4] = f0[1] + w1[1] * x[4] + plant_only[0] * u[0] + plant_only[1] * u[1]
    out[r, o + 5] = f0[2]
    out[r, o + 6] = f0[3]


@njit(cache=True, error_model="numpy")
def xdot_w(x, u, w1, w2, wu, plant_only, k):
    """The Eq. 28 plant, ``dx/dt`` (7,) (see :func:`xdot_into`)."""
    out = np.empty((1, 7))
    xdot_into(x, u, w1, w2, wu, plant_only, k, out, 0, 0, trig_t(x, k))
    return out[0]


def xdot(x: np.ndarray, u: np.ndarray, params: ParameterSet, k: Known | None = None) -> np.ndarray:
    """The Eq. 28 plant, plant-only terms included: ``dx/dt`` (7,) at state ``x`` under ``u``."""
    k = params.known if k is None else k
    return xdot_w(np.asarray(x, float), np.asarray(u, float), params.w1, params.w2, params.wu,
                  params.plant_only, k)


def trim_state(params: ParameterSet) -> np.ndarray:
    """Level trim: ``alpha = alpha0``, ``theta = theta0``, rates, beta and phi zero, shape (7,)."""
    k = params.known
    return np.array([0.0, 0.0, 0.0, k.alpha0, 0.0, 0.0, k.theta0])
