"""Loop-at-a-time stability margins of the law at each actuator, linearised about trim.

The law, its estimates frozen at the identified set (the point the adaptation is meant to reach),
is linearised about level trim on the Eq. 28 model of the aircraft at that flight condition and
sampled as it flies on JSBSim: the plant discretised at the FDM's rate (zero-order hold,
``control.c2d``), the law's command held over its N FDM steps, the first of which still moves the
aircraft with the previous command (JSBSim's frame order: a whole law step of delay when the FDM
runs at the law's rate), the law's integral of the error integrated by forward Euler. At each actuator in turn the loop is
broken (the other two closed) and the margins of the return ratio ``L = -u_cmd / u_applied`` are
read from its frequency response (python-control's ``frequency_response``, on a dense grid up to
the Nyquist frequency; ``control.margin`` was not used: on these 13-state sampled loops it
returned crossovers where the response is not on the negative real axis). The classic requirement
is 6 dB of gain and 45 deg of phase; where the loop is conditionally stable (the aircraft unstable
with that actuator's loop open, as in pitch at FC2) the nearest gain margin can be a gain reduction
(negative dB).
"""

from __future__ import annotations

import math

import numpy as np

from . import model
from .law import law
from .outputs import output_set

ACTUATORS = ("aileron", "rudder", "elevator")


def _jacobian(f, x0: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of ``f`` (vector to vector) at ``x0``, shape (len(f(x0)), len(x0))."""
    cols = []
    for i in range(len(x0)):
        d = np.zeros(len(x0))
        d[i] = h
        cols.append((f(x0 + d) - f(x0 - d)) / (2 * h))
    return np.column_stack(cols)


def sampled_loop(truth, outputs: str, cfg, rate_hz: float, fdm_steps: int):
    """The linearised sampled loop about trim as discrete matrices, one law step ``1 / rate_hz``.

    Returns ``(A, B, K)``: the open-loop state ``z = (x (7), xs (3), u_prev (3))`` (rad, rad/s)
    evolves as ``z+ = A z + B u_applied`` and the law commands ``u_cmd = K z``. JSBSim runs
    ``fdm_steps`` steps a law step: over the first the previous command ``u_prev`` acts, over the
    others the new one, ``x+ = Af^N x + Af^(N-1) Bf u_prev + sum_{j<N-1} Af^j Bf u_applied``.
    """
    import control

    k = truth.known
    out = output_set(outputs)
    x0 = model.trim_state(truth)
    # the law's whole state under cfg (the least-squares law reads its filters and clock past the
    # estimates), at rest at t = 0, where the identification input is still zero
    xi0 = np.zeros(cfg.xi_size)
    xi0[3:26] = truth.w
    zc = np.zeros((3, 3))
    zc[0] = out.y(x0)
    dt = 1.0 / rate_hz
    J = _jacobian(lambda v: model.xdot(v[:7], v[7:], truth, k), np.r_[x0, np.zeros(3)])
    sysd = control.c2d(control.ss(J[:, :7], J[:, 7:], np.eye(7), np.zeros((7, 3))), dt / fdm_steps, method="zoh")
    Af, Bf = np.asarray(sysd.A), np.asarray(sysd.B)
    powers = [np.eye(7)]
    for _ in range(fdm_steps):
        powers.append(Af @ powers[-1])
    Bnew = sum((powers[j] @ Bf for j in range(fdm_steps - 1)), np.zeros((7, 3)))

    def command(v):
        xi = xi0.copy()
        xi[0:3] = v[7:10]
        return law(v[:7], xi, zc, out, k, cfg).u
    K = _jacobian(command, np.r_[x0, np.zeros(3)])                      # (3, 10)
    Cy = _jacobian(lambda x: out.y(x), x0)                              # (3, 7)
    A, B = np.zeros((13, 13)), np.zeros((13, 3))
    A[:7, :7], A[:7, 10:13] = powers[fdm_steps], powers[fdm_steps - 1] @ Bf
    A[7:10, :7], A[7:10, 7:10] = dt * Cy, np.eye(3)
    B[:7], B[10:13] = Bnew, np.eye(3)
    Kz = np.zeros((3, 13))
    Kz[:, :10] = K
    return A, B, Kz


def loop_margins(L, dt: float, points: int = 20000) -> tuple[float, float, float, float]:
    """``(gain_margin_db, phase_margin_deg, phase_crossover_rad_s, gain_crossover_rad_s)`` of the
    discrete return ratio ``L`` (negative feedback, 1 + L = 0 at the stability boundary): the gain
    margin nearest 0 dB over the crossings of the negative real axis, the least phase margin over
    the crossings of the unit circle (inf where there is none)."""
    import control

    w = np.logspace(-2, math.log10(math.pi / dt), points)
    fr = control.frequency_response(L, w)
    Lw = fr.magnitude.ravel() * np.exp(1j * fr.phase.ravel())
    gm_db, wg = math.inf, math.nan
    for j in np.nonzero(np.sign(Lw.imag[:-1]) != np.sign(Lw.imag[1:]))[0]:
        f = Lw.imag[j] / (Lw.imag[j] - Lw.imag[j + 1])         # linear between the grid points
        re = Lw.real[j] + f * (Lw.real[j + 1] - Lw.real[j])
        if re < 0:
            g = -20 * math.log10(-re)
            if abs(g) < abs(gm_db):
                gm_db, wg = g, w[j] + f * (w[j + 1] - w[j])
    pm, wp = math.inf, math.nan
    mag = np.abs(Lw)
    for j in np.nonzero(np.sign(mag[:-1] - 1) != np.sign(mag[1:] - 1))[0]:
        f = (mag[j] - 1) / (mag[j] - mag[j + 1])
        ang = math.degrees(abs(np.angle(Lw[j] + f * (Lw[j + 1] - Lw[j]))))
        if 180 - ang < pm:
            pm, wp = 180 - ang, w[j] + f * (w[j + 1] - w[j])
    return gm_db, pm, wg, wp


def margins(truth, outputs: str, cfg, rate_hz: float, fdm_steps: int) -> tuple[list[dict], float]:
    """Per actuator ``gain_margin_db``, ``phase_margin_deg`` and the crossover frequencies (rad/s)
    of the loop broken there, the others closed (:func:`loop_margins`); and the largest pole
    magnitude of the loop with all three closed (the output set's uncontrolled attitude, theta for
    (phi, alpha, beta), alpha for (phi, theta, beta), is its zero dynamics: a pole within about
    1e-5 of the unit circle)."""
    import control

    A, B, K = sampled_loop(truth, outputs, cfg, rate_hz, fdm_steps)
    dt = 1.0 / rate_hz
    rows = []
    for i, name in enumerate(ACTUATORS):
        others = [j for j in range(3) if j != i]
        Acl = A + B[:, others] @ K[others]          # the other two closed: u_applied_j = K_j z
        gm, pm, wg, wp = loop_margins(control.ss(Acl, B[:, [i]], -K[[i]], np.zeros((1, 1)), dt), dt)
        rows.append({"actuator": name, "gain_margin_db": gm, "phase_margin_deg": pm,
                     "gain_crossover_rad_s": wp, "phase_crossover_rad_s": wg})
    return rows, float(np.abs(np.linalg.eigvals(A + B @ K)).max())


def table(rows: list[dict]) -> str:
    lines = [f"{'actuator':<10} {'gain margin (dB)':>17} {'phase margin (deg)':>19} {'crossover (rad/s)':>18}"]
    for r in rows:
        lines.append(f"{r['actuator']:<10} {r['gain_margin_db']:17.1f} {r['phase_margin_deg']:19.1f} "
                     f"{r['gain_crossover_rad_s']:18.2f}")
    return "\n".join(lines)
