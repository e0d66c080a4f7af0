"""Inverted flight: the unchanged controller flown in the virtual upright frame (beyond the paper).

With fin 1 stuck at +10, +20 or +30 deg (cases 5-7) the 6-DOF vehicle has no upright trim at the
paper's speed, but it has an inverted one, rolled over by about 180 deg
(:mod:`xauv_mj.vehicle.trim`, branch "inverted"). :class:`InvertedFlightPolicy` flies it: it
turns the observation into the virtual upright frame of :mod:`xauv_mj.vehicle.inverted_frame`
(roll phi - pi, pitch rate -q, yaw rate -r, fins swapped 1 <-> 3, 2 <-> 4 and reversed), runs a
:class:`~xauv_mj.control.policy.ControllerPolicy` there, the paper's laws, lateral hold and
three-axis allocator unchanged, on the virtual vehicle (CG above the CB: z_g -> -z_g, stuck fins
mapped the same way) with the inverted trim's references, and turns its fin commands back.

What changes is the roll hold. Rolled over, the hydrostatic roll moment W z_g sin(phi') is
destabilising: J_x phi'' = W z_g phi' + K, a pole at +sqrt(W z_g / J_x) = 4.9 rad/s. The upright
gains add no roll stiffness (k_phi = 0); here the law must supply it: k_phi = 2 W z_g puts the
closed loop's undamped frequency back at omega_0 = sqrt(W z_g / J_x), and k_p the same damping
ratio 0.7 there (:data:`INVERTED_LATERAL_GAINS`). The fins' whole roll authority at 1 m/s is
about 4 k_lift u^2 fin_max r_cp = 0.86 N m, what the hydrostatics push with at
asin(0.86 / 5.86) = 8.4 deg off the trim's roll: beyond that the vehicle falls back upright, so
the allocator puts roll first (:data:`INVERTED_AXIS_WEIGHTS`). The pitch is unstable too (the BG
moment turns destabilising), so the start must not shake the vehicle: it is launched on the
inverted trim of the path's angle at t = 0, with its roll, pitch and angle of attack at the path
speed (:func:`inverted_launch`, the task's ``initial_roll``), the ESOs start at that state, the
hold's references and integrals start at that trim (``trim_start``), and the controller enters
the path over :data:`ENTRY_DURATION`. Measured (docs/six_dof.md): cases 5, 6 and 7
track within 2.2 mm (case 5 1.5 mm over 600 s, no growth), and 18 of the 21 single fins whose
only trim is inverted; the 3 with the least margin at the launch trim (0.4-4.2 deg) fall back on
the smooth entry and hold entered level (``level_entry``, 4.9-5.1 mm). With two stuck fins that
tie the yaw to the roll the roll angle steers the yaw (:mod:`xauv_mj.control.six_dof.roll_steering`): the
8 such inverted-only pairs track within 2.3 cm; the 8 that tie the pitch to the roll fly with
:mod:`xauv_mj.control.six_dof.tied_pitch` (within 3.1 cm).
"""

from __future__ import annotations

import collections
import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from xauv_mj.control.paper.trajectory import Entry, LevelEntry, Sinusoid, path_speed
from xauv_mj.control.policy import ControllerPolicy
from xauv_mj.control.six_dof.lateral import ROLL_INERTIA, ROLL_STIFFNESS, LateralGains, design_gains
from xauv_mj.control.six_dof.path_trims import PathTrims, path_angle
from xauv_mj.control.six_dof.roll_steering import RollSteering, steerable
from xauv_mj.control.six_dof.trim_references import TrimReferences
from xauv_mj.vehicle import inverted_frame
from xauv_mj.vehicle.params import VehicleParams
from xauv_mj.vehicle.trim import Trim, TrimSolver

_OMEGA_0 = math.sqrt(ROLL_STIFFNESS / ROLL_INERTIA)  # rad/s, 4.87
INVERTED_LATERAL_GAINS = LateralGains(
    k_phi=2.0 * ROLL_STIFFNESS,  # N m/rad: net stiffness k_phi - W z_g = W z_g
    k_p=2.0 * 0.7 * _OMEGA_0 * ROLL_INERTIA,  # N m s/rad
)
INVERTED_AXIS_WEIGHTS = (20.0, 1.0, 2.0)  # (w_K, w_M, w_N): roll first, it is unstable
# With two free fins the yaw moment comes through the roll loop (control/six_dof/roll_steering.py): the
# heading loop at 0.5 rad/s (lookahead 12 m) instead of 1, a decade below the roll loop's 4.9 rad/s
# and its right-half-plane zero. Measured (fins 1:+15 2:-15 deg, 100 s): 0.5 rad/s tracks within
# 1.4 cm; 1 rad/s falls back upright (docs/six_dof.md).
_STEERED_YAW = design_gains(omega_psi=0.5)
STEERED_LATERAL_GAINS = dataclasses.replace(
    INVERTED_LATERAL_GAINS, **{k: _STEERED_YAW[k] for k in ("lateral_lookahead", "k_psi", "k_r", "k_ipsi")}
)
ROLLED_OVER = math.pi / 2.0  # rad: a start rolled further than this flies inverted
# s: the controller enters the path from the start depth over this time (Entry), not in one
# step: measured on case 7 launched at its trim 3 m above the path, the paper's path from the
# start made the pitch law dive the vehicle beyond what three fins hold inverted (it fell back
# upright after 1.3 s); entered over 40 s it tracked to 2.4 mm.
ENTRY_DURATION = 40.0
REFERENCE_BLEND = 40.0  # s, the references move from the launch trim's to the level one's over this
# s, the level entry (LevelEntry, ``level_entry``): the path entered level from the start
# depth, for the sets whose trim has little margin on the sinusoid's 5.7 deg descent at t = 0.
# Measured (100 s, mean over 50-100 s): fin 1 at +5 deg (0.4 deg of launch margin, no inverted
# trim beyond about 6.5 deg of descent) holds with 60 s (5.1 mm; the entry descends at most 5.5
# deg), falls back after 21 s with 50 s (7.0 deg) and after 6 s on the smooth 40 s Entry (7.7 deg).
LEVEL_ENTRY_DURATION = 60.0


def entry_path(trajectory, z0: float, duration: float | None = ENTRY_DURATION, level: float | None = None):
    """The controller's path: ``trajectory`` entered from depth ``z0`` (m) level over ``level``
    (s, :class:`~xauv_mj.control.paper.trajectory.LevelEntry`) where given, else smoothly from the path's
    slope over ``duration`` (s, :class:`~xauv_mj.control.paper.trajectory.Entry`), else the path itself."""
    if level is not None:
        return LevelEntry(trajectory, z0=z0, duration=level)
    return trajectory if duration is None else Entry(trajectory, z0=z0, duration=duration)


def launch_path_angle(trajectory) -> float:
    """The descent angle (rad) of ``trajectory`` at t = 0, where the vehicle is launched."""
    return path_angle(trajectory, 0.0)


def inverted_launch(scenario, speed: float, solver: TrimSolver | None = None, trajectory: Any = None):
    """``scenario`` launched rolled over at the inverted trim of ``trajectory``'s descent angle at
    t = 0 (default the paper's :class:`~xauv_mj.control.paper.trajectory.Sinusoid`) at ``speed`` (m/s):
    the same start position, the trim's pitch and angle of attack (u = U cos alpha, w = U sin alpha);
    and the trim's roll (rad), the task's ``initial_roll``. ValueError naming the binding
    constraint where the branch has no trim.

    Why the path's angle and alpha: measured on case 5, launched at the level trim with w = 0 onto
    the sinusoid (5.7 deg descent at t = 0), the angle of attack builds up over the first second, the
    kinematic law pitches the nose down after it (theta -4.6 -> -13 deg), the destabilising inverted
    BG moment takes the rest and three fins at their limit cannot stop it: it fell back upright
    after 3.6 s. Launched at the trim of the path's angle, the same controller holds it (docs/six_dof.md)."""
    trajectory = Sinusoid(speed=speed) if trajectory is None else trajectory
    result = (TrimSolver() if solver is None else solver).solve(
        scenario.stuck_fin_map, speed, path_angle=launch_path_angle(trajectory), branch="inverted"
    )
    if not isinstance(result, Trim):
        raise ValueError(f"no inverted launch for {scenario.name!r}: {result.summary()}")
    x, z, *_ = scenario.initial_state
    u, w = speed * math.cos(result.alpha), speed * math.sin(result.alpha)
    return dataclasses.replace(scenario, initial_state=(x, z, result.pitch, u, w, 0.0)), result.roll


def virtual_observation(observation: Mapping[str, np.ndarray]) -> collections.OrderedDict:
    """The observation as seen from the virtual upright frame (positions and pitch unchanged)."""
    out = collections.OrderedDict(observation)
    roll, _, _ = inverted_frame.attitude(float(observation["roll"]), 0.0, 0.0)
    out["roll"] = np.array(roll)
    out["pitch_rate"] = -np.asarray(observation["pitch_rate"])
    out["yaw_rate"] = -np.asarray(observation["yaw_rate"])
    out["fin_angles"] = inverted_frame.fins(observation["fin_angles"])
    for key in ("velocity", "dvl_velocity"):
        if key in observation:  # (u, v, w) of a free task
            out[key] = inverted_frame.rotate(observation[key])
    return out


def inverted_references(
    stuck_fins: Mapping[int, float], speed: float, solver: TrimSolver | None = None, path_angle: float = 0.0
):
    """The virtual frame's references of the inverted trim of ``stuck_fins`` {fin: rad} at
    ``speed`` (m/s) on a path descending at ``path_angle`` (rad): its roll - pi, crab and mapped
    fins; where it has none, inverted and level."""
    result = (TrimSolver() if solver is None else solver).solve(
        stuck_fins, speed, path_angle=path_angle, branch="inverted"
    )
    if not isinstance(result, Trim):
        return TrimReferences(0.0, 0.0, False, result.summary())
    roll, _, heading = inverted_frame.attitude(result.roll, result.pitch, result.heading)
    fins = tuple(float(d) for d in inverted_frame.fins(result.fins))
    return TrimReferences(roll, heading, True, result.summary(), fins)


def virtual_policy(
    controller: str = "proposed", *, scenario: Any, trajectory: Any, params: VehicleParams, **kwargs
) -> ControllerPolicy:
    """The free task's ControllerPolicy in the virtual (upright) frame of the inverted flight, on
    the virtual vehicle (inverted_frame); its observations go through :func:`virtual_observation`.

    The launch state is known (the vehicle is launched rolled over at it): the ESOs start at its
    surge and heave, in the virtual frame, instead of at rest. ``kwargs``: ControllerPolicy's, with
    ``options`` a mapping of ControlOptions fields (those it names win over the launch's ESO start).
    """
    virtual = tuple(sorted(inverted_frame.stuck_fins(scenario.stuck_fin_map).items()))
    u0, w0 = scenario.initial_state[3], scenario.initial_state[4]
    options = kwargs.get("options") or {}
    if not isinstance(options, Mapping):  # a ControlOptions would hide which fields it sets
        raise ValueError(
            f"inverted flight takes options as a mapping of ControlOptions fields, got {options!r}"
        )
    kwargs["options"] = {"u_hat0": u0, "w_hat0": -w0, **options}
    return ControllerPolicy(
        controller,
        scenario=dataclasses.replace(scenario, stuck_fins=virtual),
        trajectory=trajectory,
        params=inverted_frame.params(params),
        free=True,
        **kwargs,
    )


class InvertedFlightPolicy:
    """A :class:`~xauv_mj.control.policy.ControllerPolicy` flown in the virtual upright frame.

    Parameters
    ----------
    controller, scenario, trajectory, params : as for ControllerPolicy (the real vehicle).
    entry_duration : the controller tracks ``trajectory`` entered from the start depth over this
        time (s, :class:`~xauv_mj.control.paper.trajectory.Entry`; None: the path from the start, or
        with ``level_entry``, the level entry).
    lateral_gains, axis_weights : the hold's gains and the allocator's weights
        (default :data:`INVERTED_LATERAL_GAINS`, :data:`INVERTED_AXIS_WEIGHTS`).
    trim_start : start where the vehicle is launched (:func:`inverted_launch`): the references
        (roll, crab, the allocator's centre) from the inverted trim of the path's angle at t = 0
        instead of the level one, and the hold's roll and yaw integrals at that trim's fin moments
        u^2 B delta_trim (rows K, N of :func:`~xauv_mj.control.paper.allocation.fin_moment_matrix`), so
        every error and demand starts at the launch state, known as for the ESOs. Measured
        (docs/six_dof.md): with zero integrals the roll demand starts 0.20 N m (of the fins' 0.86) short
        for fin 2 at -30 deg, the slow integral (T_phi = 5 s) loses the destabilised roll and it
        falls back upright after 2.8 s; with the level trim's roll reference (0.5 deg off the
        launch's) fin 2 at -15 deg and fin 3 at +15 deg fell back. True by default; False is the
        previous round's policy.
    roll_steering : with two stuck fins that tie the yaw to the roll (fins 1, 2 or 3, 4), steer
        the yaw through the roll reference (:mod:`xauv_mj.control.six_dof.roll_steering`), with the
        heading loop of :data:`STEERED_LATERAL_GAINS`; True by default (pairs flew upright before).
    path_schedule : the references and the allocator's centre from the trim at the reference's
        path angle (:class:`~xauv_mj.control.six_dof.path_trims.PathTrims`) instead of the launch-to-level
        blend; None (default): on where the roll steers or the entry is level.
    level_entry : enter the path level over this time (s, :func:`entry_path`, e.g.
        :data:`LEVEL_ENTRY_DURATION`) instead of over ``entry_duration``; None (default): not.
        Launch with :func:`inverted_launch` on the same path (level: the level trim).
    **kwargs : more ControllerPolicy keywords.
    """

    def __init__(
        self,
        controller: str = "proposed",
        *,
        scenario: Any,
        trajectory: Any = None,
        params: VehicleParams = VehicleParams(),
        lateral_gains: LateralGains = INVERTED_LATERAL_GAINS,
        axis_weights: Any = INVERTED_AXIS_WEIGHTS,
        entry_duration: float | None = ENTRY_DURATION,
        trim_start: bool = True,
        roll_steering: bool = True,
        path_schedule: bool | None = None,
        level_entry: float | None = None,
        **kwargs,
    ):
        stuck = dict(scenario.stuck_fin_map)
        trajectory = Sinusoid() if trajectory is None else trajectory
        # the controller's path; the task measures against its own
        trajectory = entry_path(trajectory, scenario.initial_state[1], entry_duration, level_entry)
        speed = path_speed(trajectory)
        self.level_references = inverted_references(stuck, speed)
        self.trim_references = self.level_references
        if trim_start:  # the launch trim's, blended to the level one (__call__)
            self.trim_references = inverted_references(stuck, speed, path_angle=launch_path_angle(trajectory))
        self._blend = trim_start and None not in (self.level_references.fins, self.trim_references.fins)
        self.steering = self.path_trims = None
        if roll_steering:
            axis_weights, lateral_gains = self._steer_with_roll(stuck, speed, axis_weights, lateral_gains)
        if path_schedule is None:
            path_schedule = self.steering is not None or level_entry is not None
        if path_schedule and self.level_references.fins is not None:
            self.path_trims = PathTrims(lambda g: inverted_references(stuck, speed, path_angle=g), trajectory)
        self.inner = virtual_policy(
            controller,
            scenario=scenario,
            trajectory=trajectory,
            params=params,
            lateral_hold=True,
            lateral_gains=lateral_gains,
            axis_weights=axis_weights,
            trim_schedule=self.trim_references,
            **kwargs,
        )
        self.name = self.inner.name
        if trim_start and self.trim_references.fins is not None:
            K, _, N = speed**2 * (self.inner.allocator.B @ np.array(self.trim_references.fins))
            self.inner.lateral_hold.set_initial_demands(K, N)

    def _steer_with_roll(self, stuck, speed: float, axis_weights, lateral_gains):
        """The roll steering where two stuck fins tie the yaw to the roll and a trim exists, and
        the weights and gains it flies with (w_N 0, STEERED_LATERAL_GAINS) where the defaults are
        asked for; else none, and the weights and gains as given."""
        if self.level_references.fins is None or not steerable(stuck):
            return axis_weights, lateral_gains
        self.steering = RollSteering(inverted_frame.stuck_fins(stuck), speed)
        if axis_weights is INVERTED_AXIS_WEIGHTS:
            axis_weights = self.steering.weights(INVERTED_AXIS_WEIGHTS)
        if lateral_gains is INVERTED_LATERAL_GAINS:
            lateral_gains = STEERED_LATERAL_GAINS
        return axis_weights, lateral_gains

    @classmethod
    def for_environment(cls, env, controller: str = "proposed", **kwargs) -> InvertedFlightPolicy:
        """The policy matched to ``env``'s scenario and trajectory (a free task)."""
        if not getattr(env.task, "free", False):
            raise ValueError("inverted flight needs a free (6-DOF) task")
        trajectory = kwargs.pop("trajectory", env.task.trajectory)
        return cls(controller, scenario=env.task.scenario, trajectory=trajectory, **kwargs)

    def __call__(self, timestep) -> np.ndarray:
        """The real action ``[thrust, fin1..fin4]`` of the virtual policy's action."""
        if self._blend or self.path_trims is not None:
            self._set_references(float(timestep.observation["time"]), timestep.first())
        action = self.inner(timestep._replace(observation=virtual_observation(timestep.observation)))
        return np.concatenate([action[:1], inverted_frame.fins(action[1:])])

    def _set_references(self, t: float, first: bool) -> None:
        """The hold's references and the allocator's centre at time t (s).

        Blended (``trim_start``): the launch trim's at 0, moving linearly to the level trim's over
        :data:`REFERENCE_BLEND` (the sinusoid's mean path is level; measured: held at the launch
        trim's, case 7's mean error is 4.1 mm, not 2.2). Scheduled (``path_schedule``): the trim
        at the reference's path angle (:class:`~xauv_mj.control.six_dof.path_trims.PathTrims`); with two
        free fins the roll reference adds the
        :class:`~xauv_mj.control.six_dof.roll_steering.RollSteering` offset for the last step's yaw demand
        N_d (none at the first step)."""
        hold, allocator = self.inner.lateral_hold, self.inner.allocator
        if self.path_trims is None:
            w = min(max(t / REFERENCE_BLEND, 0.0), 1.0)
            a, b = self.trim_references, self.level_references
            hold.set_references(a.roll + w * (b.roll - a.roll), a.heading + w * (b.heading - a.heading))
            allocator.trim_fins = (1.0 - w) * np.array(a.fins) + w * np.array(b.fins)
            return
        refs = self.path_trims.at(t)
        allocator.trim_fins = np.array(refs.fins)
        offset = 0.0
        if self.steering is not None:
            if first:
                self.steering.reset(t)
            else:
                self.steering.offset_for(t, hold.N_d, allocator.trim_fins)
            offset = self.steering.offset
        hold.set_references(refs.roll + offset, refs.heading)

    def diagnostics(self) -> dict:
        """The inner policy's signals (virtual frame), and the roll steering's offset (rad)."""
        d = self.inner.diagnostics()
        if self.steering is not None:
            d["roll_offset"] = self.steering.offset
        return d
