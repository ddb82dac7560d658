"""The vectorised surrogate environment is the single one vectorised: with sensor noise and delay,
the surfaces' limits and the maneuver's draws, sub-environment i flies what Gymnasium's synchronous
vectorisation of ``gymnasium.make("jsbadapt/RollCoupledSurrogate-v0", ...)`` flies (the single
environment seeded seed + i), through the next-step autoreset; seeding per Gymnasium."""

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import data_equivalence  # noqa: E402
from gymnasium.utils.env_match import check_environments_match  # noqa: E402

import jsbadapt.envs  # noqa: E402,F401  (registers the ids)
from jsbadapt.errors import InputError  # noqa: E402

ID = "jsbadapt/RollCoupledSurrogate-v0"
# every feature on: the least-squares law, which flies them (the paper's departs within a second)
FEATURES = dict(maneuver="f16-fig1", adaptation="ls", surface_limits=True,
                sensor_noise=(0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05), sensor_delay=0.005, target_scale=(0.8, 1.2))


def vector(num_envs, **kw):
    return gymnasium.make_vec(ID, num_envs=num_envs, vectorization_mode="vector_entry_point", **kw)


def synchronous(num_envs, **kw):
    """Gymnasium's own vectorisation: ``num_envs`` single environments, stepped one after another."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # the passive checker's advice on unbounded observations
        return gymnasium.make_vec(ID, num_envs=num_envs, vectorization_mode="sync", **kw)


def flown(venv, seed, steps, actions_seed=0):
    """Observations, rewards, terminations and truncations (steps + 1 rows) of ``steps`` random residuals."""
    rng = np.random.default_rng(actions_seed)
    obs, info = venv.reset(seed=seed)
    rows = [(obs, np.zeros(venv.num_envs), np.zeros(venv.num_envs, bool), np.zeros(venv.num_envs, bool), info)]
    for _ in range(steps):
        rows.append(venv.step(0.01 * rng.standard_normal((venv.num_envs, 3))))
    return rows


@pytest.mark.parametrize("residual", [True, False])
def test_each_sub_environment_flies_the_single_environment_with_its_draws(residual):
    """Three sub-environments with noise, delay, limits and target_scale draws, against the single
    environments seeded 10, 11, 12, to 1e-9 over a 0.5 s episode, its autoreset and 0.1 s of the next
    (the action added to the law's deflections, or in their place)."""
    kw = dict(FEATURES, duration=0.5, residual=residual)
    steps = 501 + 1 + 100
    ours, theirs = flown(vector(3, **kw), 10, steps), flown(synchronous(3, **kw), 10, steps)
    assert theirs[501][3].all() and not theirs[501][2].any()       # the first episode flown to its end
    for n, (a, b) in enumerate(zip(ours, theirs)):
        for got, want in zip(a[:4], b[:4]):
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12, err_msg=f"step {n}")
        assert data_equivalence(a[4], b[4]), f"step {n}: info {a[4]} != {b[4]}"


def test_gymnasiums_environment_match_passes_against_the_single_environment():
    kw = dict(FEATURES, duration=0.2)
    check_environments_match(vector(1, **kw), synchronous(1, **kw), num_steps=450, seed=3)


@pytest.mark.parametrize("feature", [dict(sensor_noise=0.1), dict(sensor_delay=0.005), dict(surface_limits=True),
                                     dict(target_scale=(0.8, 1.2))])
def test_each_feature_changes_the_flight(feature):
    """The options above are flown, not ignored: each alone moves the episode off the plain one."""
    kw = dict(maneuver="f16-fig1", adaptation="ls", duration=0.3)
    plain, featured = flown(vector(2, **kw), 1, 300), flown(vector(2, **kw, **feature), 1, 300)
    assert max(np.max(np.abs(a[0] - b[0])) for a, b in zip(plain, featured)) > 1e-6


def test_the_same_seed_flies_the_same_episodes():
    kw = dict(FEATURES, duration=0.2)
    venv = vector(4, **kw)
    a, b = flown(venv, 5, 250), flown(venv, 5, 250)      # through an autoreset
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x[0], y[0])
        assert data_equivalence(x[4], y[4], exact=True)


def test_sub_environments_and_seeds_draw_apart():
    venv = vector(4, **dict(FEATURES, duration=0.2))
    _, first = venv.reset(seed=5)
    _, other = venv.reset(seed=105)
    drawn = np.concatenate([first["target_scale"], other["target_scale"]])
    assert len({tuple(f) for f in drawn}) == 8 and np.all((0.8 <= drawn) & (drawn <= 1.2))


def test_the_sensor_noise_is_drawn_per_sub_environment():
    """Two sub-environments, the same targets, different noise streams: their flights part."""
    venv = vector(2, maneuver="f16-fig1", adaptation="ls", duration=0.2, sensor_noise=0.1)
    rows = flown(venv, 0, 100)
    assert np.max(np.abs(rows[-1][0][0] - rows[-1][0][1])) > 1e-6


def test_an_autoreset_draws_afresh():
    venv = vector(2, **dict(FEATURES, duration=0.05))
    _, info = venv.reset(seed=0)
    for _ in range(51):
        *_, truncated, _ = venv.step(np.zeros((2, 3)))
    assert truncated.all()
    *_, again = venv.step(np.zeros((2, 3)))
    assert again["_target_scale"].all() and not np.any(again["target_scale"] == info["target_scale"])


def test_a_list_of_seeds_seeds_each_sub_environment():
    venv = vector(3, **dict(FEATURES, duration=0.1))
    _, listed = venv.reset(seed=[7, 8, 9])
    _, counted = venv.reset(seed=7)
    np.testing.assert_array_equal(listed["target_scale"], counted["target_scale"])


def test_a_reset_mask_resets_those_it_names_as_gymnasiums_does():
    kw = dict(FEATURES, duration=0.2)
    ours, theirs = vector(3, **kw), synchronous(3, **kw)
    flown(ours, 2, 60), flown(theirs, 2, 60)
    mask = np.array([False, True, False])
    a, b = (v.reset(seed=[None, 40, None], options={"reset_mask": mask}) for v in (ours, theirs))
    np.testing.assert_allclose(a[0], b[0], rtol=1e-9, atol=1e-12)
    assert data_equivalence(a[1], b[1])


def test_observations_lie_in_the_declared_spaces():
    venv = vector(3, **dict(FEATURES, duration=0.1))
    venv.action_space.seed(0)
    obs, _ = venv.reset(seed=0)
    seen = [obs] + [venv.step(0.05 * venv.action_space.sample())[0] for _ in range(120)]
    assert all(venv.observation_space.contains(o) and venv.single_observation_space.contains(o[0]) for o in seen)


def test_the_continuous_surrogate_is_refused_in_one_line():
    with pytest.raises(InputError, match="sampled"):
        vector(2, maneuver="f16-fig1", sampled=False)


def test_the_readmes_gymnasium_examples_run():
    text = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    section = text[text.index("## Gymnasium environments"):]
    section = section[:section.index("\n## ", 1)]
    namespace = {}
    for code in re.findall(r"```python\n(.*?)```", section, re.S):
        exec(compile(code, "README.md", "exec"), namespace)      # one session, as a notebook runs them
    assert namespace["venv"].observation_space.contains(namespace["obs"]) and namespace["info"]["t_s"][0] > 0
