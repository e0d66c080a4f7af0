"""A controller as a dm_env policy: TimeStep -> action, reading only the observation.

The policy turns the task's named observation into the controller's
:class:`xauv_mj.control.controllers.Measurement` (time, position, depth, pitch, pitch rate, fin angles:
no linear velocities, Assumption 3) and the controller's ``Command`` into the task's action
``[thrust, fin1..fin4]``. It learns which fins are stuck, and the allocation weight xi, from the
scenario, because the paper assumes the fault is known (Section 4.4).

Beyond the paper, on free (6-DOF) tasks the policy by default adds the horizontal-plane and roll
stabiliser of :mod:`xauv_mj.control.lateral` (``lateral="hold"``): its roll and yaw demands are
allocated together with the controller's pitch demand tau_qd by
:class:`xauv_mj.control.allocation.ThreeAxisFinAllocator`, replacing eq. (39). It reads the lateral
deviation, heading, roll and the gyro rates p, r, still no linear velocity. ``lateral="none"``
is exactly the paper's controller, the only choice on planar and paper tasks.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from xauv_mj.vehicle.params import VehicleParams

CONTROLLERS = ("proposed", "pid", "smc")
LATERAL_MODES = ("hold", "none")


def _default_factory():
    from xauv_mj.control.controllers import make_controller

    return make_controller


@dataclasses.dataclass(frozen=True)
class _Measurement:
    """Same fields as xauv_mj.control.controllers.Measurement, for custom controller factories."""

    t: float
    x: float
    z: float
    theta: float
    q: float
    fins: tuple


def _measurement_class():
    try:
        from xauv_mj.control.controllers import Measurement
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
    controller_factory : replaces ``xauv_mj.control.controllers.make_controller`` (tests, extensions).
    free : whether the task is a free (6-DOF) one, whose observation has the lateral entries.
    lateral : 'hold' (the 6-DOF stabiliser, beyond the paper) or 'none' (the paper's controller
        alone); default 'hold' on free tasks and 'none' otherwise.
    lateral_gains : :class:`xauv_mj.control.lateral.LateralGains` for the hold.
    axis_weights : (w_K, w_M, w_N) of the three-axis allocator (default
        :data:`xauv_mj.control.allocation.DEFAULT_AXIS_WEIGHTS`).
    demand_limit : the allocator's demand limit, in multiples of the attainable moment range
        (None: off). Measured on the 6-DOF runs with the default weights: without it the paper's
        pitch demand winds up far beyond reach and the nominal start yaws 14 deg (case 8: 24
        deg); 2 gives 2.4 deg (2.2 deg); 3 lets the heading swing more (3.8 deg nominal, 4.9 deg
        in case 5 against 3.4 deg); 0.5 cuts the pitch demand too early (case 5 depth error
        13 m against 7.5 m).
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
        free: bool = False,
        lateral: str | None = None,
        lateral_gains: Any = None,
        axis_weights: Any = None,
        demand_limit: float | None = 2.0,
    ):
        if controller not in CONTROLLERS:
            raise ValueError(f"unknown controller {controller!r}; expected one of {list(CONTROLLERS)}")
        if not (control_timestep > 0 and math.isfinite(control_timestep)):
            raise ValueError(f"control_timestep must be positive and finite, got {control_timestep!r}")
        self.name = controller
        self.scenario = scenario
        stuck = dict(scenario.stuck_fin_map) if scenario is not None else {}
        xi = scenario.xi if scenario is not None else 0.5
        kwargs: dict[str, Any] = dict(
            params=params, trajectory=trajectory, xi=xi, stuck_fins=stuck or None, dt=control_timestep
        )
        if options:
            kwargs["options"] = options
        factory = controller_factory if controller_factory is not None else _default_factory()
        self.controller = factory(controller, **kwargs)
        self._measurement = _measurement_class()
        self._action = np.zeros(5)
        self.free = bool(free)
        if lateral is None:
            lateral = "hold" if self.free else "none"
        if lateral not in LATERAL_MODES:
            raise ValueError(f"unknown lateral mode {lateral!r}; expected one of {list(LATERAL_MODES)}")
        if lateral == "hold" and not self.free:
            raise ValueError(
                "lateral='hold' needs a free (6-DOF) task: planar and paper tasks have no "
                "lateral, heading or roll to hold"
            )
        self.lateral = lateral
        self.lateral_hold = None
        self.allocator3 = None
        self._lat_tau = (0.0, 0.0)
        if lateral == "hold":
            self._setup_hold(xi, stuck, lateral_gains, axis_weights, demand_limit)

    def _setup_hold(self, xi, stuck, lateral_gains, axis_weights, demand_limit) -> None:
        from xauv_mj.control.allocation import DEFAULT_AXIS_WEIGHTS, ThreeAxisFinAllocator
        from xauv_mj.control.lateral import LateralGains, LateralHold

        hook = getattr(self.controller, "set_fin_allocation", None)
        if hook is None:
            raise ValueError(
                f"lateral='hold' needs a controller with set_fin_allocation, got {self.controller!r}"
            )
        self.lateral_hold = LateralHold(LateralGains() if lateral_gains is None else lateral_gains)
        self.allocator3 = ThreeAxisFinAllocator(
            xi=xi,
            weights=DEFAULT_AXIS_WEIGHTS if axis_weights is None else axis_weights,
            stuck_fins=stuck or None,
            demand_limit=demand_limit,
        )
        alloc = self.allocator3.allocate

        def allocate(tau_qd: float, u_hat: float):
            K_d, N_d = self._lat_tau
            return alloc((K_d, tau_qd, N_d), u_hat)

        hook(allocate)

    @classmethod
    def for_environment(cls, env, controller: str = "proposed", **kwargs) -> ControllerPolicy:
        """A policy matched to ``env``: its scenario, trajectory and control timestep."""
        task = env.task
        return cls(
            controller,
            scenario=task.scenario,
            trajectory=task.trajectory,
            control_timestep=env.control_timestep(),
            free=bool(getattr(task, "free", False)),
            **kwargs,
        )

    def measurement(self, observation: Mapping[str, np.ndarray]):
        """The controller's Measurement from the named observation (no velocities are read)."""
        x, z = np.asarray(observation["position"], dtype=float).tolist()  # floats in one call
        # Positional (t, x, z, theta, q, fins): the field order of Measurement; cheaper than keywords.
        return self._measurement(
            float(observation["time"]),
            x,
            z,
            float(observation["pitch"]),
            float(observation["pitch_rate"]),
            observation["fin_angles"],
        )

    def __call__(self, timestep) -> np.ndarray:
        """The action ``[thrust, fin1..fin4]`` for ``timestep``; the first step of an episode resets."""
        obs = timestep.observation
        m = self.measurement(obs)
        first = timestep.first()
        if first:
            self.controller.reset(m)
        hold = self.lateral_hold
        if hold is not None:
            if first:
                hold.reset(m.t)
            self._lat_tau = hold.step(
                m.t,
                float(obs["lateral"]),
                float(obs["heading"]),
                float(obs["roll"]),
                float(obs["roll_rate"]),
                float(obs["yaw_rate"]),
            )
        cmd = self.controller.step(m)
        a = self._action = np.empty(5)
        a[0] = cmd.thrust
        a[1:] = cmd.fins
        return a

    def diagnostic_values(self) -> list[float]:
        """The values of :meth:`diagnostics` in its key order (the runner's per-step log row)."""
        values = getattr(self.controller, "diagnostic_values", None)
        if values is None or self.lateral_hold is not None:
            return list(self.diagnostics().values())
        return values()

    def diagnostics(self) -> dict:
        """The controller's internal signals of the last step (observer estimates, desired values)."""
        d = self.controller.diagnostics()
        if self.lateral_hold is not None:
            d.update(self.lateral_hold.diagnostics())
        return d
