"""A plain numpy transcription of controller.md: the law as first written, kept as the oracle the
compiled law (jsbadapt.law) must reproduce to 1e-9. Slow and simple on purpose."""

import math

import numpy as np

XS = slice(0, 3)
W1H = slice(3, 5)
W2H = slice(5, 19)
WUH = slice(19, 26)
XI_SIZE = 26


def gravity_terms(x: np.ndarray, k) -> tuple[float, float]:
    """``(g0/V)(cos theta cos phi - cos theta0)`` and ``(g0/V) cos theta sin phi`` (1/s)."""
    phi, theta = x[5], x[6]
    ct = math.cos(theta)
    return k.g0_V * (ct * math.cos(phi) - math.cos(k.theta0)), k.g0_V * ct * math.sin(phi)


def psi0(x: np.ndarray, k) -> np.ndarray:
    """Inertial coupling, known: ``(-i1 q r, i2 p r, -i3 p q)`` (rad/s^2), shape (3,)."""
    p, q, r = x[0], x[1], x[2]
    return np.array([-k.i1 * q * r, k.i2 * p * r, -k.i3 * p * q])


def psi1(x: np.ndarray, k) -> np.ndarray:
    """Regressor of ``w2 = (wp, wq, wr)``, shape (3, 14): blockdiag(psi_p, psi_q, psi_r)."""
    p, q, r, alpha, beta = x[0], x[1], x[2], x[3], x[4]
    da = alpha - k.alpha0
    gz, _ = gravity_terms(x, k)
    out = np.zeros((3, 14))
    out[0, 0:6] = (beta, p, q, r, beta * da, r * da)
    out[1, 6:9] = (da, q, gz - p * beta)
    out[2, 9:14] = (beta, r, p, p * da, q)
    return out


def D(x: np.ndarray, wu: np.ndarray, k) -> np.ndarray:
    """Control effectiveness, shape (3, 3), columns (da, dr, de), from ``wu`` (7,)."""
    da = x[3] - k.alpha0
    return np.array([[wu[0] + wu[1] * da, wu[2], 0.0],
                     [0.0, 0.0, wu[3]],
                     [wu[4] + wu[5] * da, wu[6], 0.0]])


def Psi_u(x: np.ndarray, u: np.ndarray, k) -> np.ndarray:
    """Regressor of ``wu`` such that ``D(x, wu) u = Psi_u(x, u) wu``, shape (3, 7)."""
    dal = x[3] - k.alpha0
    a, r, e = u[0], u[1], u[2]
    out = np.zeros((3, 7))
    out[0, 0:3] = (a, a * dal, r)
    out[1, 3] = e
    out[2, 4:7] = (a, a * dal, r)
    return out


def F0(x: np.ndarray, k) -> np.ndarray:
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


def F1(x: np.ndarray, k) -> np.ndarray:
    """Regressor of ``w1 = (z_alpha, y_beta)`` in ``x1dot``, shape (4, 2)."""
    out = np.zeros((4, 2))
    out[0, 0] = x[3] - k.alpha0
    out[1, 1] = x[4]
    return out


def plant_only_x1dot(u: np.ndarray, plant_only: np.ndarray) -> np.ndarray:
    """Control forces the design neglects: ``z_delta_e de`` in alphadot, ``y_delta_a da + y_delta_r dr`` in betadot."""
    y_da, y_dr, z_de = plant_only
    return np.array([z_de * u[2], y_da * u[0] + y_dr * u[1], 0.0, 0.0])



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

    def trim_y(self, k) -> np.ndarray:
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

    def B(self, x: np.ndarray, k) -> np.ndarray:
        beta, phi, theta = x[4], x[5], x[6]
        return np.array([_row_phi(theta, phi),
                         (-beta, 1.0, 0.0),
                         (math.sin(k.alpha0) + x[3] - k.alpha0, 0.0, -math.cos(k.alpha0))])

    def Phi(self, x: np.ndarray, k) -> np.ndarray:
        return np.array([[0.0, 0.0], [x[3] - k.alpha0, 0.0], [0.0, x[4]]])

    def Phi0(self, x: np.ndarray, k) -> np.ndarray:
        phi, theta = x[5], x[6]
        ct = math.cos(theta)
        return np.array([0.0, k.g0_V * (ct * math.cos(phi) - math.cos(k.theta0)), k.g0_V * ct * math.sin(phi)])

    def jac_B(self, x: np.ndarray, od: np.ndarray, k) -> np.ndarray:
        J = np.zeros((3, 4))
        J[0, 2], J[0, 3] = _jac_row_phi(x[6], x[5], od)
        J[1, 1] = -od[0]
        J[2, 0] = od[0]
        return J

    def jac_Phi(self, x: np.ndarray, w1h: np.ndarray, k) -> np.ndarray:
        J = np.zeros((3, 4))
        J[1, 0] = w1h[0]
        J[2, 1] = w1h[1]
        return J

    def jac_Phi0(self, x: np.ndarray, k) -> np.ndarray:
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

    def B(self, x: np.ndarray, k) -> np.ndarray:
        phi, theta = x[5], x[6]
        return np.array([_row_phi(theta, phi),
                         (0.0, math.cos(phi), -math.sin(phi)),
                         (math.sin(k.alpha0) + x[3] - k.alpha0, 0.0, -math.cos(k.alpha0))])

    def Phi(self, x: np.ndarray, k) -> np.ndarray:
        return np.array([[0.0, 0.0], [0.0, 0.0], [0.0, x[4]]])

    def Phi0(self, x: np.ndarray, k) -> np.ndarray:
        return np.array([0.0, 0.0, k.g0_V * math.cos(x[6]) * math.sin(x[5])])

    def jac_B(self, x: np.ndarray, od: np.ndarray, k) -> np.ndarray:
        phi = x[5]
        J = np.zeros((3, 4))
        J[0, 2], J[0, 3] = _jac_row_phi(x[6], phi, od)
        J[1, 2] = -math.sin(phi) * od[1] - math.cos(phi) * od[2]
        J[2, 0] = od[0]
        return J

    def jac_Phi(self, x: np.ndarray, w1h: np.ndarray, k) -> np.ndarray:
        J = np.zeros((3, 4))
        J[2, 1] = w1h[1]
        return J

    def jac_Phi0(self, x: np.ndarray, k) -> np.ndarray:
        phi, theta = x[5], x[6]
        J = np.zeros((3, 4))
        J[2, 2] = k.g0_V * math.cos(theta) * math.cos(phi)
        J[2, 3] = -k.g0_V * math.sin(theta) * math.sin(phi)
        return J



OUTPUT_SETS = {cls.name: cls() for cls in (PhiAlphaBeta, PhiThetaBeta)}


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


def law(x, xi, command, out, k, cfg):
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
        raise ArithmeticError("B singular")
    Binv = np.linalg.inv(B)
    Phi = out.Phi(x, k)
    v = out.Phi0(x, k) - ycdot + K0 * e
    omega_d = Binv @ (-c11 * s - Phi @ w1h - v)                                   # Eq. 13

    cK = c11 + K0
    G = -cK[:, None] * out.C - out.jac_Phi(x, w1h, k) - out.jac_Phi0(x, k) - out.jac_B(x, omega_d, k)
    psi1d = -Binv @ G @ F1(x, k)  # Eq. 17
    omega_t = omega - omega_d
    w1h_dot = (Phi.T @ s + psi1d.T @ omega_t) / cfg.L1 if cfg.adapt else np.zeros(2)  # Eq. 21
    psi0d = Binv @ (G @ F0(x, k) + cK * ycdot - c11 * K0 * e - Phi @ w1h_dot + ycddot)
    ps1 = psi1(x, k)
    psi0a = psi0(x, k) - psi0d + psi1d @ w1h + ps1 @ w2h
    Dh = D(x, wuh, k)
    ratio = hadamard_ratio(Dh)
    if ratio < cfg.singular_tol:
        raise ArithmeticError("Dh singular")
    u = np.linalg.solve(Dh, -B.T @ s - psi0a - c22 * omega_t)                      # Eq. 21

    xi_dot = np.empty(XI_SIZE)
    xi_dot[XS] = e
    if cfg.adapt:
        xi_dot[W1H] = w1h_dot
        xi_dot[W2H] = ps1.T @ omega_t / cfg.L2                                    # Eq. 25
        xi_dot[WUH] = Psi_u(x, u, k).T @ omega_t / cfg.L3  # Eq. 25 (L3, as Eq. 38)
    else:
        xi_dot[3:] = 0.0
    return u, xi_dot, e, s, omega_d, omega_t, psi0d, psi1d


