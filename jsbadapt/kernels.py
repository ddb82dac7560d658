"""The loop's compiled steps: plant, law and command generator advanced one loop step.

:func:`continuous_step` integrates a continuous plant (Eq. 28), the law and the command
generator together by classical RK4; :func:`sampled_step` runs the law as a sampled controller
(its state by forward Euler, the command generator exactly) for a plant that advances itself,
and :func:`read_step` is it over a plant's one reading a step and the flight's arrays by name in
one buffer (:func:`sampled_buffer`), as the loop calls it. They record the step
(:mod:`jsbadapt.record`'s columns) and report why a run must stop (:data:`DEPARTURE_REASONS`). They are allocation-free: every scratch array comes from
:func:`workspace` (or the flight's buffer).
"""

from __future__ import annotations

import collections
import math

import numba
import numpy as np
from numba import njit

from . import model
from .command import derivative_into as command_rate_into
from .law import OUT_E, OUT_OT, OUT_S, OUT_U, OUT_XID, W1H, XI_SIZE, law_into, project_estimates
from .outputs import y_t
from .params import Known
from .record import (READ_AGL, READ_SURFACES, READ_V, READ_WIDTH, READ_X, RECORD_WIDTH, REC_E, REC_S, REC_SURFACES,
                     REC_T, REC_U, REC_U2, REC_V, REC_X, REC_XI, REC_OMEGA_T, REC_YC)

ALPHA_DEPARTURE_DEG = 45.0
BETA_DEPARTURE_DEG = 30.0
GROUND_CONTACT = 6      # the stop code of a plant whose reading puts it at or below the ground
DEPARTURE_REASONS = {
    1: "singular: B is singular", 2: "singular: Dh is singular", 3: "non-finite state or control",
    4: f"departure: |alpha| > {ALPHA_DEPARTURE_DEG:g} deg", 5: f"departure: |beta| > {BETA_DEPARTURE_DEG:g} deg",
    GROUND_CONTACT: "ground contact",
}
_ALPHA_LIM = math.radians(ALPHA_DEPARTURE_DEG)
_BETA_LIM = math.radians(BETA_DEPARTURE_DEG)
# one RK4 stage's row of the workspace: the law's outputs (law.OUT, then xi_dot), then the plant's
# dx/dt (7) and the command generator's dz/dt (9)
_XDOT, _ZDOT = 0, 7


@njit(cache=True, error_model="numpy", inline="always")
def departure_code(x):
    """0, or why this state ends a run: 3 non-finite, 4 alpha beyond 45 deg, 5 beta beyond 30 deg."""
    total = 0.0
    for v in x:
        total += v
    if not math.isfinite(total):
        return 3
    if abs(x[3]) > _ALPHA_LIM:
        return 4
    if abs(x[4]) > _BETA_LIM:
        return 5
    return 0


@njit(cache=True, error_model="numpy", inline="always")
def u_code(rows, row):
    """3 if the law's u in row ``row`` of ``rows`` is not finite."""
    return 0 if math.isfinite(rows[row, OUT_U] + rows[row, OUT_U + 1] + rows[row, OUT_U + 2]) else 3


def departure_reason(code: int, x: np.ndarray, ratio: float = math.nan, tol: float = math.nan) -> str:
    """The words for a stop ``code`` at state ``x`` (``ratio``: B's or Dh's Hadamard ratio)."""
    if code in (1, 2):
        return f"singular: {'B' if code == 1 else 'Dh'} is singular (Hadamard ratio {ratio:.3g} < {tol:g})"
    if code == 4:
        return f"departure: |alpha| = {math.degrees(abs(x[3])):.1f} deg > {ALPHA_DEPARTURE_DEG:g} deg"
    if code == 5:
        return f"departure: |beta| = {math.degrees(abs(x[4])):.1f} deg > {BETA_DEPARTURE_DEG:g} deg"
    return DEPARTURE_REASONS[code]


def entry(kernel, *args):
    """``kernel``'s compiled entry for the types of ``args``: called with arguments of those types it
    skips the dispatcher's type resolution (about a microsecond a call of a dozen arguments, half
    of such a call); the kernel itself when the JIT is off."""
    compile_for = getattr(kernel, "compile", None)
    if compile_for is None:
        return kernel
    return compile_for(tuple(numba.typeof(a) for a in args))


# a sampled flight's constants for :func:`read_step`, one record: the law's Known (9, its fields in
# order), g0 (ft/s^2), the loop step dt (s), the command generator's [Ad | Bd] (3, 4), the output
# set's id, the true parameters (23) whose U2 is recorded where use_U2, the size of the law's
# state, and whether the law sees a sensor's measurement in place of the state
FLIGHT = np.dtype([("known", np.float64, 9), ("g0", np.float64), ("dt", np.float64),
                   ("command_map", np.float64, (3, 4)), ("output_set", np.int64), ("w_true", np.float64, 23),
                   ("use_U2", np.bool_), ("n_xi", np.int64), ("sensed", np.bool_)])
def flight_constants(known: Known, g0: float, dt: float, command_map: np.ndarray, output_set: int,
                     w_true: np.ndarray | None, n_xi: int, sensed: bool) -> np.ndarray:
    """The record (1,) of :data:`FLIGHT` for these constants (``w_true`` None: no U2)."""
    f = np.zeros(1, FLIGHT)
    f["known"], f["g0"], f["dt"], f["command_map"] = np.array(known, float), g0, dt, command_map
    f["output_set"], f["n_xi"], f["sensed"] = output_set, n_xi, sensed
    if w_true is not None:
        f["w_true"], f["use_U2"] = w_true, True
    if numba.config.DISABLE_JIT:     # plain numpy: a record's fields by attribute need a recarray
        f = f.view(np.recarray)
    return f


@njit(cache=True)
def _row_width(n_xi):
    """The width of a row of the law's outputs (law.OUT, then xi_dot) and the plant's and the
    command generator's rates (7 and 9)."""
    return OUT_XID + n_xi + 16


def workspace(n_xi: int) -> tuple:
    """Scratch of the compiled steps for a law state of ``n_xi``: ``(rows, stage_x, stage_xi,
    stage_command)``, per RK4 stage a row of the law's outputs then the plant's dx/dt (7) and the
    command generator's dz/dt (9); and one stage's state, law state and generator state."""
    return np.zeros((4, _row_width(n_xi))), np.zeros(7), np.zeros(n_xi), np.zeros((3, 3))


# a sampled flight's arrays by name, views of its one buffer (:func:`sampled_views`): the state x
# (7,), the state the law measures (7,), the law's u (3,), the command generator's state (3, 3:
# yc, ycdot, ycddot), the law's state xi, the law's rows (4, width) and the maneuver's targets
# (segments, 3)
SampledFlight = collections.namedtuple("SampledFlight", "x x_measured u command xi rows targets")
_FIXED_SIZE = 7 + 7 + 3 + 9     # x, x_measured, u, command


@njit(cache=True, inline="always")
def sampled_views(buffer, n_xi):
    """The :class:`SampledFlight` of ``buffer`` (:func:`sampled_buffer`) for a law state of ``n_xi``:
    its arrays in order, each a view of the buffer, the targets what is left after the rows."""
    width = _row_width(n_xi)
    x, rest = buffer[:7], buffer[7:]
    x_measured, rest = rest[:7], rest[7:]
    u, rest = rest[:3], rest[3:]
    command, rest = rest[:9].reshape((3, 3)), rest[9:]
    xi, rest = rest[:n_xi], rest[n_xi:]
    rows, targets = rest[:4 * width].reshape((4, width)), rest[4 * width:]
    return SampledFlight(x, x_measured, u, command, xi, rows, targets.reshape((len(targets) // 3, 3)))


def sampled_buffer(n_xi: int, targets: np.ndarray) -> tuple[np.ndarray, SampledFlight]:
    """A sampled flight's one buffer (:func:`read_step` takes it: an array costs a tenth of a
    microsecond to pass) and its arrays by name (:func:`sampled_views`), zero but the maneuver's
    ``targets`` (segments, 3)."""
    buffer = np.zeros(_FIXED_SIZE + n_xi + 4 * _row_width(n_xi) + targets.size)
    views = sampled_views(buffer, n_xi)
    views.targets[:] = targets
    return buffer, views


def step_targets(starts: np.ndarray, n_steps: int, dt: float) -> np.ndarray:
    """Segment index of each step: targets switch on the loop's grid, at the step that starts at
    (or within half a step of) a switch time."""
    t = np.arange(n_steps + 1) * dt
    return np.searchsorted(starts, t + 0.5 * dt, side="right") - 1


@njit(cache=True, error_model="numpy")
def known_from(values, g0_V):
    """The :class:`~jsbadapt.params.Known` of ``values`` (9,: its fields in order) with g0/V ``g0_V``."""
    return Known(values[0], values[1], values[2], values[3], values[4], g0_V, values[6], values[7], values[8])


@njit(cache=True, error_model="numpy", inline="always")
def _record(record, step, t, x, command, rows, row, xi, gains, w_true, use_U2):
    """Row ``step`` of ``record`` from the state and the law's outputs in row ``row`` of ``rows``."""
    record[step, REC_T] = t
    for i in range(7):
        record[step, REC_X + i] = x[i]
    for i in range(3):
        record[step, REC_YC + i] = command[0, i]
        record[step, REC_E + i] = rows[row, OUT_E + i]
        record[step, REC_U + i] = rows[row, OUT_U + i]
        record[step, REC_S + i] = rows[row, OUT_S + i]
        record[step, REC_OMEGA_T + i] = rows[row, OUT_OT + i]
    for i in range(XI_SIZE):
        record[step, REC_XI + i] = xi[i]
    if use_U2:      # controller.md's U2 for the true parameters w_true (23,)
        L = gains[0].L
        U2 = 0.0
        for i in range(3):
            U2 += rows[row, OUT_S + i] ** 2 + rows[row, OUT_OT + i] ** 2
        for i in range(23):
            U2 += L[i] * (w_true[i] - xi[W1H.start + i]) ** 2      # L1, L2, L3 in xi's order
        record[step, REC_U2] = 0.5 * U2


@njit(cache=True, error_model="numpy")
def rk4_stages(x, xi, command, target, poles, output_set, known, gains, w1, w2, wu, plant_only, dt,
                rows, stage_x, stage_xi, stage_command):
    """The four RK4 stages of plant (Eq. 28 with parameters w1, w2, wu, plant_only), law and command
    generator, into ``rows`` (one row a stage: the law's outputs, then dx/dt and dz/dt). Returns
    ``(status, ratio)``; a nonzero status (1 B or 2 Dh singular) stops at that stage with the first
    stage's outputs kept."""
    n = len(xi)
    end = OUT_XID + n
    trig = model.trig_t(x, known)
    status, ratio = law_into(x, xi, command, output_set, known, gains, rows, 0, trig)
    if status != 0:
        return status, ratio
    model.xdot_into(x, (rows[0, 0], rows[0, 1], rows[0, 2]), w1, w2, wu, plant_only, known, rows, 0, end + _XDOT, trig)
    command_rate_into(command, target, poles, rows, 0, end + _ZDOT)
    ratio0 = ratio
    for st in range(1, 4):
        c = dt if st == 3 else 0.5 * dt
        for i in range(7):
            stage_x[i] = x[i] + c * rows[st - 1, end + _XDOT + i]
        for i in range(n):
            stage_xi[i] = xi[i] + c * rows[st - 1, OUT_XID + i]
        for i in range(3):
            for j in range(3):
                stage_command[i, j] = command[i, j] + c * rows[st - 1, end + _ZDOT + 3 * i + j]
        trig = model.trig_t(stage_x, known)
        status, ratio = law_into(stage_x, stage_xi, stage_command, output_set, known, gains, rows, st, trig)
        if status != 0:
            return status, ratio
        model.xdot_into(stage_x, (rows[st, 0], rows[st, 1], rows[st, 2]), w1, w2, wu, plant_only, known, rows, st,
                        end + _XDOT, trig)
        command_rate_into(stage_command, target, poles, rows, st, end + _ZDOT)
    return 0, ratio0


@njit(cache=True, error_model="numpy")
def rk4_apply(x, xi, command, dt, rows):
    """x, xi, command (in place) advanced by the stages in ``rows``."""
    n = len(xi)
    end = OUT_XID + n
    w = dt / 6.0
    for i in range(7):
        j = end + _XDOT + i
        x[i] += w * (rows[0, j] + 2.0 * rows[1, j] + 2.0 * rows[2, j] + rows[3, j])
    for i in range(n):
        j = OUT_XID + i
        xi[i] += w * (rows[0, j] + 2.0 * rows[1, j] + 2.0 * rows[2, j] + rows[3, j])
    for i in range(3):
        for m in range(3):
            j = end + _ZDOT + 3 * i + m
            command[i, m] += w * (rows[0, j] + 2.0 * rows[1, j] + 2.0 * rows[2, j] + rows[3, j])


@njit(cache=True, error_model="numpy")
def continuous_step(record, step, t, x, xi, command, target, poles, output_set, known_values, gains, w1, w2, wu,
                    plant_only, dt, w_true, use_U2, rows, stage_x, stage_xi, stage_command):
    """Record step ``step`` and integrate plant, law and command generator over it by RK4, in place.
    ``known_values`` (9,) is the :class:`~jsbadapt.params.Known` as an array (a named tuple costs a
    microsecond to pass, an array a tenth of it).

    Returns ``(status, ratio)``; the law's outputs at the step's start are ``rows[0]``.
    """
    known = known_from(known_values, known_values[5])
    departed = departure_code(x)        # the state alone, before the law: a departure is reported as such
    status, ratio = rk4_stages(x, xi, command, target, poles, output_set, known, gains, w1, w2, wu, plant_only, dt,
                                rows, stage_x, stage_xi, stage_command)
    if departed != 0:
        status = departed
    elif status == 0:
        status = u_code(rows, 0)
    if status != 0:
        return status, ratio
    _record(record, step, t, x, command, rows, 0, xi, gains, w_true, use_U2)
    rk4_apply(x, xi, command, dt, rows)
    project_estimates(xi, gains)
    return 0, ratio


@njit(cache=True, error_model="numpy", inline="always")
def sampled_step(record, step, dt, x, x_measured, xi, command, u, target, command_map, output_set, known_values,
                 g0_V, gains, w_true, rows):
    """The law as a sampled controller: record step ``step`` (at ``step dt``) and, in place, set
    ``u`` to hold over the next step, advance the law's state ``xi`` by forward Euler and the
    command generator ``command`` exactly (``command_map`` = [Ad | Bd], 3 x 4, on (yc, ycdot,
    ycddot) and the target). The law sees ``x_measured``; the record and the departure checks use
    the true ``x``. ``known_values`` (9,) is the :class:`~jsbadapt.params.Known` as an array, ``g0_V``
    g0 over the measured speed (1/s), which replaces its own; ``w_true``
    (23,) or empty; the law writes row 0 of ``rows``. Returns ``(status, ratio)``; arrays are
    updated only when it is 0. (Few arguments: each costs its unboxing, a thousand times a
    simulated second.)"""
    t = step * dt
    use_U2 = len(w_true) == 23
    k = known_from(known_values, g0_V)
    status = departure_code(x)          # a departed state is reported as such, whatever the law says
    if status != 0:
        return status, math.nan
    status, ratio = law_into(x_measured, xi, command, output_set, k, gains, rows, 0, model.trig_t(x_measured, k))
    if status == 0:
        status = u_code(rows, 0)
    if status != 0:
        return status, ratio
    _record(record, step, t, x, command, rows, 0, xi, gains, w_true, use_U2)
    y = y_t(output_set, x)
    for i in range(3):
        record[step, REC_E + i] = y[i] - command[0, i]        # the true tracking error
        u[i] = rows[0, OUT_U + i]
    for j in range(3):
        z0, z1, z2 = command[0, j], command[1, j], command[2, j]
        for i in range(3):
            command[i, j] = (command_map[i, 0] * z0 + command_map[i, 1] * z1 + command_map[i, 2] * z2
                             + command_map[i, 3] * target[j])
    for i in range(len(xi)):
        xi[i] += dt * rows[0, OUT_XID + i]
    project_estimates(xi, gains)
    return 0, ratio


@njit(cache=True, error_model="numpy")
def read_step(record, step, reading, buffer, segment, flight, gains):
    """:func:`sampled_step` from a plant's ``reading`` (a tuple, :mod:`jsbadapt.record`'s READ_
    layout: x, the surfaces, V, the height above ground, then the plant's own channels), the
    flight's arrays in one buffer ``buffer`` (:func:`sampled_buffer`; the target the one of maneuver
    segment ``segment``) and its constants one record ``flight`` (:data:`FLIGHT`): x is set from
    the reading, the law sees the measured state where ``flight`` says sensed (x itself otherwise),
    and the record's row ``step`` also takes the surfaces, V and the plant's channels (in the
    columns after RECORD_WIDTH). Returns ``(status, ratio)``, status GROUND_CONTACT at or below the
    ground."""
    f = flight[0]
    a = sampled_views(buffer, f.n_xi)
    x = a.x
    for i in range(7):
        x[i] = reading[READ_X + i]
    if reading[READ_AGL] <= 0.0:
        return GROUND_CONTACT, math.nan
    V = reading[READ_V]
    status, ratio = sampled_step(record, step, f.dt, x, a.x_measured if f.sensed else x, a.xi, a.command, a.u,
                                 a.targets[segment], f.command_map, f.output_set, f.known, f.g0 / V, gains,
                                 f.w_true[:23 if f.use_U2 else 0], a.rows)
    if status == 0:
        for i in range(3):
            record[step, REC_SURFACES + i] = reading[READ_SURFACES + i]
        record[step, REC_V] = V
        for i in range(READ_WIDTH, len(reading)):
            record[step, RECORD_WIDTH + i - READ_WIDTH] = reading[i]
    return status, ratio
