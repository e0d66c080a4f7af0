"""The Gymnasium front end: ids for every plant and task, Gymnasium's own checker, seeding."""

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from xauv_mj import gym as xauv_gym
from xauv_mj import tasks
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.simulate import simulate


def test_every_plant_and_task_has_an_id():
    expected = {f"xauv_mj/{plant}-{task}-v0" for plant, task in tasks.ALL_TASKS}
    assert set(xauv_gym.ENV_IDS) == expected
    assert expected <= set(gymnasium.registry)
    # Every task on every plant, but cross_current on the 6-DOF plant only.
    assert len(expected) == len(tasks.PLANTS) * len(tasks.TASK_NAMES) - 2


@pytest.mark.parametrize("gid", xauv_gym.ENV_IDS)
def test_gymnasium_env_checker_passes_on_every_id(gid):
    """Gymnasium's own checker on every registered id as registered (its determinism checks among
    them: the realistic sensors' noise and a fault's drawn time come from the reset's seed)."""
    env = gymnasium.make(gid)
    with warnings.catch_warnings():
        # The checker's advice (normalise the action box, bound the observations) is advice: the
        # action is in the actuators' units on purpose and positions have no bound.
        warnings.simplefilter("ignore", UserWarning)
        check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("flatten", [False, True])
def test_gymnasium_env_checker_passes_with_rendering(flatten):
    env = gymnasium.make(
        xauv_gym.env_id("mujoco-6dof", "case5"), flatten=flatten, task_kwargs={"time_limit": 2.0}
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        check_env(env.unwrapped)
    env.close()


def _trace(env, seed: int, steps: int = 100) -> list:
    obs, _ = env.reset(seed=seed)
    out = [obs]
    action = np.array([3.0, 0.05, -0.05, 0.05, -0.05])
    for _ in range(steps):
        obs, *_ = env.step(action)
        out.append(obs)
    return out


@pytest.mark.parametrize("task", ["dvl_failure", "fin_jam"])
@pytest.mark.parametrize("plant", tasks.PLANTS)
def test_reset_with_a_seed_reproduces_the_observations_bit_for_bit(task, plant):
    """Realistic sensors (noise, sample rates, the DVL's dropouts drawn from the seed) and a
    fault at a random time: two resets with the seed 123 give the same observations, to the bit,
    over 2 s of the same actions; another seed gives others."""
    kwargs = {"sensors": "realistic", "fault_time": "random"}
    env = gymnasium.make(xauv_gym.env_id(plant, task), flatten=True, task_kwargs=kwargs)
    a, b, c = _trace(env, 123), _trace(env, 123), _trace(env, 124)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))
    env.close()


@pytest.mark.parametrize("flatten", [False, True])
def test_a_registry_policy_flies_a_gymnasium_environment_as_an_episode_does(flatten):
    """make_policy gives the registry's policies to a Gymnasium agent: 'auto' on the planar
    nominal task flies exactly the Episode's closed loop (the same controller on the same
    observations: the position error agrees at every step, to the bit), and after a reset it
    starts anew (the second episode repeats the first)."""
    env = gymnasium.make(
        xauv_gym.env_id("mujoco", "nominal"), flatten=flatten, task_kwargs={"time_limit": 20.0}
    )
    policy = xauv_gym.make_policy("auto", env)
    dm = env.unwrapped.dm_env
    episodes = []
    for _ in range(2):
        obs, _ = env.reset(seed=0)
        errors, done = [dm.task.position_error(dm.physics)], False
        while not done:
            obs, _, terminated, truncated, _ = env.step(policy(obs))
            errors.append(dm.task.position_error(dm.physics))
            done = terminated or truncated
        episodes.append(np.array(errors))
    log = simulate(Episode("nominal", "mujoco", "auto", duration=20.0)).log
    np.testing.assert_array_equal(episodes[0], log["error"])
    np.testing.assert_array_equal(episodes[1], episodes[0])


def test_a_registry_policy_refuses_unknown_names_and_options():
    env = gymnasium.make(xauv_gym.env_id("mujoco", "nominal"))
    with pytest.raises(ValueError, match="unknown policy 'lqr'"):
        xauv_gym.make_policy("lqr", env)
    with pytest.raises(ValueError, match=r"takes no option\(s\) \['gain'\]"):
        xauv_gym.make_policy("proposed", env, gain=2.0)
    with pytest.raises(ValueError, match="takes no option"):
        gymnasium.make(xauv_gym.env_id("mujoco", "nominal"), task_kwargs={"fin": 3})


def test_the_module_id_form_imports_the_registration():
    env = gymnasium.make("xauv_mj.gym:xauv_mj/paper-nominal-v0")
    obs, _ = env.reset(seed=0)
    # Section 4.2's start: x = 0, depth 7 m, on the reference 10 m deep.
    np.testing.assert_allclose(obs["position"], [0.0, 7.0])
    np.testing.assert_allclose(obs["reference"], [0.0, 10.0])
    env.close()


def test_flattened_observation_is_the_dict_in_key_order():
    env = gymnasium.make(xauv_gym.env_id("mujoco", "nominal"))
    flat = gymnasium.make(xauv_gym.env_id("mujoco", "nominal"), flatten=True)
    obs, _ = env.reset(seed=0)
    vec, _ = flat.reset(seed=0)
    np.testing.assert_array_equal(vec, np.concatenate([np.ravel(obs[k]) for k in sorted(obs)]))
    assert flat.observation_space.shape == (11,)  # fins 4, pitch, pitch rate, position 2, reference 2, time


def test_same_seed_same_start_and_seeds_differ():
    env = gymnasium.make(xauv_gym.env_id("paper", "random_start"), flatten=True)
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    c, _ = env.reset(seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_an_episode_is_truncated_at_the_time_limit():
    env = gymnasium.make(xauv_gym.env_id("mujoco", "nominal"), task_kwargs={"time_limit": 0.2})
    env.reset(seed=0)
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        _, reward, terminated, truncated, _ = env.step(np.zeros(5))
        assert 0.0 <= reward <= 1.0
        steps += 1
    assert (steps, terminated, truncated) == (10, False, True)  # 0.2 s of 0.02 s control steps


def test_bad_arguments_name_the_value():
    with pytest.raises(ValueError, match="'ocean'"):
        xauv_gym.make_env("ocean", "nominal")
    with pytest.raises(ValueError, match="'rgb_array'"):
        xauv_gym.make_env("paper", "nominal", render_mode="rgb_array")
    with pytest.raises(ValueError, match="flatten"):
        xauv_gym.make_env("paper", "nominal", flatten="yes")
