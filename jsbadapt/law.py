"""The adaptive backstepping law of Singh and Steinberg (Eq. 13-25), relative degree one.

One pure function, :func:`law`, serves both plants and both output sets:

    (x, xi, command) -> (u, xi_dot, diagnostics)

``x`` is the plant state (7,); ``xi = (xs, w1h, w2h, wuh)`` the law's own state (26,): the
integral of the tracking error and the parameter estimates; ``command`` is the command
generator's ``(yc, ycdot, ycddot)``, shape (3, 3), rad. The equations are those of
``controller.md``; the comments name them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from . import model
from .errors import InputError
from .outputs import OutputSet
from .params import Known

XS = slice(0, 3)
W1H = slice(3, 5)
W2H = slice(5, 19)
WUH = slice(19, 26)
XI_SIZE = 26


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

    ``K0`` (3,), ``L1`` (2,), ``L2`` (14,), ``L3`` (7,) are diagonals; a scalar fills all.
    ``adapt=False`` freezes the estimates at their initial values (a dynamic inversion on
    those parameters). ``singular_tol`` is the smallest Hadamard ratio
    ``|det M| / prod(row norms of M)`` (1 for orthogonal rows, 0 for singular) accepted for
    ``B`` and ``Dh`` before the law refuses to invert them.
    """

    c11: float = 12.726
    c22: float = 5.0
    K0: np.ndarray = field(default=81.0)
    L1: np.ndarray = field(default=10.0)
    L2: np.ndarray = field(default=10.0)
    L3: np.ndarray = field(default=10.0)
    adapt: bool = True
    singular_tol: float = 1e-6

    def __post_init__(self) -> None:
        for name, n in (("K0", 3), ("L1", 2), ("L2", 14), ("L3", 7)):
            object.__setattr__(self, name, _diag(getattr(self, name), n, name))
        for name in ("c11", "c22"):
            v = getattr(self, name)
            if not np.isfinite(v) or v <= 0:
                raise InputError(f"gain {name} must be positive and finite, got {v}")
        if not 0 <= self.singular_tol < 1:
            raise InputError(f"singular_tol must be in [0, 1), got {self.singular_tol}")


class SingularityError(ArithmeticError):
    """B or Dh is too close to singular to invert; ``which`` names it, ``ratio`` is its measure."""

    def __init__(self, which: str, ratio: float, tol: float) -> None:
        super().__init__(f"{which} is singular (Hadamard ratio {ratio:.2e} < {tol:.0e})")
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


def hadamard_ratio(M: np.ndarray) -> float:
    """``|det M| / prod(row norms)``: 0 singular, 1 orthogonal rows."""
    norms = np.sqrt((M * M).sum(axis=1))
    denom = norms.prod()
    return abs(np.linalg.det(M)) / denom if denom > 0 else 0.0


def initial_state(wu_reference: np.ndarray, wu_fraction: float = 0.1) -> np.ndarray:
    """``xi(0)``: xs = 0, w1h = 0, w2h = 0, wuh = ``wu_fraction`` x the reference wu (the paper's)."""
    xi = np.zeros(XI_SIZE)
    xi[WUH] = wu_fraction * np.asarray(wu_reference, float)
    return xi


def law(x: np.ndarray, xi: np.ndarray, command: np.ndarray, out: OutputSet, k: Known,
        cfg: LawConfig) -> LawOutput:
    """One evaluation of the law; raises :class:`SingularityError` if B or Dh cannot be inverted."""
    yc, ycdot, ycddot = command
    xs, w1h, w2h, wuh = xi[XS], xi[W1H], xi[W2H], xi[WUH]
    c11, c22, K0 = cfg.c11, cfg.c22, cfg.K0
    omega = x[0:3]

    e = out.y(x) - yc
    s = e + K0 * xs
    B = out.B(x, k)
    ratio = hadamard_ratio(B)
    if ratio < cfg.singular_tol:
        raise SingularityError("B", ratio, cfg.singular_tol)
    Binv = np.linalg.inv(B)
    Phi = out.Phi(x, k)
    v = out.Phi0(x, k) - ycdot + K0 * e
    omega_d = Binv @ (-c11 * s - Phi @ w1h - v)                                   # Eq. 13

    cK = c11 + K0
    G = -cK[:, None] * out.C - out.jac_Phi(x, w1h, k) - out.jac_Phi0(x, k) - out.jac_B(x, omega_d, k)
    psi1d = -Binv @ G @ model.F1(x, k)                                            # Eq. 17
    omega_t = omega - omega_d
    w1h_dot = (Phi.T @ s + psi1d.T @ omega_t) / cfg.L1 if cfg.adapt else np.zeros(2)  # Eq. 21
    psi0d = Binv @ (G @ model.F0(x, k) + cK * ycdot - c11 * K0 * e - Phi @ w1h_dot + ycddot)
    psi1 = model.psi1(x, k)
    psi0a = model.psi0(x, k) - psi0d + psi1d @ w1h + psi1 @ w2h
    Dh = model.D(x, wuh, k)
    ratio = hadamard_ratio(Dh)
    if ratio < cfg.singular_tol:
        raise SingularityError("Dh", ratio, cfg.singular_tol)
    u = np.linalg.solve(Dh, -B.T @ s - psi0a - c22 * omega_t)                      # Eq. 21

    xi_dot = np.empty(XI_SIZE)
    xi_dot[XS] = e
    if cfg.adapt:
        xi_dot[W1H] = w1h_dot
        xi_dot[W2H] = psi1.T @ omega_t / cfg.L2                                    # Eq. 25
        xi_dot[WUH] = model.Psi_u(x, u, k).T @ omega_t / cfg.L3                   # Eq. 25 (L3, as Eq. 38)
    else:
        xi_dot[3:] = 0.0
    return LawOutput(u, xi_dot, e, s, omega_d, omega_t, psi0d, psi1d)


def lyapunov_U2(lo: LawOutput, xi: np.ndarray, w_true: np.ndarray, cfg: LawConfig) -> float:
    """``U2`` of controller.md for the true parameters ``w_true = (w1, w2, wu)`` (23,)."""
    wt = w_true - xi[3:]
    w1t, w2t, wut = wt[0:2], wt[2:16], wt[16:23]
    return 0.5 * (lo.s @ lo.s + w1t @ (cfg.L1 * w1t) + lo.omega_t @ lo.omega_t
                  + w2t @ (cfg.L2 * w2t) + wut @ (cfg.L3 * wut))
