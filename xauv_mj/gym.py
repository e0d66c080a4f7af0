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
state, which draws the start of ``random_start``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium
from dm_control import mujoco as dm_mujoco
from gymnasium.wrappers import FlattenObservation
from shimmy.dm_control_compatibility import DmControlCompatibilityV0

from xauv_mj import tasks
from xauv_mj.errors import check_bool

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
    dm_env = tasks.load(
        plant,
        task,
        task_kwargs=dict(task_kwargs or {}),
        environment_kwargs=None if environment_kwargs is None else dict(environment_kwargs),
    )
    env = TaskEnv(dm_env, render_mode=render_mode)
    return FlattenObservation(env) if flatten else env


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
