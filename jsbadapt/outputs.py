"""The two output sets of the paper: (phi, alpha, beta) and (phi, theta, beta) (its Remark 3).

Both have relative degree one: ``ydot = Phi0(x1) + Phi(x1) w1 + B(x1) omega`` and ``y = C x1``.
The compiled functions take an output-set id (0: phi-alpha-beta, 1: phi-theta-beta), the full
state ``x`` (7,) and a :class:`jsbadapt.params.Known`; Jacobians are with respect to
``x1 = (alpha, beta, phi, theta)`` holding the multiplied vector fixed, shape (3, 4).
:class:`OutputSet` wraps them for Python callers.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .errors import InputError
from .model import gravity_terms_t, trig_t
from .params import Known

PHI_ALPHA_BETA = 0
PHI_THETA_BETA = 1


# The compiled functions come twice: as tuples (``*_t``: register values, no allocation, for the
# law's inner loop) and as arrays built from those tuples (``*_of``: for Python callers and tests).
# Matrices as tuples are row-major: B (3 x 3) has 9 entries, a Jacobian (3 x 4) 12.

@njit(cache=True, error_model="numpy")
def y_t(out_id, x):
    """Outputs (rad): (phi, alpha | theta, beta)."""
    return x[5], (x[3] if out_id == PHI_ALPHA_BETA else x[6]), x[4]


@njit(cache=True, error_model="numpy")
def B_t(out_id, x, k, tr):
    """``tr``: :func:`jsbadapt.model.trig_t` of the state."""
    sp, cp, tt = tr[0], tr[1], tr[4]
    r2 = tr[5] + x[3] - k.alpha0
    if out_id == PHI_ALPHA_BETA:
        return 1.0, tt * sp, tt * cp, -x[4], 1.0, 0.0, r2, 0.0, -tr[6]
    return 1.0, tt * sp, tt * cp, 0.0, cp, -sp, r2, 0.0, -tr[6]


@njit(cache=True, error_model="numpy")
def Phi_w_t(out_id, x, w1, k):
    """Phi(x1) w1 (3)."""
    return 0.0, ((x[3] - k.alpha0) * w1[0] if out_id == PHI_ALPHA_BETA else 0.0), x[4] * w1[1]


@njit(cache=True, error_model="numpy")
def PhiT_t(out_id, x, v, k):
    """Phi(x1)^T v (2)."""
    return ((x[3] - k.alpha0) * v[1] if out_id == PHI_ALPHA_BETA else 0.0), x[4] * v[2]


@njit(cache=True, error_model="numpy")
def Phi0_t(out_id, x, k, tr):
    gz, gy = gravity_terms_t(k, tr)
    return 0.0, (gz if out_id == PHI_ALPHA_BETA else 0.0), gy


@njit(cache=True, error_model="numpy")
def jac_B_t(out_id, x, od, k, tr):
    """d(B(x1) od)/dx1 (3 x 4)."""
    sp, cp, tt = tr[0], tr[1], tr[4]
    j02 = tt * (cp * od[1] - sp * od[2])
    j03 = (1.0 + tt * tt) * (sp * od[1] + cp * od[2])
    if out_id == PHI_ALPHA_BETA:
        return 0.0, 0.0, j02, j03, 0.0, -od[0], 0.0, 0.0, od[0], 0.0, 0.0, 0.0
    return 0.0, 0.0, j02, j03, 0.0, 0.0, -sp * od[1] - cp * od[2], 0.0, od[0], 0.0, 0.0, 0.0


@njit(cache=True, error_model="numpy")
def jac_Phi_t(out_id, x, w1h, k):
    """d(Phi(x1) w1h)/dx1 (3 x 4)."""
    j10 = w1h[0] if out_id == PHI_ALPHA_BETA else 0.0
    return 0.0, 0.0, 0.0, 0.0, j10, 0.0, 0.0, 0.0, 0.0, w1h[1], 0.0, 0.0


@njit(cache=True, error_model="numpy")
def jac_Phi0_t(out_id, x, k, tr):
    """dPhi0(x1)/dx1 (3 x 4)."""
    sp, cp, st, ct = tr[0], tr[1], tr[2], tr[3]
    j12, j13 = (-k.g0_V * ct * sp, -k.g0_V * st * cp) if out_id == PHI_ALPHA_BETA else (0.0, 0.0)
    return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, j12, j13, 0.0, 0.0, k.g0_V * ct * cp, -k.g0_V * st * sp


@njit(cache=True, error_model="numpy")
def y_of(out_id, x):
    """Outputs (rad), shape (3,)."""
    return np.array(y_t(out_id, x))


@njit(cache=True, error_model="numpy")
def B_of(out_id, x, k):
    return np.array(B_t(out_id, x, k, trig_t(x, k))).reshape(3, 3)


@njit(cache=True, error_model="numpy")
def Phi_of(out_id, x, k):
    out = np.zeros((3, 2))
    if out_id == PHI_ALPHA_BETA:
        out[1, 0] = x[3] - k.alpha0
    out[2, 1] = x[4]
    return out


@njit(cache=True, error_model="numpy")
def Phi0_of(out_id, x, k):
    return np.array(Phi0_t(out_id, x, k, trig_t(x, k)))


@njit(cache=True, error_model="numpy")
def jac_B_of(out_id, x, od, k):
    return np.array(jac_B_t(out_id, x, od, k, trig_t(x, k))).reshape(3, 4)


@njit(cache=True, error_model="numpy")
def jac_Phi_of(out_id, x, w1h, k):
    return np.array(jac_Phi_t(out_id, x, w1h, k)).reshape(3, 4)


@njit(cache=True, error_model="numpy")
def jac_Phi0_of(out_id, x, k):
    return np.array(jac_Phi0_t(out_id, x, k, trig_t(x, k))).reshape(3, 4)


class OutputSet:
    """One choice of outputs: its name, labels, ``C`` (3, 4) and its B, Phi, Phi0 and Jacobians."""

    def __init__(self, name: str, labels: tuple, x1_index: tuple, id_: int) -> None:
        self.name, self.labels, self.id = name, labels, id_
        self.x1_index = x1_index
        self.x_index = tuple(3 + i for i in x1_index)
        C = np.zeros((3, 4))
        C[range(3), x1_index] = 1.0
        self.C = C

    def y(self, x: np.ndarray) -> np.ndarray:
        return y_of(self.id, np.asarray(x, float))

    def trim_y(self, k: Known) -> np.ndarray:
        """Outputs at level trim (rad), shape (3,)."""
        return self.C @ np.array([k.alpha0, 0.0, 0.0, k.theta0])

    def B(self, x, k):
        return B_of(self.id, np.asarray(x, float), k)

    def Phi(self, x, k):
        return Phi_of(self.id, np.asarray(x, float), k)

    def Phi0(self, x, k):
        return Phi0_of(self.id, np.asarray(x, float), k)

    def jac_B(self, x, od, k):
        return jac_B_of(self.id, np.asarray(x, float), np.asarray(od, float), k)

    def jac_Phi(self, x, w1h, k):
        return jac_Phi_of(self.id, np.asarray(x, float), np.asarray(w1h, float), k)

    def jac_Phi0(self, x, k):
        return jac_Phi0_of(self.id, np.asarray(x, float), k)

    def __repr__(self) -> str:
        return f"<OutputSet {self.name}>"


OUTPUT_SETS = {
    "phi-alpha-beta": (("phi", "alpha", "beta"), (2, 0, 1), PHI_ALPHA_BETA),
    "phi-theta-beta": (("phi", "theta", "beta"), (2, 3, 1), PHI_THETA_BETA),
}


def output_set(name: str) -> OutputSet:
    try:
        labels, index, id_ = OUTPUT_SETS[name]
    except KeyError:
        raise InputError(f"unknown output set {name!r} (known: {', '.join(OUTPUT_SETS)})") from None
    return OutputSet(name, labels, index, id_)
