"""A dm_control-style suite for the X-rudder AUV: the paper's scenarios on three plants.

Plants:

- ``mujoco``: MuJoCo, the paper's 3 DOF (surge, heave, pitch), the MJCF's planar variant;
- ``mujoco-6dof``: MuJoCo, 6 DOF (the free variant); observations add lateral deviation, heading and roll;
- ``paper``: the paper's own ODE, eqs. (1)-(4), with the ``mujoco`` plant's specs and observations.

Every plant has the same tasks: ``nominal``
(Section 4.2), ``case1``-``case3`` (disturbances, Section 4.3), ``case4``-``case8`` and
``case8_xi1`` (stuck fins, Table 2), ``stuck_sweep`` (Fig. 18, ``task_kwargs={'angle_deg': a}``)
``random_start`` (seeded random start), ``head_current`` (0.3 m/s against the path),
``uncertain`` (plant coefficients perturbed from the seed) and, on ``mujoco-6dof`` only,
``cross_current``; the fault tasks ``fin_jam``, ``fin_runaway``, ``fin_loss``, ``thrust_loss`` and ``dvl_failure``
(tag ``fault``, xauv_mj/tasks/fault_tasks.py). Every task takes the real-conditions options
``current=(vx, vy, vz)``, ``uncertainty=level`` and ``fin_stall=True`` (MuJoCo plants) and
``sensors='ideal'|'realistic'`` in ``task_kwargs``.

>>> env = load("paper", "nominal", task_kwargs={"time_limit": 1.0})
>>> sorted(env.observation_spec())[:3]
['fin_angles', 'pitch', 'pitch_rate']
"""

from __future__ import annotations

import inspect

from xauv_mj.tasks import mujoco, mujoco_6dof, paper
from xauv_mj.tasks.base import CONTROL_TIMESTEP
from xauv_mj.tasks.common import check_options
from xauv_mj.tasks.scenarios import SCENARIOS, STEADY_STATE_START, SWEEP_ANGLES_DEG, Scenario

_PLANT_MODULES = {"mujoco": mujoco, "mujoco-6dof": mujoco_6dof, "paper": paper}
PLANTS = tuple(_PLANT_MODULES)  # the one list of plant names: suite, episodes, CLI and reproduction


def _get_tasks(tag: str | None) -> tuple[tuple[str, str], ...]:
    out = []
    for plant, module in _PLANT_MODULES.items():
        names = module.SUITE.keys() if tag is None else module.SUITE.tagged(tag).keys()
        out.extend((plant, name) for name in names)
    return tuple(out)


ALL_TASKS = _get_tasks(None)
PAPER_TASKS = _get_tasks("paper")
# Every task name of any plant (cross_current exists on the 6-DOF plant only).
TASK_NAMES = tuple(dict.fromkeys(name for _, name in ALL_TASKS))
TAGS = tuple(sorted({tag for m in _PLANT_MODULES.values() for tag in m.SUITE.tags()}))


def check_plant(plant: str) -> str:
    """``plant`` if it is one of :data:`PLANTS`, else ValueError naming it."""
    if not isinstance(plant, str) or plant not in _PLANT_MODULES:
        raise ValueError(f"Plant {plant!r} does not exist; expected one of {list(PLANTS)}.")
    return plant


def plant_module(plant: str):
    """The module of ``plant``: its ``SUITE`` and ``make_physics(scenario)``."""
    return _PLANT_MODULES[check_plant(plant)]


def options(plant: str, task_name: str) -> dict:
    """The options ``task_name`` takes on ``plant`` and their defaults (its factory's keywords)."""
    factory = plant_module(plant).SUITE[task_name]
    return {k: p.default for k, p in inspect.signature(factory).parameters.items()}


def describe(task_name: str) -> str:
    """One line saying what ``task_name`` is."""
    suites = [m.SUITE for m in _PLANT_MODULES.values() if task_name in m.SUITE]
    if not suites:
        raise ValueError(f"Task {task_name!r} does not exist; expected one of {list(TASK_NAMES)}.")
    return (suites[0][task_name].__doc__ or "").strip().splitlines()[0]


def load(plant: str, task_name: str, task_kwargs: dict | None = None, environment_kwargs: dict | None = None):
    """The environment of ``task_name`` on ``plant``.

    Parameters
    ----------
    plant : 'mujoco', 'mujoco-6dof' or 'paper'.
    task_name : a name of :data:`TASK_NAMES`.
    task_kwargs : passed to the task factory, e.g. ``{'random': seed, 'time_limit': 10.0,
        'observe_velocities': True, 'sensors': 'realistic'}``, ``{'angle_deg': -20.0}`` for
        ``stuck_sweep`` or ``{'fault_time': 40.0}`` for the fault tasks.
    environment_kwargs : passed to ``control.Environment`` (e.g. ``control_timestep``).

    Raises
    ------
    ValueError
        naming an unknown plant, task or task keyword.
    """
    suite = plant_module(plant).SUITE
    if task_name not in suite:
        raise ValueError(
            f"Task {task_name!r} does not exist on plant {plant!r}; expected one of {list(suite)}."
        )
    factory = suite[task_name]
    task_kwargs = dict(task_kwargs or {})
    check_options(task_name, task_kwargs, options(plant, task_name))
    if environment_kwargs is not None:
        task_kwargs["environment_kwargs"] = environment_kwargs
    return factory(**task_kwargs)


__all__ = [
    "ALL_TASKS",
    "CONTROL_TIMESTEP",
    "PAPER_TASKS",
    "PLANTS",
    "SCENARIOS",
    "STEADY_STATE_START",
    "SWEEP_ANGLES_DEG",
    "Scenario",
    "TAGS",
    "TASK_NAMES",
    "describe",
    "options",
    "check_plant",
    "plant_module",
    "load",
]
