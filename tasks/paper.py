"""Plant 'paper': the paper's 3-DOF ODE, eqs. (1)-(4), with the mujoco plant's specs and observations."""

from __future__ import annotations

from dm_control.utils import containers

from xauv_mj.tasks.common import register_tasks
from xauv_mj.tasks.scenarios import Scenario
from xauv_mj.vehicle.disturbances import disturbance_case
from xauv_mj.vehicle.paper_physics import PaperPhysics
from xauv_mj.vehicle.params import VehicleParams

SUITE = containers.TaggedTasks()


def make_physics(
    scenario: Scenario, params: VehicleParams = VehicleParams(), scenery: bool = True
) -> PaperPhysics:
    """The paper's plant with the scenario's disturbance, current and ideal fins (stuck ones frozen).

    ``scenery`` changes nothing: the ODE has no MuJoCo model to draw."""
    del scenery
    if scenario.fin_stall is not None:
        raise ValueError(
            f"fin_stall={scenario.fin_stall!r}: the paper plant keeps eq. (4)'s linear lift; "
            "fin stall runs on 'mujoco' and 'mujoco-6dof'"
        )
    return PaperPhysics(
        params,
        disturbance=disturbance_case(scenario.disturbance_case),
        stuck_fins=scenario.stuck_fin_map,
        current=scenario.current,
    )


register_tasks(SUITE, make_physics, free=False)
