"""The Gymnasium environments: Gymnasium's own checker, a zero-residual episode that is `jsbadapt
fly`'s flight, random residuals reaching the surfaces, raw deflections, termination and seeding."""

import json
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

import jsbadapt.envs  # noqa: E402,F401  (registers the ids)
import jsbadapt.maneuvers  # noqa: E402

FIGURES = ("e_max_deg", "u_max_deg", "p_max_deg_s", "final_error_deg", "sim_time_s")


def episode(env, actions=None, seed=None):
    """Step ``env`` to its end with ``actions(n)`` (zeros by default): observations, actions, rewards, last info."""
    obs, info = env.reset(seed=seed)
    seen, taken, rewards = [obs], [], []
    n = 0
    while True:
        a = np.zeros(3) if actions is None else actions(n)
        obs, r, terminated, truncated, info = env.step(a)
        seen.append(obs), taken.append(a), rewards.append(r)
        n += 1
        if terminated or truncated:
            return np.array(seen), np.array(taken), np.array(rewards), terminated, info


@pytest.mark.parametrize("env_id", ["jsbadapt/RollCoupled-v0", "jsbadapt/RollCoupledSurrogate-v0"])
def test_gymnasiums_checker_passes(env_id):
    env = gymnasium.make(env_id, maneuver="f16-fig1", duration=0.5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")      # its advice on unbounded observations and unnormalised actions
        check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("plant,extra", [("jsbsim", []), ("surrogate", ["--sampled"])])
def test_a_zero_residual_episode_is_jsbadapt_flys_flight(cli, tmp_path, plant, extra):
    rc, _, err = cli("fly", "--plant", plant, "--maneuver", "f16-fig1", "--duration", "2", "--no-plots",
                     *extra, "--out", tmp_path / "fly")
    assert rc == 0, err
    flown = json.loads((tmp_path / "fly" / "summary.json").read_text())
    env_id = "jsbadapt/RollCoupled-v0" if plant == "jsbsim" else "jsbadapt/RollCoupledSurrogate-v0"
    env = gymnasium.make(env_id, maneuver="f16-fig1", duration=2).unwrapped
    _, _, rewards, terminated, _ = episode(env)
    assert not terminated and len(rewards) == 2001
    s = env.summary()
    for key in FIGURES:
        np.testing.assert_allclose(s[key], flown[key], rtol=1e-9, atol=0, err_msg=key)


def test_random_residuals_reach_the_surrogates_surfaces():
    env = gymnasium.make("jsbadapt/RollCoupledSurrogate-v0", maneuver="paper-fig1", duration=1).unwrapped
    env.action_space.seed(7)
    _, actions, rewards, terminated, info = episode(env, lambda n: 0.05 * env.action_space.sample())
    result = env.flight.result()
    n = len(result.t)
    assert n == len(actions) and np.all(np.isfinite(rewards))
    trim = np.radians(env.prepared.truth.trim_u_deg)
    # the surfaces are the law's deflections plus the agent's (the surrogate without actuators)
    np.testing.assert_allclose(result.surfaces - trim, result.u + actions[:n], rtol=0, atol=1e-12)
    assert np.max(np.abs(actions)) > 0.02


def test_random_residuals_fly_jsbsim():
    env = gymnasium.make("jsbadapt/RollCoupled-v0", maneuver="f16-fig1", duration=1).unwrapped
    env.action_space.seed(3)
    obs, actions, rewards, terminated, info = episode(env, lambda n: 0.02 * env.action_space.sample())
    moved = env.flight.result().surfaces
    episode(env)
    calm = env.flight.result().surfaces
    assert np.all(np.isfinite(rewards)) and (terminated == bool(info.get("reason")))
    assert np.max(np.abs(moved - calm[:len(moved)])) > 1e-3      # the residuals reached JSBSim's actuators


def test_raw_deflections_replace_the_laws():
    env = gymnasium.make("jsbadapt/RollCoupledSurrogate-v0", maneuver="paper-fig1", duration=0.5,
                         residual=False).unwrapped
    held = np.array([0.01, 0.0, -0.02])
    episode(env, lambda n: held)
    result = env.flight.result()
    applied = result.surfaces - np.radians(env.prepared.truth.trim_u_deg)
    assert len(applied) > 100
    np.testing.assert_allclose(applied, np.broadcast_to(held, applied.shape), rtol=0, atol=1e-12)
    assert np.max(np.abs(result.u - held)) > 1e-3            # the law asked for something else


def test_a_departure_terminates_with_its_reason():
    env = gymnasium.make("jsbadapt/RollCoupledSurrogate-v0", maneuver="paper-fig1", duration=10,
                         residual=False).unwrapped
    pull = np.array([0.0, 0.0, env.action_space.low[2]])     # the elevator at its stop, nose up
    obs, _, rewards, terminated, info = episode(env, lambda n: pull)
    assert terminated and info["reason"].split(":")[0] in ("departure", "singular", "non-finite state or control") \
        and info["diverged_at_s"] < 10
    assert np.all(np.isfinite(obs)) and np.isfinite(rewards[-1])


@pytest.mark.parametrize("options", [{}, {"turbulence_seed": None}])     # None: not fixed, as not given
def test_reset_seeds_the_turbulence(options):
    env = gymnasium.make("jsbadapt/RollCoupled-v0", maneuver="f16-fig1", duration=0.3, turbulence="light",
                         **options).unwrapped
    a, *_ = episode(env, seed=1)
    b, *_ = episode(env, seed=1)
    c, *_ = episode(env, seed=2)
    np.testing.assert_array_equal(a, b)
    assert np.max(np.abs(a - c)) > 1e-6


def test_the_vectorised_surrogate_is_the_single_environment_n_times():
    """Every sub-environment of the compiled vector environment steps as the single one does, to the
    bit, through the maneuver's end and the next step's reset."""
    n = 3
    venv = gymnasium.make_vec("jsbadapt/RollCoupledSurrogate-v0", num_envs=n, vectorization_mode="vector_entry_point",
                              maneuver="paper-fig1", duration=0.5)
    env = gymnasium.make("jsbadapt/RollCoupledSurrogate-v0", maneuver="paper-fig1", duration=0.5).unwrapped
    rng = np.random.default_rng(5)
    obs, _ = venv.reset(seed=0)
    single, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs, np.tile(single, (n, 1)))
    for step in range(501):
        a = 0.02 * rng.standard_normal(3)
        obs, reward, terminated, truncated, _ = venv.step(np.tile(a, (n, 1)))
        single, r, t, tr, _ = env.step(a)
        np.testing.assert_array_equal(obs, np.tile(single, (n, 1)))
        np.testing.assert_array_equal(reward, r)
        assert list(terminated) == [t] * n and list(truncated) == [tr] * n
    assert tr and not t                                     # the maneuver's end
    obs, reward, terminated, truncated, _ = venv.step(np.zeros((n, 3)))
    np.testing.assert_array_equal(obs, np.tile(env.reset()[0], (n, 1)))     # the next step resets
    assert not reward.any() and not terminated.any() and not truncated.any()


def test_the_vectorised_surrogate_terminates_as_the_single_one():
    kw = dict(maneuver="paper-fig1", duration=10, residual=False)
    venv = gymnasium.make_vec("jsbadapt/RollCoupledSurrogate-v0", num_envs=2, vectorization_mode="vector_entry_point",
                              **kw).unwrapped
    env = gymnasium.make("jsbadapt/RollCoupledSurrogate-v0", **kw).unwrapped
    pull = np.array([0.0, 0.0, env.action_space.low[2]])
    _, _, rewards, terminated, info = episode(env, lambda n: pull)
    venv.reset()
    for _ in range(len(rewards)):
        _, vr, vt, _, vinfo = venv.step(np.array([pull, pull * 0.0]))
    assert terminated and vt[0] and not vt[1]
    assert vinfo["reason"][0] == info["reason"] and vinfo["diverged_at_s"][0] == info["diverged_at_s"]
    assert vr[0] == rewards[-1]


def test_reset_seeds_the_maneuvers_draws():
    env = gymnasium.make("jsbadapt/RollCoupledSurrogate-v0", maneuver="paper-fig1", duration=0.2,
                         target_scale=(0.5, 1.5)).unwrapped
    _, info1 = env.reset(seed=4)
    targets1 = env.flight.maneuver.segments
    _, again = env.reset(seed=4)
    _, info2 = env.reset(seed=5)
    np.testing.assert_array_equal(info1["target_scale"], again["target_scale"])
    assert np.all((0.5 <= info2["target_scale"]) & (info2["target_scale"] <= 1.5))
    base = jsbadapt.maneuvers.load("paper-fig1").segments
    for (start, drawn), (start0, given) in zip(targets1, base):     # each output's targets times its factor
        assert start == start0
        assert [d if d == "trim" else pytest.approx(d) for d in drawn] == \
            [g if g == "trim" else g * f for g, f in zip(given, info1["target_scale"])]
    assert list(info1["target_scale"]) != list(info2["target_scale"])
