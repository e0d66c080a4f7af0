"""Gymnasium front end: every task on every plant as the environment ``xauv_mj/<plant>-<task>-v0``.

Importing this module registers the ids with Gymnasium; ``gymnasium.make`` can also import it
itself through Gymnasium's ``"module:id"`` form::

    import gymnasium
    env = gymnasium.make("xauv_mj.gym:xauv_mj/mujoco-nominal-v0", flatten=True)

Each environment is the dm_control task of :mod:`xauv_mj.tasks` behind Shimmy's
``DmControlCompatibilityV0``: the observation is a ``Dict`` space of the task's named arrays (one
``Box`` with ``flatten=True``), the action the task's ``[thrust (N), fin1..fin4 (rad)]`` box, the
reward the task's. An episode ends by truncation at the scenario's time limit (150 s for the
paper's scenarios, 7 500 control steps of 0.02 s). ``reset(seed=...)`` seeds the task's random
state, which draws everything random in an episode (the start, the sensor noise, a fault's time)
anew. ``make_policy(name, env)`` flies a Gymnasium environment with a policy of the registry
(:mod:`xauv_mj.control.registry`), observation -> action, e.g. as an expert or a baseline.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import dm_env as dm
import gymnasium
import numpy as np
from dm_control import mujoco as dm_mujoco
from gymnasium.wrappers import FlattenObservation
from shimmy.dm_control_compatibility import DmControlCompatibilityV0

from xauv_mj import tasks
from xauv_mj.control import registry
from xauv_mj.errors import check_bool
from xauv_mj.experiments.episode import Episode

NAMESPACE = "xauv_mj"
VERSION = 0


def env_id(plant: str, task: str) -> str:
    """The Gymnasium id of ``task`` on ``plant``, e.g. ``xauv_mj/mujoco-6dof-case5-v0``."""
    return f"{NAMESPACE}/{plant}-{task}-v{VERSION}"


class TaskEnv(DmControlCompatibilityV0):
    """Shimmy's dm_control adapter with render modes per plant: none on the paper's ODE."""

    def __init__(self, dm_env, render_mode: str | None = None):
        # Shimmy keeps one class-wide metadata dict and writes into it; each instance gets its own.
        modes = ["rgb_array", "depth_array"] if isinstance(dm_env.physics, dm_mujoco.Physics) else []
        if render_mode is not None and render_mode not in modes:
            raise ValueError(
                f"render_mode {render_mode!r} is not offered here; expected one of {modes} or None"
            )
        self.metadata = {**DmControlCompatibilityV0.metadata, "render_modes": modes}
        super().__init__(dm_env, render_mode=render_mode)
        self.dm_env = dm_env  # the dm_control environment behind it (what a registry policy flies)

    def close(self) -> None:
        """Release the environment (MuJoCo's memory on the MuJoCo plants)."""
        if isinstance(self._env.physics, dm_mujoco.Physics):
            super().close()
        else:
            self._env.close()


def make_env(
    plant: str,
    task: str,
    *,
    flatten: bool = False,
    render_mode: str | None = None,
    task_kwargs: Mapping[str, Any] | None = None,
    environment_kwargs: Mapping[str, Any] | None = None,
) -> gymnasium.Env:
    """The Gymnasium environment of ``task`` on ``plant`` (the entry point of every registered id).

    ``task_kwargs`` and ``environment_kwargs`` are those of :func:`xauv_mj.tasks.load`;
    ``render_mode`` is Shimmy's ("rgb_array" renders the MuJoCo plants' scene).
    """
    check_bool("flatten", flatten)
    options = dict(task_kwargs or {})
    if environment_kwargs is not None:
        options["environment_kwargs"] = dict(environment_kwargs)
    scenery = check_bool("scenery", options.pop("scenery", True))
    episode = Episode(
        task,
        plant,
        "auto",
        options.pop("random", None),
        options.pop("time_limit", None),
        options.pop("sensors", None),
        options,
    )
    env = TaskEnv(episode.environment(scenery=scenery), render_mode=render_mode)
    return FlattenObservation(env) if flatten else env


class GymPolicy:
    """A policy of the registry flying a Gymnasium environment of this module: observation -> action.

    It reads what the agent reads (the observation, flattened or not) and starts anew whenever the
    observation's time does not advance (a reset).
    """

    def __init__(self, name: str, env: gymnasium.Env, **options):
        base = env.unwrapped
        if not isinstance(base, TaskEnv):
            raise ValueError(f"make_policy flies the environments of xauv_mj.gym, got {env!r}")
        self.space = base.observation_space
        self.policy = registry.make_policy(name, base.dm_env, **options)
        self._t = None

    def __call__(self, observation) -> np.ndarray:
        if not isinstance(observation, Mapping):
            observation = gymnasium.spaces.unflatten(self.space, observation)
        obs = {k: np.asarray(v, dtype=float).reshape(self.space[k].shape) for k, v in observation.items()}
        t = float(obs["time"])
        first = self._t is None or t <= self._t
        self._t = t
        step = dm.TimeStep(
            dm.StepType.FIRST if first else dm.StepType.MID,
            None if first else 0.0,
            None if first else 1.0,
            obs,
        )
        return np.asarray(self.policy(step), dtype=np.float64)


def make_policy(name: str, env: gymnasium.Env, **options) -> GymPolicy:
    """The registry's policy ``name`` (:data:`xauv_mj.control.registry.NAMES`) with ``options`` for
    ``env``; ValueError naming an unknown name or option and listing what is accepted."""
    return GymPolicy(name, env, **options)


def register_envs() -> tuple[str, ...]:
    """Register ``xauv_mj/<plant>-<task>-v0`` for every task of :data:`xauv_mj.tasks.ALL_TASKS`.

    Idempotent: ids already registered are left as they are. Returns every id.
    """
    ids = []
    for plant, task in tasks.ALL_TASKS:
        gid = env_id(plant, task)
        if gid not in gymnasium.registry:
            gymnasium.register(
                id=gid,
                entry_point=f"{__name__}:make_env",
                kwargs={"plant": plant, "task": task},
                # The dm_control task ends the episode at its time limit (a truncation); a second
                # limit here would disagree with it.
                max_episode_steps=None,
            )
        ids.append(gid)
    return tuple(ids)


ENV_IDS = register_envs()
