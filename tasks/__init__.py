"""A dm_control-style suite for the X-rudder AUV: the paper's scenarios on three plants.

Domains (plants):

- ``planar``: MuJoCo, the paper's 3 DOF (surge, heave, pitch);
- ``free``: MuJoCo, 6 DOF; observations add lateral deviation, heading and roll;
- ``paper``: the paper's own ODE, eqs. (1)-(4), with the planar specs and observations.

Every domain has the same tasks: ``nominal`` (Section 4.2), ``case1``-``case3`` (disturbances,
Section 4.3), ``case4``-``case8`` and ``case8_xi1`` (stuck fins, Table 2), ``stuck_sweep``
(Fig. 18, ``task_kwargs={'angle_deg': a}``) and ``random_start`` (seeded random start).

>>> env = load("paper", "nominal", task_kwargs={"time_limit": 1.0})
>>> sorted(env.observation_spec())[:3]
['fin_angles', 'pitch', 'pitch_rate']
"""

from __future__ import annotations

import inspect

from xauv_mj.tasks import free, paper, planar
from xauv_mj.tasks.scenarios import SCENARIOS, SWEEP_ANGLES_DEG, Scenario

_DOMAINS = {"planar": planar, "free": free, "paper": paper}

# Plant names of the CLI and the runner -> domains.
PLANTS = {"mujoco": "planar", "mujoco-6dof": "free", "paper": "paper"}


def _get_tasks(tag: str | None) -> tuple[tuple[str, str], ...]:
    out = []
    for domain_name in sorted(_DOMAINS):
        suite = _DOMAINS[domain_name].SUITE
        names = suite.keys() if tag is None else suite.tagged(tag).keys()
        out.extend((domain_name, name) for name in names)
    return tuple(out)


ALL_TASKS = _get_tasks(None)
PAPER_TASKS = _get_tasks("paper")
TASK_NAMES = tuple(planar.SUITE.keys())
TAGS = tuple(sorted({tag for d in _DOMAINS.values() for tag in d.SUITE.tags()}))


def domain_for_plant(plant: str) -> str:
    """The domain that hosts ``plant`` ('mujoco', 'mujoco-6dof' or 'paper')."""
    try:
        return PLANTS[plant]
    except KeyError:
        raise ValueError(f"Plant {plant!r} does not exist; expected one of {sorted(PLANTS)}.") from None


def describe(task_name: str) -> str:
    """One line saying what ``task_name`` is."""
    if task_name not in planar.SUITE:
        raise ValueError(f"Task {task_name!r} does not exist; expected one of {list(TASK_NAMES)}.")
    return (planar.SUITE[task_name].__doc__ or "").strip().splitlines()[0]


def load(
    domain_name: str, task_name: str, task_kwargs: dict | None = None, environment_kwargs: dict | None = None
):
    """The environment of ``task_name`` in ``domain_name``.

    Parameters
    ----------
    domain_name : 'planar', 'free' or 'paper'.
    task_name : a name of :data:`TASK_NAMES`.
    task_kwargs : passed to the task factory, e.g. ``{'random': seed, 'time_limit': 10.0,
        'observe_velocities': True}`` or ``{'angle_deg': -20.0}`` for ``stuck_sweep``.
    environment_kwargs : passed to ``control.Environment`` (e.g. ``control_timestep``).

    Raises
    ------
    ValueError
        naming an unknown domain, task or task keyword.
    """
    if domain_name not in _DOMAINS:
        raise ValueError(f"Domain {domain_name!r} does not exist; expected one of {sorted(_DOMAINS)}.")
    suite = _DOMAINS[domain_name].SUITE
    if task_name not in suite:
        raise ValueError(
            f"Level {task_name!r} does not exist in domain {domain_name!r}; expected one of {list(suite)}."
        )
    factory = suite[task_name]
    task_kwargs = dict(task_kwargs or {})
    accepted = inspect.signature(factory).parameters
    unknown = sorted(set(task_kwargs) - set(accepted))
    if unknown:
        raise ValueError(f"task {task_name!r} takes no keyword(s) {unknown}; it accepts {sorted(accepted)}.")
    if environment_kwargs is not None:
        task_kwargs["environment_kwargs"] = environment_kwargs
    return factory(**task_kwargs)


__all__ = [
    "ALL_TASKS",
    "PAPER_TASKS",
    "PLANTS",
    "SCENARIOS",
    "SWEEP_ANGLES_DEG",
    "Scenario",
    "TAGS",
    "TASK_NAMES",
    "describe",
    "domain_for_plant",
    "load",
]
