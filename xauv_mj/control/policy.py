"""A controller as a dm_env policy: TimeStep -> action, reading only the observation.

The policy turns the task's named observation into the controller's
:class:`xauv_mj.control.paper.controllers.Measurement` (time, position, depth, pitch, pitch rate, fin angles:
no linear velocities, Assumption 3) and the controller's ``Command`` into the task's action
``[thrust, fin1..fin4]``. It learns which fins are stuck, and the allocation weight xi, from the
scenario, because the paper assumes the fault is known (Section 4.4).

Beyond the paper, on free (6-DOF) tasks the policy by default adds the horizontal-plane and roll
stabiliser of :mod:`xauv_mj.control.six_dof.lateral` (``lateral_hold=True``): its roll and yaw demands are
allocated together with the controller's pitch demand tau_qd by
:class:`xauv_mj.control.paper.allocation.ThreeAxisFinAllocator`, replacing eq. (39). It reads the lateral
deviation, heading, roll and the gyro rates p, r, still no linear velocity.
``lateral_hold=False`` is exactly the paper's controller, the only choice on planar and paper
tasks. ``trim_schedule=True`` (opt-in) takes the hold's roll and crab references and the
allocator's centre from the 6-DOF trim of the stuck fins (:mod:`xauv_mj.control.six_dof.trim_references`).

Beyond the paper: with a DVL in the observation (``dvl_valid``, sensors other than ideal) the
policy passes its velocity while valid (``use_dvl``), and a
:class:`xauv_mj.control.fault_detection.FinFaultDetector` (``fault_detection``) hands the fins it
finds stuck to the allocators at run time.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import dm_env
import numpy as np

from xauv_mj.control.fault_detection import DetectorSettings, FinFaultDetector
from xauv_mj.control.paper.allocation import DEFAULT_AXIS_WEIGHTS, ThreeAxisFinAllocator
from xauv_mj.control.paper.controllers import CONTROLLERS, Measurement, make_controller
from xauv_mj.control.paper.trajectory import path_speed
from xauv_mj.control.six_dof.lateral import LateralGains, LateralHold
from xauv_mj.control.six_dof.trim_references import TrimCentredAllocator, TrimReferences, trim_references
from xauv_mj.vehicle.params import VehicleParams


def _missing_entry(error: KeyError, observation: Mapping[str, np.ndarray]) -> ValueError:
    """The ValueError for an observation without the entry of ``error``, naming the keys present."""
    return ValueError(f"observation has no entry {error.args[0]!r}; it has {sorted(observation)}")


class ControllerPolicy:
    """The proposed controller (or the PID or SMC baseline of Section 4.1) acting on TimeSteps.

    Parameters
    ----------
    controller : a key of :data:`xauv_mj.control.paper.controllers.CONTROLLERS`.
    scenario : the task's :class:`~xauv_mj.tasks.scenarios.Scenario`; gives stuck fins and xi.
    trajectory : the reference the controller tracks (the task's trajectory, so both agree).
    params : the vehicle model the controller is designed with.
    options : passed through to ``make_controller``.
    controller_factory : replaces :func:`xauv_mj.control.paper.controllers.make_controller` (tests, extensions).
    free : whether the task is a free (6-DOF) one, whose observation has the lateral entries.
    lateral_hold : whether to add the 6-DOF heading and roll hold (beyond the paper); None (the
        default) turns it on for free tasks and off otherwise. Off is exactly the paper's
        controller, the only choice on planar and paper tasks.
    lateral_gains : :class:`xauv_mj.control.six_dof.lateral.LateralGains` for the hold.
    trim_schedule : with stuck fins, take the hold's roll and heading references and the
        allocator's centre from the 6-DOF trim of the stuck fins at the path's speed
        (:mod:`xauv_mj.control.six_dof.trim_references`); without, today's hold. Off by default, which
        keeps today's logs. A :class:`~xauv_mj.control.six_dof.trim_references.TrimReferences` is taken
        as it is (:mod:`xauv_mj.control.six_dof.inverted_flight` passes the inverted trim's).
    fault_detection : False (off), True or a
        :class:`~xauv_mj.control.fault_detection.DetectorSettings`; ``for_environment`` turns it on
        for tasks with sensors other than ideal or with faults, with the servo's slew limit.
    use_dvl : pass the observation's DVL velocity (``dvl_velocity`` while ``dvl_valid``) to the
        controller; ``for_environment`` turns it on when the observation has a DVL.
    axis_weights : (w_K, w_M, w_N) of the three-axis allocator (default
        :data:`xauv_mj.control.paper.allocation.DEFAULT_AXIS_WEIGHTS`).
    demand_limit : the allocator's demand limit, in multiples of the attainable moment range
        (None: off). Measured on the 6-DOF runs with the default weights: without it the paper's
        pitch demand winds up far beyond reach and the nominal start yaws 14 deg (case 8: 24
        deg); 2 gives 2.4 deg (2.2 deg); 3 lets the heading swing more (3.8 deg nominal, 4.9 deg
        in case 5 against 3.4 deg); 0.5 cuts the pitch demand too early (case 5 depth error
        13 m against 7.5 m).

    The controller steps at the observation's time, so the policy needs no control period of its
    own: the environment's is the only one.
    """

    def __init__(
        self,
        controller: str = "proposed",
        *,
        scenario: Any = None,
        trajectory: Any = None,
        params: VehicleParams = VehicleParams(),
        options: Mapping[str, Any] | None = None,
        controller_factory: Callable[..., Any] | None = None,
        free: bool = False,
        lateral_hold: bool | None = None,
        lateral_gains: LateralGains | None = None,
        axis_weights: Any = None,
        demand_limit: float | None = 2.0,
        trim_schedule: bool | TrimReferences = False,
        fault_detection: DetectorSettings | bool = False,
        use_dvl: bool = False,
    ):
        if controller not in CONTROLLERS:
            raise ValueError(f"unknown controller {controller!r}; expected one of {list(CONTROLLERS)}")
        self.name = controller
        self.scenario = scenario
        stuck = dict(scenario.stuck_fin_map) if scenario is not None else {}
        xi = scenario.xi if scenario is not None else 0.5
        kwargs: dict[str, Any] = dict(params=params, trajectory=trajectory, xi=xi, stuck_fins=stuck or None)
        if options:
            kwargs["options"] = options
        factory = make_controller if controller_factory is None else controller_factory
        self.controller = factory(controller, **kwargs)
        self.free = bool(free)
        self.lateral_hold = None  # the LateralHold, when on
        self.allocator = self.controller.allocator  # eq. (39), or the hold's three-axis allocator
        self.trim_references = _trim_references(trim_schedule, stuck, trajectory)
        if _hold_wanted(lateral_hold, self.free, trim_schedule):
            self._setup_hold(xi, stuck, lateral_gains, axis_weights, demand_limit)
        self._known_stuck = stuck
        self.use_dvl = bool(use_dvl)
        self.detector = None
        if fault_detection is not False:
            settings = DetectorSettings() if fault_detection is True else fault_detection
            self.detector = FinFaultDetector(settings, fin_max=params.fin_max)
        self._commanded_fins = None

    def _setup_hold(self, xi, stuck, lateral_gains, axis_weights, demand_limit) -> None:
        """The lateral hold and the allocator of its roll and yaw demands with tau_qd: the plain
        three-axis one, or centred on the trim's fins where the trim references give them."""
        self.lateral_hold = LateralHold(LateralGains() if lateral_gains is None else lateral_gains)
        kwargs = dict(
            xi=xi,
            weights=DEFAULT_AXIS_WEIGHTS if axis_weights is None else axis_weights,
            stuck_fins=stuck or None,
            demand_limit=demand_limit,
        )
        refs = self.trim_references
        if refs is None:
            self.allocator = ThreeAxisFinAllocator(**kwargs)
            return
        self.lateral_hold.set_references(refs.roll, refs.heading)
        if refs.fins is None:
            self.allocator = ThreeAxisFinAllocator(**kwargs)
        else:
            self.allocator = TrimCentredAllocator(refs.fins, **kwargs)

    @classmethod
    def for_environment(cls, env, controller: str = "proposed", **kwargs) -> ControllerPolicy:
        """A policy matched to ``env``: its scenario, trajectory and plant (free or not); a
        ``trajectory`` keyword replaces the one the controller tracks (the task still measures
        against its own)."""
        task = task_of(env)
        sensors = getattr(task, "sensors", None)
        if (
            "fault_detection" not in kwargs
            and sensors is not None
            and (task.strikes_faults or not sensors.is_ideal)
        ):
            # the detector runs on every task with real sensors or faults, never on the paper's ideal ones
            ideal_fins = getattr(env.physics, "ideal_fins", True)  # the paper plant's fins follow at once
            kwargs["fault_detection"] = DetectorSettings(
                servo_rate_limit=sensors.servo_rate_limit,
                servo_frequency=math.inf if ideal_fins else DetectorSettings.servo_frequency,
            )
        kwargs.setdefault("use_dvl", "dvl_valid" in env.observation_spec())
        return cls(
            controller,
            scenario=task.scenario,
            trajectory=kwargs.pop("trajectory", task.trajectory),
            free=bool(getattr(task, "free", False)),
            **kwargs,
        )

    def measurement(self, observation: Mapping[str, np.ndarray]) -> Measurement:
        """The controller's Measurement from the named observation (no velocities are read)."""
        try:
            x, z = observation["position"].tolist()
            return Measurement(
                t=float(observation["time"]),
                x=x,
                z=z,
                theta=float(observation["pitch"]),
                q=float(observation["pitch_rate"]),
                fins=observation["fin_angles"],
                velocity=self._dvl(observation),
            )
        except KeyError as exc:
            raise _missing_entry(exc, observation) from None

    def _dvl(self, observation) -> tuple[float, float] | None:
        """The DVL's (u, w) while it is valid and used, else None."""
        if not self.use_dvl or float(observation["dvl_valid"]) < 0.5:
            return None
        v = observation["dvl_velocity"]
        return float(v[0]), float(v[-1])

    def __call__(self, timestep) -> np.ndarray:
        """The action ``[thrust, fin1..fin4]`` for ``timestep``; the first step of an episode resets.

        The controller's demands (thrust, tau_qd) and, on free tasks, the hold's roll and yaw
        demands are allocated here: the controller never calls back into the policy."""
        if not isinstance(timestep, dm_env.TimeStep):
            raise ValueError(f"a policy acts on a dm_env TimeStep, got {timestep!r:.100}")
        meas = self.measurement(timestep.observation)
        if timestep.first():
            self.controller.reset(meas)
            if self.lateral_hold is not None:
                self.lateral_hold.reset(meas.t)
            if self.detector is not None:
                self.detector.reset(meas.t, meas.fins)
                self._reconfigure()
        elif self.detector is not None and self.detector.update(meas.t, self._commanded_fins, meas.fins):
            self._reconfigure()
        lateral = self._lateral_step(meas.t, timestep.observation) if self.lateral_hold is not None else None
        demand = self.controller.demand(meas)
        if lateral is None:
            fins, status = self.allocator.allocate(demand.tau_qd, demand.u_hat)
        else:
            K_d, N_d = lateral
            fins, status = self.allocator.allocate((K_d, demand.tau_qd, N_d), demand.u_hat)
        fins = self.controller.apply(fins, status)
        action = np.concatenate(([demand.thrust], fins))
        self._commanded_fins = action[1:]
        return action

    def _reconfigure(self) -> None:
        """Hand the known and the detected stuck fins to the allocators."""
        stuck = {**self._known_stuck, **self.detector.faults}
        self.controller.set_stuck_fins(stuck)
        if self.allocator is not self.controller.allocator:
            self.allocator.set_stuck_fins(stuck)

    def _lateral_step(self, t: float, observation) -> tuple[float, float]:
        """(K_d, N_d) of the lateral hold from the free task's lateral deviation, heading, roll, p, r."""
        try:
            entries = [observation[key] for key in ("lateral", "heading", "roll", "roll_rate", "yaw_rate")]
        except KeyError as exc:
            raise _missing_entry(exc, observation) from None
        y, psi, phi, p, r = (float(v) for v in entries)
        return self.lateral_hold.step(t, y, psi, phi, p, r)

    def diagnostics(self) -> dict:
        """The controller's internal signals of the last step (observer estimates, desired values)."""
        d = self.controller.diagnostics()
        if self.lateral_hold is not None:
            d.update(self.lateral_hold.diagnostics())
        if self.detector is not None:
            found = sorted(self.detector.faults)
            fin = found[0] if found else 0
            d["fault_fin"] = float(fin)
            d["fault_angle"] = self.detector.faults.get(fin, float("nan"))
            d["fault_detected_at"] = self.detector.detection_times.get(fin, float("nan"))
        return d


def task_of(env):
    """The tracking task of ``env``; ValueError if ``env`` is not an environment of xauv_mj.tasks."""
    task = getattr(env, "task", None)
    if task is None or not hasattr(task, "scenario"):
        raise ValueError(f"expected a dm_control environment of xauv_mj.tasks, got {env!r:.100}")
    return task


def _hold_wanted(lateral_hold, free: bool, trim_schedule) -> bool:
    """Whether the policy adds the lateral hold: ``lateral_hold`` (None: on free tasks), checked."""
    if lateral_hold is None:
        lateral_hold = free
    if not isinstance(lateral_hold, bool):
        raise ValueError(f"lateral_hold must be True, False or None, got {lateral_hold!r}")
    if lateral_hold and not free:
        raise ValueError(
            "lateral_hold=True needs a free (6-DOF) task: planar and paper tasks have no "
            "lateral, heading or roll to hold"
        )
    if trim_schedule is not False and not lateral_hold:
        raise ValueError("trim_schedule=True needs the lateral hold of a free (6-DOF) task")
    return lateral_hold


def _trim_references(trim_schedule, stuck: Mapping[int, float], trajectory) -> TrimReferences | None:
    """The hold's trim references: given (the inverted flight passes the inverted trim's), the
    trim of the stuck fins at the path's speed (``trim_schedule=True`` with a fault), or none."""
    if isinstance(trim_schedule, TrimReferences):
        return trim_schedule
    if trim_schedule is not True and trim_schedule is not False:
        raise ValueError(f"trim_schedule must be True, False or TrimReferences, got {trim_schedule!r}")
    if trim_schedule and stuck:
        # Only with a fault: fault-free, the plain hold is better (case 2 on the 6-DOF plant:
        # 0.79 cm, 0.90 cm with the trim's roll reference and centred allocator; docs/six_dof.md).
        return trim_references(stuck, path_speed(trajectory))
    return None
