"""What the three plants share: every task defined once, as data, and registered with TaggedTasks.

A plant module supplies ``make_physics(scenario, params, scenery) -> Physics`` and a ``free`` flag;
:func:`register_tasks` fills its ``SUITE`` with a factory per :data:`TASKS` entry, so any scenario
runs on any plant. Every factory takes :data:`COMMON_OPTIONS` and its task's own options, each
by keyword; any other keyword is a ValueError that names it and lists what the task accepts.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable, Mapping
from typing import Any

from dm_control.rl import control
from dm_control.utils import containers

from xauv_mj.control.paper.trajectory import Sinusoid
from xauv_mj.errors import check_bool
from xauv_mj.tasks import fault_tasks, scenarios
from xauv_mj.tasks.base import CONTROL_TIMESTEP, TrackingTask
from xauv_mj.tasks.fault_tasks import FaultSchedule
from xauv_mj.tasks.scenarios import Scenario
from xauv_mj.vehicle.params import VehicleParams
from xauv_mj.vehicle.trim import check_speed

PhysicsFactory = Callable[[Scenario, VehicleParams, bool], Any]

# The options every task takes, and their defaults (the factories' keywords).
COMMON_OPTIONS: Mapping[str, Any] = {
    "time_limit": None,  # s; None: the scenario's horizon
    "random": None,  # seed or RandomState: the task's only source of randomness
    "observe_velocities": False,  # add the true body velocities to the observation
    "trajectory": None,  # the reference path (None: Section 4.2's sinusoid)
    "speed": None,  # m/s: Section 4.2's sinusoid flown at this speed (instead of ``trajectory``)
    "params": None,  # the VehicleParams the plant simulates (None: VehicleParams())
    "environment_kwargs": None,  # passed to control.Environment
    "current": None,  # (vx, vy, vz) m/s or a CurrentField (docs/currents.md)
    "uncertainty": None,  # plant uncertainty level (docs/real_conditions.md)
    "fin_stall": None,  # True or a FinStall (docs/fin_stall.md), MuJoCo plants
    "sensors": "ideal",  # a preset name or SensorPreset (xauv_mj/sensors/presets.py)
    "initial_state": None,  # (x, z, theta, u, w, q), paper frame, instead of the scenario's start
    "initial_roll": 0.0,  # rad, free tasks only: pi launches the vehicle rolled over
    "xi": None,  # the allocation weight of eq. (39) instead of the scenario's
    "scenery": True,  # False: the vehicle without the scene's visual surroundings (faster)
}


@dataclasses.dataclass(frozen=True)
class TaskDefinition:
    """One task: its name, one-line description, tags, the scenario it builds from its own
    options (their defaults in ``options``), the fault it strikes (fault tasks), its default sensors."""

    name: str
    description: str
    tags: tuple[str, ...]
    scenario: Callable[..., Scenario]
    options: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    schedule: Callable[..., FaultSchedule] | None = None
    sensors: str = "ideal"
    free_only: bool = False


# Tags of the paper's scenarios; 'paper' marks those the paper itself ran.
_PAPER_TAGS = {
    "nominal": ("paper", "nominal"),
    "case1": ("paper", "disturbance"),
    "case2": ("paper", "disturbance"),
    "case3": ("paper", "disturbance"),
    **{f"case{k}": ("paper", "stuck") for k in range(4, 9)},
    "case8_xi1": ("paper", "stuck"),
}


def _fault_definition(name: str) -> TaskDefinition:
    kind, value, description, sensors = fault_tasks.FAULT_TASKS[name]

    def schedule(fault_time, fin=1):
        return FaultSchedule(kind, fault_time, fin, value)

    return TaskDefinition(
        name,
        description,
        ("fault",),
        lambda: scenarios.SCENARIOS["nominal"],
        fault_tasks.fault_options(kind),
        schedule,
        sensors,
    )


def _definitions() -> tuple[TaskDefinition, ...]:
    """Every task, in the order ``xauv list`` shows them."""
    out = [
        TaskDefinition(n, s.description, _PAPER_TAGS[n], lambda s=s: s)
        for n, s in scenarios.SCENARIOS.items()
    ]
    sweep = scenarios.SWEEP_ANGLES_DEG
    out += [
        TaskDefinition(
            "stuck_sweep",
            f"Fig. 18: one fin (default fin 1) stuck at angle_deg in [-30, 30] deg, xi = 0.5; the sweep "
            f"grid is {sweep[0]}..{sweep[-1]} deg in steps of {sweep[1] - sweep[0]}",
            ("paper", "stuck", "sweep"),
            scenarios.stuck_sweep,
            {"angle_deg": 0.0, "fin": 1},
        ),
        TaskDefinition(
            "stuck",
            "any stuck fins, fins={fin: deg}, known before launch, with disturbance case 0-3",
            ("stuck",),
            scenarios.stuck_set,
            {"fins": (), "disturbance": 0},
        ),
    ]
    for make, tags in (
        (scenarios.random_start, ("random",)),
        (scenarios.head_current, ("conditions", "current")),
        (scenarios.uncertain, ("conditions", "uncertainty")),
    ):
        sc = make()
        out.append(TaskDefinition(sc.name, sc.description, tags, make))
    cross = scenarios.cross_current()
    out.append(
        TaskDefinition(
            cross.name, cross.description, ("conditions", "current"), scenarios.cross_current, free_only=True
        )
    )
    out += [_fault_definition(name) for name in fault_tasks.FAULT_TASKS]
    return tuple(out)


TASKS = _definitions()


def check_options(task: str, given: Mapping[str, Any], accepted) -> None:
    """ValueError naming the options of ``given`` that ``task`` does not take, and what it accepts."""
    unknown = sorted(set(given) - set(accepted))
    if unknown:
        raise ValueError(f"task {task!r} takes no option(s) {unknown}; it accepts {sorted(accepted)}")


def make_factory(definition: TaskDefinition, make_physics: PhysicsFactory, *, free: bool) -> Callable:
    """The suite's factory of ``definition``: keyword options -> control.Environment."""
    defaults = {**definition.options, **COMMON_OPTIONS, "sensors": definition.sensors}

    def factory(**options):
        check_options(definition.name, options, defaults)
        own = {k: options.pop(k, v) for k, v in definition.options.items()}
        if definition.schedule is None:
            scenario, schedule = definition.scenario(**own), None
        else:
            scenario, schedule = definition.scenario(), definition.schedule(**own)
        options = {"sensors": definition.sensors, **options}
        return make_environment(scenario, make_physics, free=free, schedule=schedule, **options)

    parameters = [
        inspect.Parameter(k, inspect.Parameter.KEYWORD_ONLY, default=v) for k, v in defaults.items()
    ]
    factory.__signature__ = inspect.Signature(parameters)
    factory.__name__ = factory.__qualname__ = definition.name
    factory.__doc__ = definition.description
    return factory


def make_environment(
    scenario: Scenario,
    make_physics: PhysicsFactory,
    *,
    free: bool,
    schedule: FaultSchedule | None = None,
    faults: tuple = (),
    dvl_outages: tuple = (),
    **options,
) -> control.Environment:
    """A control.Environment for ``scenario`` on the physics ``make_physics`` builds, with the
    options of :data:`COMMON_OPTIONS` (any not given at its default); ``schedule`` is the fault
    a fault task strikes, ``faults`` and ``dvl_outages`` fixed ones (xauv_mj/tasks/base.py).

    ``params`` (default ``VehicleParams()``) is the reading of the vehicle's coefficients that the
    plant simulates and the task takes its actuator limits from; ValueError if it is not one.
    """
    check_options(scenario.name, options, COMMON_OPTIONS)
    o = {**COMMON_OPTIONS, **options}
    params = VehicleParams() if o["params"] is None else o["params"]
    if not isinstance(params, VehicleParams):
        raise ValueError(f"params must be a VehicleParams, got {params!r}")
    environment_kwargs = dict(o["environment_kwargs"] or {})
    _check_environment_kwargs(environment_kwargs)
    time_limit = o["time_limit"]
    if time_limit is None:
        time_limit = environment_kwargs.pop("time_limit", scenario.time_limit)
    else:
        environment_kwargs.pop("time_limit", None)
    scenario = _with_options(scenario, o).with_time_limit(time_limit)
    for fault in faults:
        fault.check_within(scenario.time_limit)
    if schedule is not None:
        schedule.check(scenario.time_limit)
    environment_kwargs.setdefault("control_timestep", CONTROL_TIMESTEP)
    physics = make_physics(scenario, params, check_bool("scenery", o["scenery"]))
    task = TrackingTask(
        scenario,
        free=free,
        observe_velocities=o["observe_velocities"],
        trajectory=_trajectory(o["trajectory"], o["speed"]),
        params=params,
        random=o["random"],
        sensors=o["sensors"],
        faults=tuple(faults),
        dvl_outages=tuple(dvl_outages),
        schedule=schedule,
        initial_roll=o["initial_roll"],
    )
    return control.Environment(physics, task, time_limit=scenario.time_limit, **environment_kwargs)


def _check_environment_kwargs(given: Mapping[str, Any]) -> None:
    """ValueError naming the keywords of ``given`` that control.Environment does not take."""
    accepted = set(inspect.signature(control.Environment.__init__).parameters) - {"self", "physics", "task"}
    accepted.add("time_limit")  # the task's horizon, taken from here where no time_limit option is given
    unknown = sorted(set(given) - accepted)
    if unknown:
        raise ValueError(
            f"environment_kwargs has unknown keyword(s) {unknown}; expected some of {sorted(accepted)}"
        )


def _with_options(scenario: Scenario, o: Mapping[str, Any]) -> Scenario:
    """``scenario`` with the real conditions, start and allocation weight the options give."""
    scenario = scenarios.with_conditions(
        scenario, current=o["current"], uncertainty=o["uncertainty"], fin_stall=o["fin_stall"]
    )
    changes = {}
    if o["xi"] is not None:
        changes["xi"] = o["xi"]
    if o["initial_state"] is not None:
        state = o["initial_state"]
        changes["initial_state"] = tuple(state) if isinstance(state, (list, tuple)) else state
    return dataclasses.replace(scenario, **changes) if changes else scenario


def _trajectory(trajectory, speed):
    """The task's reference: ``trajectory``, or the paper's sinusoid at ``speed`` (m/s), or None (the default)."""
    if speed is None:
        return trajectory
    if trajectory is not None:
        raise ValueError(
            f"give a trajectory or a speed, not both (speed={speed!r}, trajectory={trajectory!r})"
        )
    return Sinusoid(speed=check_speed(speed))


def register_tasks(suite: containers.TaggedTasks, make_physics: PhysicsFactory, *, free: bool) -> None:
    """Add a factory of every :data:`TASKS` entry the plant offers (``free``: the 6-DOF ones too) to ``suite``."""
    for definition in TASKS:
        if definition.free_only and not free:
            continue
        suite.add(*definition.tags)(make_factory(definition, make_physics, free=free))
