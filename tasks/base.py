"""The trajectory-tracking task shared by every plant: observations, actions, reward, faults.

Observations (named, paper frame, SI units):

============== ======= =========================================================
name           shape   meaning
============== ======= =========================================================
time           ()      simulation time t, s (the reference is a function of it)
position       (2,)    x (m, forward) and depth z (m, positive down)
pitch          ()      theta, rad, positive nose-up
pitch_rate     ()      q, rad/s
fin_angles     (4,)    measured angles of fins 1..4, rad
reference      (2,)    desired x_d and z_d at time t, m
lateral        ()      free (6-DOF) tasks only: sideways deviation y, m (starboard positive)
heading        ()      free tasks only: yaw, rad
roll           ()      free tasks only: roll, rad
roll_rate      ()      free tasks only: body roll rate p, rad/s (a gyro)
yaw_rate       ()      free tasks only: body yaw rate r, rad/s (a gyro)
velocity       (2,)    with ``observe_velocities=True`` only: u, w, m/s ((3,) u, v, w when free)
dvl_velocity   (2,)    sensors other than ideal: the DVL's u, w, m/s ((3,) free), held
dvl_valid      ()      sensors other than ideal: 1 while the DVL gives a velocity, else 0
============== ======= =========================================================

Linear velocities are left out by default: the paper's Assumption 3 (velocity sensor failure).

``sensors`` (default ``"ideal"``, today's exact read-outs) picks a preset of
:mod:`xauv_mj.sensors.presets`; any other preset measures position, pitch, rates and fin angles
through :class:`xauv_mj.sensors.suite.SensorSuite` (noise, sample rates, the fused acoustic fix)
and limits the fin servos' slew rate. ``faults`` are :class:`xauv_mj.vehicle.faults.Fault` that
strike during the run; ``dvl_outages`` are the (start, end) s intervals without a DVL; a
``schedule`` (xauv_mj/tasks/fault_tasks.py) draws an episode's fault from the task's random state.

Actions: ``[thrust (N), fin1, fin2, fin3, fin4 (rad)]`` bounded by Remark 1's limits (the MJCF
ctrlrange). The reward is dm_control's gaussian ``rewards.tolerance`` of the position error (as
:mod:`xauv_mj.tasks.reward_kernel` computes it): 1 within 5 cm, 0.1 at one hull length.
"""

from __future__ import annotations

import collections
import math
from typing import Any

import numpy as np
from dm_control.rl import control
from dm_env import specs

from xauv_mj.control.paper.trajectory import Sinusoid
from xauv_mj.errors import ACTION_NAMES
from xauv_mj.sensors.presets import sensor_preset
from xauv_mj.sensors.suite import SensorSuite, check_outages
from xauv_mj.tasks.fault_tasks import DVL
from xauv_mj.tasks.reward_kernel import GaussianTolerance
from xauv_mj.tasks.scenarios import Scenario
from xauv_mj.vehicle.disturbances import disturbance_case
from xauv_mj.vehicle.faults import ActuatorFaults, Fault
from xauv_mj.vehicle.params import HullGeometry, VehicleParams
from xauv_mj.vehicle.uncertainty import Uncertainty

CONTROL_TIMESTEP = 0.02  # (Seconds) the paper prints none; erratum 11
# (Meters) full reward within 5 cm of the reference, 0.1 one hull length further out.
_REWARD = GaussianTolerance(lower=0.0, upper=0.05, margin=HullGeometry().length, value_at_margin=0.1)
_DEG = math.pi / 180.0
# The observation's entries in the order get_observation gives them, and their shapes.
_SHAPES = {"time": (), "position": (2,), "pitch": (), "pitch_rate": (), "fin_angles": (4,), "reference": (2,)}
_FREE_SHAPES = {"lateral": (), "heading": (), "roll": (), "roll_rate": (), "yaw_rate": ()}


def tracking_error(position, reference, free: bool) -> tuple[float, float, float]:
    """The error (x - x_d, y, z - z_d), m, of the true ``position`` (x, y, z) from the
    ``reference`` (x_d, z_d): the lateral deviation y counts on the free (6-DOF) tasks, whose path
    lies in the plane y = 0; on the planar and paper plants it is 0."""
    x, y, z = position
    x_d, z_d = reference
    return x - x_d, (y if free else 0.0), z - z_d


def position_error(e_x: float, e_y: float, e_z: float) -> float:
    """The distance (m) of the error (e_x, e_y, e_z) of :meth:`TrackingTask.tracking_error`: the
    error every front end reports (on the 6-DOF plant the lateral deviation counts)."""
    return math.hypot(e_x, e_y, e_z)


def default_trajectory() -> Sinusoid:
    """The paper's sinusoid x_d = t, z_d = 10 + sin(0.1 t) (Section 4.2)."""
    return Sinusoid()


def check_initial_roll(roll, free: bool) -> float:
    """The start's roll (rad) if finite, within [-pi, pi] and 0 unless ``free``; else ValueError.

    A start rolled over (pi) launches the vehicle inverted: with a fault known before launch
    (the paper's assumption, Section 4.4) the inverted trim may be the only one
    (:mod:`xauv_mj.control.six_dof.inverted_flight`)."""
    if isinstance(roll, bool) or not isinstance(roll, (int, float)) or not math.isfinite(roll):
        raise ValueError(f"initial_roll must be a finite number of radians, got {roll!r}")
    if abs(roll) > math.pi:
        raise ValueError(f"initial_roll must be within [-pi, pi] rad, got {roll!r}")
    if roll and not free:
        raise ValueError(f"initial_roll = {roll!r} rad needs a free (6-DOF) task; this plant has no roll")
    return float(roll)


class TrackingTask(control.Task):
    """Follow a vertical-plane reference under a scenario's disturbances and stuck fins."""

    def __init__(
        self,
        scenario: Scenario,
        *,
        free: bool = False,
        observe_velocities: bool = False,
        trajectory: Any = None,
        params: VehicleParams = VehicleParams(),
        random: Any = None,
        sensors: Any = "ideal",
        faults: tuple[Fault, ...] = (),
        dvl_outages: tuple[tuple[float, float], ...] = (),
        schedule: Any = None,
        initial_roll: float = 0.0,
    ):
        self.initial_roll = check_initial_roll(initial_roll, free)
        if not isinstance(random, np.random.RandomState):
            random = np.random.RandomState(random)
        self._random = random
        self.scenario = scenario
        self.free = bool(free)
        self.observe_velocities = bool(observe_velocities)
        self.trajectory = trajectory if trajectory is not None else default_trajectory()
        self.params = params
        self._disturbance = disturbance_case(scenario.disturbance_case)
        self.perturbation = None  # this episode's plant perturbation (scenario.uncertainty > 0)
        high = np.array([params.thrust_max] + [params.fin_max] * 4)
        self._action_spec = specs.BoundedArray((5,), np.float64, -high, high, name="\t".join(ACTION_NAMES))
        self._setup_sensors_and_faults(sensors, faults, dvl_outages, schedule)

    def _setup_sensors_and_faults(self, sensors, faults, dvl_outages, schedule) -> None:
        """The sensor suite (None for the ideal preset without DVL outages) and the actuator stage
        (None when unneeded); ``schedule`` draws the fault of each episode (xauv_mj/tasks/fault_tasks.py)."""
        self.sensors = sensor_preset(sensors)
        self._fixed_faults = tuple(faults)
        for fault in self._fixed_faults:
            if not isinstance(fault, Fault):
                raise ValueError(f"faults must be Fault objects, got {fault!r}")
        self._fixed_outages = check_outages(dvl_outages)
        self.schedule = schedule
        self.faults = self._fixed_faults  # this episode's, drawn at each initialize_episode
        self.dvl_outages = self._fixed_outages
        self._suite = None
        if not self.sensors.is_ideal or dvl_outages or (schedule is not None and schedule.kind == DVL):
            self._suite = SensorSuite(self.sensors, self._random, free=self.free, params=self.params)
        self._actuators = None
        if faults or schedule is not None or math.isfinite(self.sensors.servo_rate_limit):
            self._actuators = ActuatorFaults(
                servo_rate_limit=self.sensors.servo_rate_limit,
                fin_max=self.params.fin_max,
                timestep=CONTROL_TIMESTEP,
            )

    @property
    def strikes_faults(self) -> bool:
        """Whether an episode strikes an actuator fault or loses the DVL (the controller is not
        told which or when; a policy may only decide from this whether to run a detector)."""
        return bool(self._fixed_faults or self._fixed_outages or self.schedule is not None)

    @property
    def random(self) -> np.random.RandomState:
        """Task-specific random state; the only source of randomness."""
        return self._random

    def action_spec(self, physics):
        return self._action_spec

    def observation_spec(self, physics) -> collections.OrderedDict:
        """The observation's names, shapes and dtype (the module's table), without reading the
        sensors: dm_control's default would build an observation, and with sensors other than
        ideal that draws noise from the task's random state before the episode starts."""
        names = list(_SHAPES)
        if self.free:
            names += list(_FREE_SHAPES)
        if self.observe_velocities:
            names.append("velocity")
        if self._suite is not None:
            names += ["dvl_velocity", "dvl_valid"]
        velocity = (3,) if self.free else (2,)
        shapes = {**_SHAPES, **_FREE_SHAPES, "velocity": velocity, "dvl_velocity": velocity, "dvl_valid": ()}
        return collections.OrderedDict((n, specs.Array(shapes[n], np.float64, name=n)) for n in names)

    def initial_state(self) -> np.ndarray:
        """The scenario's start [x, z, theta, u, w, q], perturbed by ``random`` if it asks for it."""
        state = np.array(self.scenario.initial_state, dtype=float)
        if self.scenario.randomize_initial_state:
            state[1] += self._random.uniform(-2.0, 2.0)  # depth, m
            state[2] += self._random.uniform(-10.0, 10.0) * _DEG  # pitch, rad
            state[3] = self._random.uniform(0.0, 1.0)  # surge, m/s
        return state

    def initialize_episode(self, physics) -> None:
        # The episode's fault is drawn first, as the task's first use of its random state.
        faults, outages = (), ()
        if self.schedule is not None:
            faults, outages = self.schedule.draw(self._random, self.scenario.time_limit)
        self.faults, self.dvl_outages = self._fixed_faults + faults, self._fixed_outages + outages
        physics.set_disturbance(self._disturbance)
        physics.set_stuck_fins(self.scenario.stuck_fin_map)
        physics.set_fin_effectiveness(None)  # a fin_loss fault of the last episode is undone
        state = self.initial_state()
        if self.scenario.uncertainty:  # drawn after the start, so a nominal task draws as before
            self.perturbation = Uncertainty(self.scenario.uncertainty).sample(self._random)
            physics.set_perturbation(self.perturbation)
        if self.initial_roll:  # only free tasks have one (check_initial_roll)
            physics.set_planar_state(state, roll=self.initial_roll)
        else:
            physics.set_planar_state(state)
        if self._suite is not None:
            self._suite.reset_state(self._random, self.dvl_outages)
        if self._actuators is not None:
            self._actuators.reset(self.faults)

    def before_step(self, action, physics) -> None:
        """Send ``action`` to the actuators: the physics checks it by name and shape, and the
        actuators clip it to their range (MuJoCo's ctrlrange; the paper plant clips the same).
        Faults and the servos' slew limit act on it first when the task has them; the sensor suite's
        navigation filter learns the thrust commanded (not what a faulty thruster delivers)."""
        if self._suite is not None:
            self._suite.command(float(action[0]))
        if self._actuators is not None:
            action = self._actuators.apply(action, physics)
        physics.set_control(action)

    def reference(self, t: float) -> tuple[float, float]:
        """Desired (x_d, z_d) at time t, m."""
        x_d, z_d = self.trajectory.reference(t)
        return float(x_d), float(z_d)

    def _readout(self, physics):
        """(t, (x, y, z), (x_d, z_d)) of the current state."""
        t = physics.time()
        return t, physics.inertial_position().tolist(), self.reference(t)

    def get_observation(self, physics) -> collections.OrderedDict:
        if self._suite is not None:
            return self._measured_observation(physics)
        t, (x, y, z), (x_d, z_d) = self._readout(physics)
        obs = collections.OrderedDict()
        obs["time"] = np.array(t)
        obs["position"] = np.array([x, z])
        if self.free:
            roll, pitch, yaw = physics.attitude()  # once for all three (pitch() would compute it too)
        else:
            pitch = physics.pitch()
        obs["pitch"] = np.array(pitch)
        obs["pitch_rate"] = np.array(physics.pitch_rate())
        # Both plants return a fresh float array here, so no second copy is needed.
        obs["fin_angles"] = np.asarray(physics.fin_angles(), dtype=float)
        obs["reference"] = np.array([x_d, z_d])
        if self.free:
            obs["lateral"] = np.array(y)
            obs["heading"] = np.array(yaw)
            obs["roll"] = np.array(roll)
            nu = physics.body_velocity()  # only the angular rates p, r leave here (gyros)
            obs["roll_rate"] = np.array(nu[3])
            obs["yaw_rate"] = np.array(nu[5])
        if self.observe_velocities:
            v = nu if self.free else physics.body_velocity()
            obs["velocity"] = np.array([v[0], v[1], v[2]] if self.free else [v[0], v[2]])
        return obs

    def _measured_observation(self, physics) -> collections.OrderedDict:
        """The observation through the sensor suite (same names, plus the DVL's)."""
        t = physics.time()
        measured = self._suite.read(physics)
        obs = collections.OrderedDict(time=np.array(t))
        for key in ("position", "pitch", "pitch_rate", "fin_angles"):
            obs[key] = measured[key]
        obs["reference"] = np.array(self.reference(t))
        if self.free:
            for key in ("lateral", "heading", "roll", "roll_rate", "yaw_rate"):
                obs[key] = measured[key]
        if self.observe_velocities:
            v = physics.body_velocity()
            obs["velocity"] = np.array([v[0], v[1], v[2]] if self.free else [v[0], v[2]])
        obs["dvl_velocity"] = measured["dvl_velocity"]
        obs["dvl_valid"] = measured["dvl_valid"]
        return obs

    def tracking_error(self, physics) -> tuple[float, float, float]:
        """The true position's error (x - x_d, y, z - z_d), m (:func:`tracking_error`)."""
        _, position, reference = self._readout(physics)
        return tracking_error(position, reference, self.free)

    def position_error(self, physics) -> float:
        """Distance from the reference, m (vertical plane; the free tasks add the lateral deviation)."""
        return position_error(*self.tracking_error(physics))

    def get_reward(self, physics) -> float:
        """dm_control's gaussian ``rewards.tolerance`` of the position error (``_REWARD``)."""
        return _REWARD(self.position_error(physics))
