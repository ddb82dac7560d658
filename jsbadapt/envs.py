"""Gymnasium environments: the adaptive law flying the roll-coupled maneuver, an agent adding a
residual to its deflections (``pip install 'jsbadapt[gym]'``).

Ids registered when this module is imported (``import jsbadapt.envs``, or
``gymnasium.make("jsbadapt.envs:jsbadapt/RollCoupled-v0")``, which imports it):

- ``jsbadapt/RollCoupled-v0``: the JSBSim plant (the pass-through F-16 by default);
- ``jsbadapt/RollCoupledSurrogate-v0``: the paper's Eq. 28 model, the law sampled as on JSBSim;
  vectorised over one compiled step by ``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``
  (:mod:`jsbadapt.vector_env`).

Options (keywords of :func:`gymnasium.make`): those of :func:`jsbadapt.api.case` (``aircraft``,
``fc``, ``maneuver``, ``rate`` (the law's, Hz), ``duration``, ``turbulence``, ``wind``, ``gust``,
``sensor_noise``, ...), ``residual`` (default True) and ``target_scale`` ((low, high) or None:
each episode scales the maneuver's targets, one factor an output drawn from U(low, high)).

- **Action** (3,) rad, (da, dr, de): with ``residual=True`` added to the law's deflections, else
  the deflections themselves (from trim; the law still runs and adapts beside them); bounded by
  the surfaces' position limits.
- **Observation** (16,): the state ``x`` (p, q, r rad/s; alpha, beta, phi, theta rad), the
  commands ``yc`` (3, rad), the tracking errors ``e = y - yc`` (3, rad), and the law's last
  deflections ``u`` (3, rad).
- **Reward** a step: ``-(sum((e / 1 deg)^2) + 0.1 sum((a / limit)^2))``: tracking error in degrees,
  and control effort (the action over the surface's limit on its side) at a tenth of its weight.
- **Termination** on the run's divergence guards (a departure, a singular B or Dh, a non-finite
  state, ground contact): ``info["reason"]`` and ``info["diverged_at_s"]`` say why and when; the
  maneuver's end truncates the episode.
- **Seeding**: ``reset(seed=...)`` seeds the maneuver's draws (``target_scale``) and the turbulence
  and sensor-noise draws, unless the options fix ``turbulence_seed`` or ``sensor_seed``.

One step is one step of the law. :meth:`RollCoupledEnv.summary` is the episode's ``summary.json``:
with zero residuals it is ``jsbadapt fly``'s for the same case (``--sampled`` on the surrogate).
"""

from __future__ import annotations

from dataclasses import replace

import gymnasium
import numpy as np
from gymnasium import spaces

from . import api, options
from .case import prepare
from .errors import InputError
from .runner import start, summary

IDS = {"jsbadapt/RollCoupled-v0": "jsbsim", "jsbadapt/RollCoupledSurrogate-v0": "surrogate"}
OBSERVATION = ("p", "q", "r", "alpha", "beta", "phi", "theta", "yc1", "yc2", "yc3", "e1", "e2", "e3",
               "da", "dr", "de")
ERROR_SCALE_RAD = np.radians(1.0)
EFFORT_WEIGHT = 0.1
_SEEDED = ("turbulence_seed", "sensor_seed")


class RollCoupledEnv(gymnasium.Env):
    """The adaptive law flying a maneuver on ``plant`` ("jsbsim" or "surrogate"), an agent's action
    added to (or, ``residual=False``, replacing) its deflections; see the module's docstring."""

    metadata = {"render_modes": []}

    def __init__(self, plant: str = "jsbsim", residual: bool = True, target_scale=None, **case_options) -> None:
        if plant == "surrogate":
            case_options.setdefault("sampled", True)     # a residual needs the sampled loop
        self.case = api.case(plant=plant, **case_options)
        if plant == "surrogate" and not (self.case.sampled or self.case.surface_limits):
            raise InputError("the surrogate environment flies the law sampled (an action needs the sampled loop): "
                             "drop sampled=False")
        drawn = {"turbulence_seed": self.case.turbulence is not None,
                 "sensor_seed": self.case.sensor_noise_deg is not None}
        self._seeded = [k for k in _SEEDED if drawn[k] and case_options.get(k) is None]
        self.prepared = prepare(self.case)
        self.residual = residual
        if target_scale is not None:
            low, high = (options.positive(v) for v in target_scale)
            if low > high:
                raise InputError(f"target_scale: low above high, got {target_scale!r}")
            target_scale = (low, high)
        self.target_scale = target_scale
        self.lower, self.upper = self.prepared.aircraft.limits()      # in the surfaces' units (rad)
        self.action_space = spaces.Box(self.lower, self.upper, dtype=np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(len(OBSERVATION),), dtype=np.float64)
        self.flight = None

    def _observation(self) -> np.ndarray:
        f = self.flight
        yc = f.command[0]
        e = f.outputs.y(f.x) - yc
        return np.concatenate([f.x, yc, e, f.u]).astype(np.float64)

    def draw(self, rng: np.random.Generator) -> tuple[dict, np.ndarray | None]:
        """An episode's draws from ``rng``, in this order: the case's seeds that the options leave
        free (``turbulence_seed``, ``sensor_seed``: integers below 2**31), then the ``target_scale``
        factors (3,) (None without)."""
        seeds = {k: int(rng.integers(2**31)) for k in self._seeded}
        return seeds, None if self.target_scale is None else rng.uniform(*self.target_scale, 3)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        draws, factors = self.draw(self.np_random)
        case = replace(self.case, **draws)
        p = self.prepared if not draws else prepare(case)
        info = {"t_s": 0.0}
        if factors is not None:
            p = replace(p, maneuver=scaled_targets(p.maneuver, factors))
            info["target_scale"] = factors
        self._episode_case = case
        self.flight, self._episode_prepared = start(case, p)
        return self._observation(), info

    def step(self, action):
        a = np.clip(np.asarray(action, float).reshape(3), self.lower, self.upper)
        f = self.flight
        if self.residual:
            f.step(residual=a)
        else:
            f.step(deflections=a)
        obs = self._observation()
        e = obs[10:13]
        effort = np.where(a >= 0, a / self.upper, -a / self.lower)
        reward = -float(np.sum((e / ERROR_SCALE_RAD) ** 2) + EFFORT_WEIGHT * np.sum(effort ** 2))
        terminated = bool(f.stopped and f.reason)
        truncated = bool(f.stopped and not f.reason)
        info = {"t_s": f.step_index * f.dt}
        if terminated:
            info.update(reason=f.reason, diverged_at_s=f.diverged_at_s)
            reward = float(np.nan_to_num(reward, nan=-1e6, posinf=-1e6, neginf=-1e6))
            obs = np.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0)
        return obs, reward, terminated, truncated, info

    def summary(self) -> dict:
        """The episode's ``summary.json`` so far (:func:`jsbadapt.runner.summary`)."""
        return summary(self._episode_case, self._episode_prepared, self.flight)[1]


def scaled_targets(maneuver, factors) -> object:
    """``maneuver`` with each output's targets (deg) times its factor (3,); "trim" stays trim."""
    segments = tuple((start_s, tuple(t if t == "trim" else t * float(f) for t, f in zip(targets, factors)))
                     for start_s, targets in maneuver.segments)
    return replace(maneuver, segments=segments)


def register_envs() -> None:
    """Register the environments' ids with Gymnasium."""
    for env_id, plant in IDS.items():
        if env_id not in gymnasium.registry:
            vector = "jsbadapt.vector_env:RollCoupledSurrogateVectorEnv" if plant == "surrogate" else None
            gymnasium.register(id=env_id, entry_point="jsbadapt.envs:RollCoupledEnv", kwargs={"plant": plant},
                               vector_entry_point=vector)


register_envs()
