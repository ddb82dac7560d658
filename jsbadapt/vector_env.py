"""``jsbadapt/RollCoupledSurrogate-v0`` vectorised: N surrogate aircraft under the law in one
compiled step (``gymnasium.make_vec("jsbadapt/RollCoupledSurrogate-v0", num_envs=N,
vectorization_mode="vector_entry_point")``).

Each of the N sub-environments is :class:`jsbadapt.envs.RollCoupledEnv` on the surrogate: the same
options (sensor noise and delay and ``surface_limits`` included), action, observation, reward and
guards (see :mod:`jsbadapt.envs`), stepped by :func:`jsbadapt.kernels.sampled_step`, the sensor's
:func:`jsbadapt.sensor.measure_into`, the plant's :func:`jsbadapt.surrogate.advance_into` and
:func:`jsbadapt.surrogate.actuate_into` for all of them in one call. Sub-environment i has its own
random stream, seeded as Gymnasium's synchronous vectorisation seeds its copies (``reset(seed=s)``:
sub-environment i as the single environment's ``reset(seed=s + i)``; a list: one seed each), and
draws from it what the single environment draws each episode (the ``target_scale`` factors, the
sensor's seed), its sensor noise from its own stream. An ended sub-environment is reset on its next
step (Gymnasium's next-step autoreset: that step returns the reset observation, reward 0, and the
episode's new draws). ``info`` is the single environments' infos batched as Gymnasium batches them
(each key with its mask ``_key``): ``t_s``, ``target_scale`` on a reset, ``reason`` and
``diverged_at_s`` on a termination.
"""

from __future__ import annotations

import math

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from numba import njit

from . import command, sensor
from .case import make_plant, sensor_options
from .envs import EFFORT_WEIGHT, ERROR_SCALE_RAD, OBSERVATION, RollCoupledEnv, scaled_targets
from .errors import InputError
from .kernels import departure_reason, sampled_step, step_targets, workspace
from .outputs import output_set, y_t
from .record import RECORD_WIDTH
from .surrogate import actuate_into, actuator_bounds, advance_into

TRUNCATED = -1      # a sub-environment's status once its maneuver has ended
RESETTING = -2      # ... on the step that resets it
NOISE_BLOCK = 256   # sensor-noise draws taken from a sub-environment's stream at a time (256 steps' worth)


@njit(cache=True, error_model="numpy")
def vector_step(X, XI, Z, U, S, action, raw, steps, n_steps, segment, targets, command_map, out_id, known, g0_V,
                gains, w1, w2, wu, plant_only, dt, n_sub, lower, upper, actuated, trim_u, limits, rate_limits,
                sensed, past, noise, draws, XM, obs, reward, status, ratio, record, rows, stage):
    """One law step of each running sub-environment (``status`` 0), in place: the state ``X`` (N, 7),
    law state ``XI``, command generator ``Z`` (N, 3, 3), the law's deflections ``U`` (N, 3) and step
    counters ``steps``; ``action`` (N, 3) rad added to the law's deflections (``raw``: replacing
    them); the maneuver's ``targets`` (N, segments, 3) rad. Where ``actuated`` the surfaces ``S``
    (N, 3, rad from ``trim_u``) follow the command within ``limits`` and ``rate_limits``
    (:func:`actuate_into`), else they are the command. Where ``sensed`` the law sees ``XM`` (N, 7),
    the sensor's measurement from its memory ``past`` (N, d + 1, 7) and the sub-environment's
    standard normals ``draws`` (block, N, 7), step n's at n modulo the block, times ``noise`` (7,).
    Then ``obs`` (N, 16), ``reward`` (N,), and ``status`` (a guard's code, or :data:`TRUNCATED`
    after the maneuver's last step) with the law's Hadamard ``ratio``; a guard's observation and
    reward are made finite as :class:`jsbadapt.envs.RollCoupledEnv` makes them (0, -1e6)."""
    empty = np.zeros(0)
    block = draws.shape[0]
    ua = np.zeros(3)
    xs = np.zeros(7)
    for c in range(X.shape[0]):
        if status[c] != 0:
            continue
        x, z, u, n = X[c], Z[c], U[c], steps[c]
        xm = x
        if sensed:
            xm = XM[c]
            sensor.measure_into(past[c], n, x, noise, draws[n % block, c], xm)
        st, rt = sampled_step(record, 0, dt, x, xm, XI[c], z, u, targets[c, segment[n]], command_map, out_id, known,
                              g0_V, gains, empty, rows)
        effort = 0.0
        for i in range(3):
            effort += (action[c, i] / (upper[i] if action[c, i] >= 0 else -lower[i])) ** 2
        if st != 0:            # a guard: nothing moved, the observation is the state it stopped at
            status[c], ratio[c] = st, rt
        elif n == n_steps:
            status[c] = TRUNCATED
        else:                  # the surrogate's advance, the surfaces held, then their move
            for i in range(3):
                ua[i] = action[c, i] if raw else u[i] + action[c, i]
            advance_into(x, S[c] if actuated else ua, w1, w2, wu, plant_only, known, dt, n_sub, stage, xs)
            if actuated:
                actuate_into(S[c], ua, trim_u, limits, rate_limits, dt)
            steps[c] = n + 1
        y = y_t(out_id, x)
        err = 0.0
        for i in range(7):
            obs[c, i] = x[i]
        for i in range(3):
            obs[c, 7 + i] = z[0, i]
            obs[c, 10 + i] = y[i] - z[0, i]
            obs[c, 13 + i] = u[i]
            err += (obs[c, 10 + i] / ERROR_SCALE_RAD) ** 2
        reward[c] = -(err + EFFORT_WEIGHT * effort)
        if status[c] > 0:      # as the single environment ends an episode: finite figures
            if not math.isfinite(reward[c]):
                reward[c] = -1e6
            for i in range(obs.shape[1]):
                if not math.isfinite(obs[c, i]):
                    obs[c, i] = 0.0


class RollCoupledSurrogateVectorEnv(gymnasium.vector.VectorEnv):
    """``num_envs`` copies of the surrogate environment of :mod:`jsbadapt.envs` (the same options),
    stepped together by one compiled kernel; see the module's docstring."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, residual: bool = True, target_scale=None, plant: str = "surrogate",
                 **case_options) -> None:
        if plant != "surrogate":
            raise InputError("the vectorised environment flies the surrogate")
        self.single = RollCoupledEnv("surrogate", residual, target_scale, **case_options)   # options checked once
        self.case, self.prepared = self.single.case, self.single.prepared
        p, truth = self.prepared, self.prepared.truth
        self.truth = truth
        self.num_envs, self.raw = int(num_envs), not residual
        self.lower, self.upper = self.single.lower, self.single.upper
        self.single_action_space = self.single.action_space
        self.single_observation_space = self.single.observation_space
        self.action_space = spaces.Box(np.tile(self.lower, (self.num_envs, 1)),
                                       np.tile(self.upper, (self.num_envs, 1)), dtype=np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(self.num_envs, len(OBSERVATION)),
                                            dtype=np.float64)
        self.outputs = output_set(p.maneuver.outputs)
        k = self.known = truth.known
        self.dt = 1.0 / self.case.rate_hz
        self.n_steps = int(round(p.maneuver.duration_s * self.case.rate_hz))
        starts, targets = p.maneuver.schedule(self.outputs.trim_y(k))
        self.segment = step_targets(starts, self.n_steps, self.dt)
        self.command_map = np.column_stack(command.discretised(p.maneuver.command_coefficients, self.dt))
        V = truth.fc.V_fps
        self.g0_V = k.g0_V * V / V          # as the loop computes it: g0 over the plant's speed
        plant = make_plant(self.case, p.aircraft, p.fc, truth)     # the single environment's plant: its actuators
        self.n_sub = plant.substeps(self.dt)
        self.x0 = plant.reset()
        self.actuated, self.trim_u = not plant.continuous, plant.trim_u
        self.limits, self.rate_limits = actuator_bounds(plant.limits_rad, plant.rate_limits_rad_s)
        opts = sensor_options(self.case)
        self.noise, delay = opts.get("sensor_noise"), opts.get("sensor_delay_steps", 0)
        self.sensed = self.noise is not None or delay > 0          # as the loop decides it
        N = self.num_envs
        self.X, self.XI = np.zeros((N, 7)), np.zeros((N, len(p.xi0)))
        self.Z, self.U, self.S = np.zeros((N, 3, 3)), np.zeros((N, 3)), np.zeros((N, 3))
        self.targets = np.tile(np.asarray(targets, float), (N, 1, 1))
        self.past, self.XM = np.zeros((N, delay + 1, 7)), np.zeros((N, 7))
        # step n's draws of every sub-environment side by side: the kernel reads them in one sweep
        self.draws = np.zeros((NOISE_BLOCK if self.noise is not None else 1, N, 7))
        self._noise = np.zeros(7) if self.noise is None else self.noise
        self.steps, self.status = np.zeros(N, dtype=np.int64), np.zeros(N, dtype=np.int64)
        self.ratio, self.obs, self.reward = np.full(N, np.nan), np.zeros((N, len(OBSERVATION))), np.zeros(N)
        self.record, self.rows, self.stage = np.zeros((1, RECORD_WIDTH)), workspace(len(p.xi0))[0], np.zeros((4, 7))
        self._ended = np.zeros(N, dtype=bool)
        self._rngs = [None] * N            # each sub-environment's np_random
        self._sensor_rngs = [None] * N     # ... and its sensor's noise stream, this episode
        self.factors = np.full((N, 3), np.nan)      # this episode's target_scale factors

    def _reset(self, which: np.ndarray) -> dict:
        """Start a new episode of the sub-environments ``which`` (indices), each with its draws;
        their reset infos, batched."""
        z0 = command.at_rest(self.outputs.y(self.x0))
        e0 = self.outputs.y(self.x0) - z0[0]
        self.X[which], self.XI[which], self.Z[which], self.U[which] = self.x0, self.prepared.xi0, z0, 0.0
        self.S[which], self.past[which] = 0.0, self.x0
        self.steps[which], self.status[which], self.ratio[which], self.reward[which] = 0, 0, np.nan, 0.0
        self.obs[which] = np.concatenate([self.x0, z0[0], e0, np.zeros(3)])
        self._ended[which] = False
        single, m = self.single, self.prepared.maneuver
        for i in which:
            seeds, factors = single.draw(self._rngs[i])
            if factors is not None:
                self.factors[i] = factors
                self.targets[i] = scaled_targets(m, factors).schedule(self.outputs.trim_y(self.known))[1]
            if self.noise is not None:
                self._sensor_rngs[i] = sensor.stream(seeds.get("sensor_seed", self.case.sensor_seed))
                self.draws[:, i] = self._sensor_rngs[i].standard_normal((self.draws.shape[0], 7))
        mask = np.zeros(self.num_envs, dtype=bool)
        mask[which] = True
        info = {"t_s": np.zeros(self.num_envs), "_t_s": mask}
        if single.target_scale is not None:
            info.update(target_scale=np.where(mask[:, None], self.factors, 0.0), _target_scale=mask)
        return info

    def reset(self, *, seed=None, options=None):
        """Reset every sub-environment, or those of ``options["reset_mask"]`` (N,) bool, as
        Gymnasium's synchronous vectorisation does; ``seed`` None, an int s (sub-environment i seeded
        s + i) or one seed (or None) a sub-environment."""
        if seed is None or isinstance(seed, int):
            super().reset(seed=seed)
        seeds = [None] * self.num_envs if seed is None else (
            [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else list(seed))
        if len(seeds) != self.num_envs:
            raise InputError(f"reset: {self.num_envs} seeds, one a sub-environment, got {len(seeds)}")
        mask = np.ones(self.num_envs, dtype=bool) if not options or "reset_mask" not in options else \
            np.asarray(options["reset_mask"])
        if mask.shape != (self.num_envs,) or mask.dtype != np.bool_ or not mask.any():
            raise InputError(f"reset: reset_mask must be {self.num_envs} booleans, one at least true")
        which = np.flatnonzero(mask)
        for i in which:
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i] = seeding.np_random(seeds[i])[0]
        info = self._reset(which)
        return self.obs.copy(), info

    def step(self, actions):
        a = np.clip(np.asarray(actions, float).reshape(self.num_envs, 3), self.lower, self.upper)
        ended = self._ended.copy()
        info = self._reset(np.flatnonzero(ended)) if ended.any() else {}
        running = ~ended
        if self.noise is not None:        # the next block of each stream, where the last is spent
            block = self.draws.shape[0]
            for i in np.flatnonzero(running & (self.steps % block == 0) & (self.steps > 0)):
                self.draws[:, i] = self._sensor_rngs[i].standard_normal((block, 7))
        self.status[ended] = RESETTING          # reset this step: not stepped
        vector_step(self.X, self.XI, self.Z, self.U, self.S, a, self.raw, self.steps, self.n_steps, self.segment,
                    self.targets, self.command_map, self.outputs.id, self.known, self.g0_V,
                    self.prepared.law.gains, self.truth.w1, self.truth.w2, self.truth.wu, self.truth.plant_only,
                    self.dt, self.n_sub, self.lower, self.upper, self.actuated, self.trim_u, self.limits,
                    self.rate_limits, self.sensed, self.past, self._noise, self.draws, self.XM, self.obs, self.reward,
                    self.status, self.ratio, self.record, self.rows, self.stage)
        self.status[ended] = 0
        terminated = running & (self.status > 0)
        truncated = running & (self.status == TRUNCATED)
        self._ended = terminated | truncated
        reward = np.where(ended, 0.0, self.reward)
        info.update(t_s=self.steps * self.dt, _t_s=np.ones(self.num_envs, dtype=bool))
        if terminated.any():
            reasons = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(terminated):
                reasons[i] = departure_reason(int(self.status[i]), self.X[i], self.ratio[i],
                                              self.prepared.law.guard(int(self.status[i])))
            info.update(reason=reasons, _reason=terminated,
                        diverged_at_s=np.where(terminated, self.steps * self.dt, 0.0), _diverged_at_s=terminated)
        return self.obs.copy(), reward, terminated, truncated, info
