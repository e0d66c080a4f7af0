"""Plant 'mujoco': the vehicle on MuJoCo with the paper's 3 DOF (surge, heave, pitch)."""

from __future__ import annotations

from dm_control.utils import containers

from xauv_mj.tasks.common import register_tasks
from xauv_mj.tasks.scenarios import Scenario
from xauv_mj.vehicle.disturbances import disturbance_case
from xauv_mj.vehicle.params import FinGeometry, LateralParams, VehicleParams
from xauv_mj.vehicle.physics import load_physics

SUITE = containers.TaggedTasks()
VARIANT = "planar"  # the MJCF's mechanical variant


def make_physics(
    scenario: Scenario, params: VehicleParams = VehicleParams(), scenery: bool = True, variant: str = VARIANT
):
    """MuJoCo physics for ``scenario``: its disturbance and stuck fins applied in every physics step;
    ``scenery`` as :func:`xauv_mj.vehicle.physics.load_physics`."""
    return load_physics(
        variant,
        params=params,
        lateral=LateralParams(),
        fins=FinGeometry(),
        disturbance=disturbance_case(scenario.disturbance_case),
        stuck_fins=scenario.stuck_fin_map or None,
        current=scenario.current,
        stall=scenario.fin_stall,
        scenery=scenery,
    )


register_tasks(SUITE, make_physics, free=False)
