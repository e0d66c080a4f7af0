"""A controller as a dm_env policy: TimeStep -> action, reading only the observation.

The policy turns the task's named observation into the controller's
:class:`xauv_mj.controllers.Measurement` (time, position, depth, pitch, pitch rate, fin angles:
no linear velocities, Assumption 3) and the controller's ``Command`` into the task's action
``[thrust, fin1..fin4]``. It learns which fins are stuck, and the allocation weight xi, from the
scenario, because the paper assumes the fault is known (Section 4.4).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, Mapping

import numpy as np

from xauv_mj.params import VehicleParams

CONTROLLERS = ("proposed", "pid", "smc")


def _default_factory():
    from xauv_mj.controllers import make_controller

    return make_controller


@dataclasses.dataclass(frozen=True)
class _Measurement:
    """Same fields as xauv_mj.controllers.Measurement, for custom controller factories."""

    t: float
    x: float
    z: float
    theta: float
    q: float
    fins: tuple


def _measurement_class():
    try:
        from xauv_mj.controllers import Measurement
    except ImportError:
        return _Measurement
    return Measurement


class ControllerPolicy:
    """The proposed controller (or the PID or SMC baseline of Section 4.1) acting on TimeSteps.

    Parameters
    ----------
    controller : 'proposed', 'pid' or 'smc'.
    scenario : the task's :class:`~xauv_mj.tasks.scenarios.Scenario`; gives stuck fins and xi.
    trajectory : the reference the controller tracks (the task's trajectory, so both agree).
    control_timestep : s, the environment's control period.
    params : the vehicle model the controller is designed with.
    options : passed through to ``make_controller``.
    controller_factory : replaces ``xauv_mj.controllers.make_controller`` (tests, extensions).
    """

    def __init__(
        self,
        controller: str = "proposed",
        *,
        scenario: Any = None,
        trajectory: Any = None,
        control_timestep: float = 0.02,
        params: VehicleParams = VehicleParams(),
        options: Mapping[str, Any] | None = None,
        controller_factory: Callable[..., Any] | None = None,
    ):
        if controller not in CONTROLLERS:
            raise ValueError(f"unknown controller {controller!r}; expected one of {list(CONTROLLERS)}")
        if not (control_timestep > 0 and math.isfinite(control_timestep)):
            raise ValueError(f"control_timestep must be positive and finite, got {control_timestep!r}")
        self.name = controller
        self.scenario = scenario
        stuck = dict(scenario.stuck_fin_map) if scenario is not None else {}
        xi = scenario.xi if scenario is not None else 0.5
        kwargs: dict[str, Any] = dict(params=params, trajectory=trajectory, xi=xi, stuck_fins=stuck or None,
                                      dt=control_timestep)
        if options:
            kwargs["options"] = options
        factory = controller_factory if controller_factory is not None else _default_factory()
        self.controller = factory(controller, **kwargs)
        self._measurement = _measurement_class()
        self._action = np.zeros(5)

    @classmethod
    def for_environment(cls, env, controller: str = "proposed", **kwargs) -> "ControllerPolicy":
        """A policy matched to ``env``: its scenario, trajectory and control timestep."""
        task = env.task
        return cls(
            controller,
            scenario=task.scenario,
            trajectory=task.trajectory,
            control_timestep=env.control_timestep(),
            **kwargs,
        )

    def measurement(self, observation: Mapping[str, np.ndarray]):
        """The controller's Measurement from the named observation (no velocities are read)."""
        pos = observation["position"]
        fins = observation["fin_angles"]
        return self._measurement(
            t=float(observation["time"]),
            x=float(pos[0]),
            z=float(pos[1]),
            theta=float(observation["pitch"]),
            q=float(observation["pitch_rate"]),
            fins=fins,
        )

    def __call__(self, timestep) -> np.ndarray:
        """The action ``[thrust, fin1..fin4]`` for ``timestep``; the first step of an episode resets."""
        m = self.measurement(timestep.observation)
        if timestep.first():
            self.controller.reset(m)
        cmd = self.controller.step(m)
        a = self._action = np.empty(5)
        a[0] = cmd.thrust
        a[1:] = cmd.fins
        return a

    def diagnostics(self) -> dict:
        """The controller's internal signals of the last step (observer estimates, desired values)."""
        return self.controller.diagnostics()
