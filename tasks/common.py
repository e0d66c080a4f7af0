"""What the three plants share: one factory per paper scenario, registered with TaggedTasks.

A plant module supplies ``make_physics(scenario, params, scenery) -> Physics`` and a ``free`` flag; :func:`register_tasks`
fills its ``SUITE`` with the same task names on every plant, so any scenario runs on any plant.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

from dm_control.rl import control
from dm_control.utils import containers

from xauv_mj.errors import check_bool
from xauv_mj.tasks import fault_tasks, scenarios
from xauv_mj.tasks.base import CONTROL_TIMESTEP, TrackingTask
from xauv_mj.tasks.scenarios import Scenario
from xauv_mj.vehicle.params import VehicleParams

PhysicsFactory = Callable[[Scenario, VehicleParams, bool], Any]

# Tags of the named tasks; 'paper' marks those the paper itself ran.
_TAGS = {
    "nominal": ("paper", "nominal"),
    "case1": ("paper", "disturbance"),
    "case2": ("paper", "disturbance"),
    "case3": ("paper", "disturbance"),
    "case4": ("paper", "stuck"),
    "case5": ("paper", "stuck"),
    "case6": ("paper", "stuck"),
    "case7": ("paper", "stuck"),
    "case8": ("paper", "stuck"),
    "case8_xi1": ("paper", "stuck"),
}
# The mid-run fault tasks are tagged 'fault' by xauv_mj/tasks/fault_tasks.py.


def make_environment(
    scenario: Scenario,
    make_physics: PhysicsFactory,
    *,
    free: bool,
    time_limit: float | None = None,
    random: Any = None,
    observe_velocities: bool = False,
    trajectory: Any = None,
    params: VehicleParams | None = None,
    environment_kwargs: dict | None = None,
    sensors: Any = "ideal",
    faults: tuple = (),
    dvl_outages: tuple = (),
    initial_roll: float = 0.0,
    scenery: bool = True,
) -> control.Environment:
    """A control.Environment for ``scenario`` on the physics ``make_physics`` builds.

    ``params`` (default ``VehicleParams()``) is the reading of the vehicle's coefficients that the
    plant simulates and the task takes its actuator limits from; ValueError if it is not one.
    ``scenery=False`` leaves out the scene's visual surroundings (the same dynamics, faster), for
    runs that never render.
    """
    if params is None:
        params = VehicleParams()
    if not isinstance(params, VehicleParams):
        raise ValueError(f"params must be a VehicleParams, got {params!r}")
    environment_kwargs = dict(environment_kwargs or {})
    if time_limit is None:
        time_limit = environment_kwargs.pop("time_limit", scenario.time_limit)
    else:
        environment_kwargs.pop("time_limit", None)
    scenario = scenario.with_time_limit(time_limit)
    for fault in faults:
        fault.check_within(scenario.time_limit)
    environment_kwargs.setdefault("control_timestep", CONTROL_TIMESTEP)
    physics = make_physics(scenario, params, check_bool("scenery", scenery))
    task = TrackingTask(
        scenario,
        free=free,
        observe_velocities=observe_velocities,
        trajectory=trajectory,
        params=params,
        random=random,
        sensors=sensors,
        faults=tuple(faults),
        dvl_outages=tuple(dvl_outages),
        initial_roll=initial_roll,
    )
    return control.Environment(physics, task, time_limit=scenario.time_limit, **environment_kwargs)


def register_tasks(suite: containers.TaggedTasks, make_physics: PhysicsFactory, *, free: bool) -> None:
    """Add the paper scenarios, the stuck-angle sweep and the random-start task to ``suite``."""

    def factory_for(sc: Scenario):
        def factory(
            time_limit=None,
            random=None,
            observe_velocities=False,
            trajectory=None,
            params=None,
            environment_kwargs=None,
            current=None,
            uncertainty=None,
            fin_stall=None,
            sensors="ideal",
            initial_roll=0.0,
            scenery=True,
        ):
            return make_environment(
                scenarios.with_conditions(sc, current=current, uncertainty=uncertainty, fin_stall=fin_stall),
                make_physics,
                free=free,
                time_limit=time_limit,
                random=random,
                observe_velocities=observe_velocities,
                trajectory=trajectory,
                params=params,
                environment_kwargs=environment_kwargs,
                sensors=sensors,
                initial_roll=initial_roll,
                scenery=scenery,
            )

        factory.__name__ = factory.__qualname__ = sc.name
        factory.__doc__ = sc.description
        return factory

    for name, sc in scenarios.SCENARIOS.items():
        suite.add(*_TAGS[name])(factory_for(sc))

    def stuck_sweep(
        angle_deg=0.0,
        fin=1,
        time_limit=None,
        random=None,
        observe_velocities=False,
        trajectory=None,
        params=None,
        environment_kwargs=None,
        current=None,
        uncertainty=None,
        fin_stall=None,
        sensors="ideal",
        scenery=True,
    ):
        return factory_for(scenarios.stuck_sweep(angle_deg, fin))(
            current=current,
            uncertainty=uncertainty,
            fin_stall=fin_stall,
            time_limit=time_limit,
            random=random,
            observe_velocities=observe_velocities,
            trajectory=trajectory,
            params=params,
            environment_kwargs=environment_kwargs,
            sensors=sensors,
            scenery=scenery,
        )

    stuck_sweep.__doc__ = (
        "Fig. 18: one fin (default fin 1) stuck at angle_deg in [-30, 30] deg, xi = 0.5; "
        f"the sweep grid is {scenarios.SWEEP_ANGLES_DEG[0]}..{scenarios.SWEEP_ANGLES_DEG[-1]} deg "
        f"in steps of {scenarios.SWEEP_ANGLES_DEG[1] - scenarios.SWEEP_ANGLES_DEG[0]}"
    )
    suite.add("paper", "stuck", "sweep")(stuck_sweep)

    suite.add("random")(factory_for(scenarios.random_start()))
    suite.add("conditions", "current")(factory_for(scenarios.head_current()))
    if free:
        suite.add("conditions", "current")(factory_for(scenarios.cross_current()))
    suite.add("conditions", "uncertainty")(factory_for(scenarios.uncertain()))
    fault_tasks.register_fault_tasks(
        suite, functools.partial(make_environment, make_physics=make_physics, free=free)
    )
