"""Plant 'mujoco-6dof': the vehicle on MuJoCo with all 6 DOF; lateral deviation, heading and roll observed."""

from __future__ import annotations

from dm_control.utils import containers

from xauv_mj.tasks import mujoco
from xauv_mj.tasks.common import register_tasks
from xauv_mj.tasks.scenarios import Scenario
from xauv_mj.vehicle.params import VehicleParams

SUITE = containers.TaggedTasks()
VARIANT = "free"  # the MJCF's mechanical variant


def make_physics(scenario: Scenario, params: VehicleParams = VehicleParams(), scenery: bool = True):
    """6-DOF MuJoCo physics for ``scenario``."""
    return mujoco.make_physics(scenario, params, scenery, variant=VARIANT)


register_tasks(SUITE, make_physics, free=True)
