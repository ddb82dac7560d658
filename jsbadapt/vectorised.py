"""Many surrogate cases flown at once in one compiled program: the figures of
:func:`jsbadapt.loop.simulate` on the continuous surrogate, without the time series."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import model
from .kernels import rk4_apply, rk4_stages, u_code, departure_code, departure_reason, step_targets, workspace
from .law import OUT_E, OUT_U, LawConfig, project_estimates
from .maneuvers import Maneuver
from .outputs import output_set, y_t
from .params import Known


@njit(cache=True, error_model="numpy")
def _batch_kernel(X0, XI0, K, W1, W2, WU, PO, segment, targets, poles, output_set, gains, dt, n_steps,
                  e_max, u_max, p_max, e_final, status, t_fail, fail_x, fail_ratio, samples,
                  rows, stage_x, stage_xi, stage_command):
    """Case c of N: its initial state X0[c] (7,), law state XI0[c], Known K[c] (9,), true
    parameters W1[c], W2[c], WU[c], PO[c] (plant-only forces); targets[c] (segments, 3) switched
    at the steps of ``segment``. Writes each case's figures into the (N, ...) output arrays."""
    for c in range(X0.shape[0]):
        known = Known(K[c, 0], K[c, 1], K[c, 2], K[c, 3], K[c, 4], K[c, 5], K[c, 6], K[c, 7], K[c, 8])
        x, xi = X0[c].copy(), XI0[c].copy()
        w1, w2, wu, po = W1[c], W2[c], WU[c], PO[c]      # views taken once a case, not once a step
        ystar, seg = targets[c, 0], 0
        command = np.zeros((3, 3))
        y = y_t(output_set, x)
        for j in range(3):
            command[0, j] = y[j]
        for n in range(n_steps + 1):
            st = departure_code(x)
            if segment[n] != seg:
                seg = segment[n]
                ystar = targets[c, seg]
            if st == 0:
                st, ratio = rk4_stages(x, xi, command, ystar, poles, output_set, known, gains, w1, w2, wu, po, dt,
                                        rows, stage_x, stage_xi, stage_command)
            if st == 0:
                st = u_code(rows, 0)
            if st != 0:
                status[c], t_fail[c], fail_ratio[c] = st, n * dt, ratio if st < 3 else math.nan
                for j in range(7):
                    fail_x[c, j] = x[j]
                break
            samples[c] = n + 1
            for j in range(3):
                e_max[c, j] = max(e_max[c, j], abs(rows[0, OUT_E + j]))
                u_max[c, j] = max(u_max[c, j], abs(rows[0, OUT_U + j]))
                e_final[c, j] = abs(rows[0, OUT_E + j])       # the last sample's, as a single run's summary
            p_max[c] = max(p_max[c], abs(x[0]))
            if n == n_steps:
                break
            rk4_apply(x, xi, command, dt, rows)
            project_estimates(xi, gains)


def simulate_surrogate_batch(truths: list, maneuver: Maneuver, xi0: np.ndarray, cfg: LawConfig,
                             rate_hz: float = 1000.0) -> dict:
    """Fly one maneuver on N surrogate plants at once, plant and law integrated together as in
    :func:`simulate` (the same figures, without the time series).

    ``truths``: N parameter sets; ``xi0`` (N, 26) the law's initial states. Returns arrays with a
    leading case axis: ``e_max_deg``, ``u_max_deg``, ``final_error_deg`` (N, 3), ``p_max_deg_s``,
    ``diverged``, ``diverged_at_s``, ``samples``, ``sim_time_s`` (N,) and ``reason`` (N strings).
    """
    N = len(truths)
    out = output_set(maneuver.outputs)
    ks = [p.known for p in truths]
    X0 = np.array([model.trim_state(p) for p in truths])
    dt = 1.0 / rate_hz
    n_steps = int(round(maneuver.duration_s * rate_hz))
    starts = maneuver.schedule(out.trim_y(ks[0]))[0]
    targets = np.array([maneuver.schedule(out.trim_y(k))[1] for k in ks])
    e_max, u_max, e_final = np.zeros((N, 3)), np.zeros((N, 3)), np.full((N, 3), np.nan)
    p_max, status, t_fail = np.zeros(N), np.zeros(N, dtype=np.int64), np.full(N, np.nan)
    fail_x, fail_ratio, samples = np.zeros((N, 7)), np.full(N, np.nan), np.zeros(N, dtype=np.int64)
    _batch_kernel(X0, np.ascontiguousarray(xi0, float), np.array(ks, float), np.array([p.w1 for p in truths]),
                  np.array([p.w2 for p in truths]), np.array([p.wu for p in truths]),
                  np.array([p.plant_only for p in truths]), step_targets(starts, n_steps, dt), targets,
                  maneuver.command_coefficients, out.id, cfg.gains, dt, n_steps,
                  e_max, u_max, p_max, e_final, status, t_fail, fail_x, fail_ratio, samples,
                  *workspace(xi0.shape[1]))
    return {"e_max_deg": np.degrees(e_max), "u_max_deg": np.degrees(u_max), "p_max_deg_s": np.degrees(p_max),
            "final_error_deg": np.degrees(e_final), "diverged": status != 0,
            "diverged_at_s": t_fail, "samples": samples, "sim_time_s": np.maximum(samples - 1, 0) * dt,
            "reason": [departure_reason(int(c), fail_x[i], fail_ratio[i], cfg.guard(int(c))) if c else ""
                       for i, c in enumerate(status)]}
