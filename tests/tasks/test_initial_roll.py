"""The task option initial_roll: a 6-DOF start rolled over, and bad values refused by name."""

import math

import numpy as np
import pytest

from xauv_mj import tasks


def test_a_free_task_starts_rolled_over():
    """initial_roll = pi: the first observation's roll is pi (to rounding), pitch and position are
    the scenario's start, and the body velocity is the start's surge in the rolled body frame."""
    env = tasks.load("mujoco-6dof", "case7", task_kwargs={"time_limit": 0.1, "initial_roll": math.pi})
    obs = env.reset().observation
    assert abs(abs(float(obs["roll"])) - math.pi) < 1e-9
    assert float(obs["pitch"]) == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(obs["position"], [0.0, 7.0], atol=1e-12)
    np.testing.assert_allclose(env.physics.body_velocity()[:3], [0.1, 0.0, 0.0], atol=1e-12)


def test_the_default_start_is_level():
    env = tasks.load("mujoco-6dof", "case7", task_kwargs={"time_limit": 0.1})
    assert float(env.reset().observation["roll"]) == 0.0


@pytest.mark.parametrize(
    "plant, roll, match",
    [
        ("mujoco-6dof", math.nan, "finite number"),
        ("mujoco-6dof", "pi", "finite number"),
        ("mujoco-6dof", True, "finite number"),
        ("mujoco-6dof", 3.5, r"within \[-pi, pi\]"),
        ("mujoco", 0.5, "free"),
        ("paper", math.pi, "free"),
    ],
)
def test_bad_initial_roll_is_named(plant, roll, match):
    with pytest.raises(ValueError, match=match):
        tasks.load(plant, "case7", task_kwargs={"time_limit": 0.1, "initial_roll": roll})
