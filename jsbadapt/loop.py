"""Closed-loop simulation of a plant under the law: :class:`Flight`, one loop step at a time, and
:func:`simulate`, a flight to its end.

The plant protocol: ``reset() -> x0`` (trimmed state), ``state() -> x``, ``known() -> Known``
(the law's constants, g0/V from the measured speed), ``V_fps()``, ``apply(u)`` (the law's u, rad,
deflection from trim), ``advance(dt)`` (it returns the plant's reading after the step),
``reading()`` (the tuple of :mod:`jsbadapt.record`'s READ_ layout: x, the surfaces' positions, V,
the height above ground, then the plant's own channels, named by ``channels`` where it has them;
the sampled loop's one read of the plant a step), ``surface_positions()`` (rad, absolute),
``trim_u`` (rad, the trim deflections); optionally ``stepper(dt)``, a function of u that applies
it and advances ``dt``, returning the reading (the loop's one call into the plant a step). A
continuous plant (``continuous = True``) also has
``xdot(x, u)``: plant, law and command generator are then integrated together by classical RK4
at the loop step (1 ms by default). Otherwise (or with ``sampled=True``) the law runs as a
sampled controller: each step it reads ``x``, writes ``u`` (held over the step), advances the
plant and integrates its own state by forward Euler and the command generator exactly (its
matrix exponential). The compiled steps are :mod:`jsbadapt.kernels`'.
"""

from __future__ import annotations

import collections
import time
from dataclasses import dataclass, field

import numpy as np

from . import command, sensor
from .errors import InputError
from .kernels import (continuous_step, departure_reason, entry, flight_constants, read_step, sampled_buffer,
                      step_targets, workspace)
from .law import OUT_U, LawConfig
from .maneuvers import Maneuver
from .outputs import output_set
from .record import READ_V, READ_X, RECORD_WIDTH, REC_SURFACES, REC_V, RunResult
from .sensor import measure_into


@dataclass(frozen=True)
class RunOptions:
    """How a run is flown.

    ``xi0`` is the law's initial state (see :func:`jsbadapt.law.initial_state`);
    ``w_true`` (23,), when known, adds the Lyapunov function U2 to the record. ``sampled``
    flies a continuous plant under the sampled law too, as JSBSim is flown. The sampled law may
    see the state through a sensor: ``sensor_noise`` (7,) standard deviations (rad, rad/s) of
    white noise drawn from ``sensor_seed``, and ``sensor_delay_steps`` loop steps of delay.
    """

    xi0: np.ndarray
    law: LawConfig = field(default_factory=LawConfig)
    rate_hz: float = 1000.0
    w_true: np.ndarray | None = None
    sampled: bool = False
    sensor_noise: np.ndarray | None = None
    sensor_delay_steps: int = 0
    sensor_seed: int = 0


class Flight:
    """``maneuver`` flown on ``plant`` under the law, one loop step a :meth:`step`.

    A step computes the law at the current state, applies its deflections (on the sampled loop,
    plus a ``residual``, or ``deflections`` in their place, rad), records the step and advances the
    plant a loop step. ``x`` (7,) is the state now; the arrays ``xi``, ``command`` (3, 3: yc, ycdot,
    ycddot) and ``u`` (3,) are the flight's own, updated in place; ``record`` holds every step flown
    (:mod:`jsbadapt.record`'s columns).
    ``steps`` is how many the maneuver has; ``stopped`` is true once the maneuver ended or the run
    diverged (then ``reason`` and ``diverged_at_s`` say why and when).
    """

    def __init__(self, plant, maneuver: Maneuver, options: RunOptions) -> None:
        self.wall0 = time.perf_counter()
        self.plant, self.maneuver, self.options = plant, maneuver, options
        self.outputs = output_set(maneuver.outputs)
        self.dt = 1.0 / options.rate_hz
        self.steps = int(round(maneuver.duration_s * options.rate_hz))
        self.continuous = getattr(plant, "continuous", False) and not options.sampled
        self.sensed = options.sensor_noise is not None or options.sensor_delay_steps > 0
        if self.sensed and self.continuous:
            raise InputError("sensor noise and delay need the law sampled: fly the surrogate with --sampled")
        # the plant's own channels (its reading's last values) in the record's last columns
        self.channels = tuple(getattr(plant, "channels", ()))
        self.record = np.zeros((self.steps + 1, RECORD_WIDTH + len(self.channels)))
        self.reason, self.diverged_at_s, self.recorded = "", None, self.steps + 1
        self.stopped = False
        self.loop_s = 0.0
        self._run = self._loop()
        next(self._run)           # set up, up to the first step

    def step(self, residual: np.ndarray | None = None, deflections: np.ndarray | None = None) -> bool:
        """Fly one loop step (``residual`` (3,) rad added to the law's deflections, or ``deflections``
        (3,) rad from trim applied instead of them, the record keeping the law's; sampled loop
        only); false once the flight has stopped."""
        if self.stopped:
            return False
        given = residual is not None or deflections is not None
        if given and self.continuous:
            raise InputError("a residual deflection needs the sampled loop: fly the surrogate sampled")
        try:
            self._run.send((residual, deflections) if given else None)
        except StopIteration:
            self.stopped = True
        return not self.stopped

    @property
    def x(self) -> np.ndarray:
        """The state now (7,): on the sampled loop the plant's, which the next step's kernel reads in."""
        return self._x if self.continuous else self.plant.state()

    def run(self) -> RunResult:
        """Fly to the end (or the divergence) and return the result."""
        collections.deque(self._run, maxlen=0)      # the loop's steps driven from C, not a Python loop
        self.stopped = True
        return self.result()

    def result(self) -> RunResult:
        """What has been flown so far."""
        return RunResult.from_record(
            self.record, self.recorded if self.stopped else self.step_index, self.options.w_true is not None,
            channels=self.channels, plant=self.plant.name, maneuver=self.maneuver, outputs=self.outputs,
            diverged=bool(self.reason), reason=self.reason, diverged_at_s=self.diverged_at_s,
            wall_time_s=time.perf_counter() - self.wall0, loop_wall_s=self.loop_s, dt_s=self.dt, plant_known=self.known)

    def _stop(self, reason: str, at_step: int, recorded: int) -> None:
        self.reason, self.diverged_at_s, self.recorded = reason, at_step * self.dt, recorded

    def _loop(self):
        """The loop, a generator: at each step's start it waits for what :meth:`step` sends, None or
        (residual, deflections) (its locals are the loop's state: a thousand steps a simulated second
        pay no attribute lookup)."""
        plant, options, R, dt, n_steps = self.plant, self.options, self.record, self.dt, self.steps
        cfg, gains = options.law, options.law.gains
        x = self._x = plant.reset()
        k = self.known = plant.known()
        kv = np.array(k, float)         # the kernels take it as an array: cheaper to pass
        starts, targets = self.maneuver.schedule(self.outputs.trim_y(k))
        poles = self.maneuver.command_coefficients
        segment = step_targets(starts, n_steps, dt).tolist()
        zc = self.command = command.at_rest(self.outputs.y(x))
        xi = self.xi = np.array(options.xi0, float)
        use_U2 = options.w_true is not None
        w_true = np.asarray(options.w_true if use_U2 else np.zeros(23), float)
        if self.sensed:
            noise = np.zeros(7) if options.sensor_noise is None else np.asarray(options.sensor_noise, float)
            rng = sensor.stream(options.sensor_seed)
            past = sensor.history(x, options.sensor_delay_steps)
        out_id = self.outputs.id
        # the kernel's compiled entry: its arguments' types are the same every step
        if self.continuous:
            ystars = [np.ascontiguousarray(row) for row in targets]     # rows once, not a view a step
            ws = workspace(len(xi))
            pw = (plant.params.w1, plant.params.w2, plant.params.wu, plant.params.plant_only)
            u = ws[0][0, OUT_U:OUT_U + 3]
            step = entry(continuous_step, R, 0, 0.0, x, xi, zc, ystars[0], poles, out_id, kv, gains, *pw, dt, w_true,
                         use_U2, *ws)
        else:
            # the flight's arrays become views of the kernel's one buffer, by name
            buffer, views = sampled_buffer(len(xi), np.asarray(targets, float))
            views.x[:], views.command[:], views.xi[:] = self._x, zc, xi
            x, xm, u, zc, xi = views.x, views.x_measured, views.u, views.command, views.xi
            self._x, self.command, self.xi = x, zc, xi
            reading = plant.reading()
            AB = np.column_stack(command.discretised(poles, dt))
            flight = flight_constants(k, k.g0_V * reading[READ_V], dt, AB, out_id, w_true if use_U2 else None,
                                      len(xi), self.sensed)
            step = entry(read_step, R, 0, reading, buffer, 0, flight, gains)
        self.u = u
        # methods looked up once
        apply, surfaces, V_fps, advance = plant.apply, plant.surface_positions, plant.V_fps, plant.advance
        # apply() and advance() in one call, where the plant has it
        step_under = plant.stepper(dt) if hasattr(plant, "stepper") else None
        continuous, sensed = self.continuous, self.sensed
        # a plant whose surfaces follow the command at once (the continuous surrogate flown sampled)
        # has them recorded after apply(); the others' are in the reading
        instant = getattr(plant, "continuous", False)
        S0 = REC_SURFACES
        self.step_index = 0
        sent = yield
        loop0 = time.perf_counter()
        try:
            for n in range(n_steps + 1):
                if continuous:
                    status, ratio = step(R, n, n * dt, x, xi, zc, ystars[segment[n]], poles, out_id, kv, gains, *pw, dt,
                                         w_true, use_U2, *ws)
                    if status:
                        self._stop(departure_reason(status, x, ratio, cfg.guard(status)), n, n)
                        return
                    apply(u)
                    s = surfaces()
                    R[n, S0], R[n, S0 + 1], R[n, S0 + 2], R[n, REC_V] = s[0], s[1], s[2], V_fps()
                    self.step_index = n + 1
                    sent = yield
                    continue
                if sensed:
                    x[:] = reading[READ_X:READ_X + 7]
                    measure_into(past, n, x, noise, rng.standard_normal(7), xm)
                status, ratio = step(R, n, reading, buffer, segment[n], flight, gains)
                if status:
                    self._stop(departure_reason(status, x, ratio, cfg.guard(status)), n, n)
                    return
                commanded = u
                if sent is not None:
                    added, instead = sent
                    commanded = instead if instead is not None else u + added
                if step_under is not None and n < n_steps:
                    reading = step_under(commanded)
                else:
                    apply(commanded)
                    if instant:
                        s = surfaces()
                        R[n, S0], R[n, S0 + 1], R[n, S0 + 2] = s[0], s[1], s[2]
                    if n == n_steps:
                        return
                    reading = advance(dt)
                self.step_index = n + 1
                sent = yield
        finally:
            self.loop_s = time.perf_counter() - loop0


def simulate(plant, maneuver: Maneuver, options: RunOptions) -> RunResult:
    """Fly ``maneuver`` on ``plant`` under the law; a divergence ends the run and is reported."""
    return Flight(plant, maneuver, options).run()
