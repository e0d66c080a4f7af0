"""The X-rudder AUV on MuJoCo: model building and a dm_control Physics with hydrodynamics per step.

``load_physics("planar" | "free")`` builds one of two mechanical variants from the single vehicle
description models/xauv.xml (included by models/scene.xml):

* ``planar``: the free joint replaced by slide x, slide depth (axis down) and hinge pitch (axis
  starboard) at the CB: the paper's 3 DOF with qpos = (x, depth, theta) in the paper's signs;
* ``free``: the file's 6-DOF free joint.

The XML's numbers are the simulated ones, except the values that come from
:mod:`xauv_mj.vehicle.params` (models/README.md): the hull's mass properties (Table 1's m, CG and
I with the XML's fins), gravity W / m and the thrust and fin limits. :class:`AUVPhysics` runs
single physics steps and applies the loads of :mod:`xauv_mj.vehicle.hydro_kernels` in every one of
them, including exact added mass; the stepping scheme is in docs/stepping.md. Read-outs are in the
paper's frames (x forward, y starboard, z down; pitch positive nose-up).
"""

from __future__ import annotations

import importlib.resources
import math
import pathlib
from collections.abc import Mapping, Sequence

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco.wrapper import core as dm_core
from dm_control.rl import control

from xauv_mj.errors import (
    ACTION_NAMES,
    DivergenceError,
    check_action,
    check_fin_effectiveness,
    check_finite,
    check_stuck_fins,
)
from xauv_mj.vehicle import frames
from xauv_mj.vehicle.currents import CurrentField, check_current, check_planar_current
from xauv_mj.vehicle.disturbances import Disturbance, no_disturbance
from xauv_mj.vehicle.fin_stall import FinStall, check_stall
from xauv_mj.vehicle.hydro_kernels import FreeKernel, LeapfrogKernel, PlanarKernel
from xauv_mj.vehicle.params import FinGeometry, LateralParams, VehicleParams
from xauv_mj.vehicle.uncertainty import Perturbation

VARIANTS = ("planar", "free")
ACTUATOR_NAMES = ACTION_NAMES  # the actuators of the MJCF carry the action names
FIN_NAMES = ACTUATOR_NAMES[1:]  # a fin's joint, actuator, site and jointpos sensor share its name
KEYFRAME = "rest"  # at rest, level, 10 m deep; one per variant
_PLANAR_JOINTS = (
    ("x", mujoco.mjtJoint.mjJNT_SLIDE, (1.0, 0.0, 0.0)),
    ("depth", mujoco.mjtJoint.mjJNT_SLIDE, frames.DEPTH_AXIS_MJ),
    ("pitch", mujoco.mjtJoint.mjJNT_HINGE, frames.PITCH_AXIS_MJ),
)


def model_dir() -> pathlib.Path:
    """Directory of the installed MJCF files (models/ in a checkout, xauv_mj/models when installed)."""
    return pathlib.Path(str(importlib.resources.files("xauv_mj.models")))


def scene_path() -> pathlib.Path:
    """Path of models/scene.xml: the vehicle in its visual surroundings."""
    return model_dir() / "scene.xml"


def vehicle_path() -> pathlib.Path:
    """Path of models/xauv.xml: the vehicle alone, everything its dynamics need."""
    return model_dir() / "xauv.xml"


def _check_variant(variant: str) -> str:
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; expected one of {VARIANTS}")
    return variant


def _fin_bodies(spec: mujoco.MjSpec) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """Each fin's (mass, centre of mass, inertia about it) in hull axes, as the XML gives them."""
    out = []
    for name in FIN_NAMES:
        body = spec.body(name)
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, np.asarray(body.quat, dtype=float))
        R = R.reshape(3, 3)
        com = np.asarray(body.pos) + R @ np.asarray(body.ipos)
        out.append((float(body.mass), com, R @ np.diag(body.inertia) @ R.T))
    return out


def hull_mass_properties(
    spec: mujoco.MjSpec, params: VehicleParams, lateral: LateralParams
) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass (kg), centre of mass (MuJoCo hull axes, m) and inertia about it (3x3) of the hull
    without fins, such that hull plus the spec's four fins has Table 1's m, CG and I about the CB."""
    fins = _fin_bodies(spec)
    hull_mass = params.m - sum(mass for mass, _, _ in fins)
    if hull_mass <= 0:
        raise ValueError(f"the fins' mass leaves no hull mass from m = {params.m!r} kg")
    r_g = np.array(frames.flip((params.x_g, 0.0, params.z_g)))
    first = params.m * r_g
    I_cb = np.diag([lateral.I_xx, params.I_yy, lateral.I_zz])
    for mass, r, I_fin in fins:
        first = first - mass * r
        I_cb = I_cb - (I_fin + mass * (r @ r * np.eye(3) - np.outer(r, r)))
    c = first / hull_mass
    I_com = I_cb - hull_mass * (c @ c * np.eye(3) - np.outer(c, c))
    if np.min(np.linalg.eigvalsh(I_com)) <= 0:
        raise ValueError("the fins' inertia exceeds the vehicle's: no physical hull inertia remains")
    return hull_mass, c, I_com


def _make_planar(spec: mujoco.MjSpec) -> None:
    """Replace the free joint by the planar joints and the free keyframe by the planar one."""
    hull = spec.body("hull")
    for joint in list(hull.joints):
        spec.delete(joint)
    for name, jtype, axis in _PLANAR_JOINTS:
        hull.add_joint(name=name, type=jtype, axis=list(axis), pos=[0.0, 0.0, 0.0])
    free_key = spec.key(KEYFRAME)
    qpos = np.asarray(free_key.qpos)
    spec.delete(free_key)
    # (x, depth, pitch) of the free key's level pose, then its fin angles.
    spec.add_key(name=KEYFRAME, qpos=[qpos[0], -qpos[2], 0.0, *qpos[7:]])


def build_spec(
    variant: str = "planar",
    *,
    params: VehicleParams = VehicleParams(),
    lateral: LateralParams = LateralParams(),
    timestep: float | None = None,
    scenery: bool = True,
) -> mujoco.MjSpec:
    """The MjSpec of models/scene.xml in ``variant`` with the values of params.py applied.

    ``timestep`` (s) overrides the XML's physics step. ``scenery=False`` builds models/xauv.xml
    alone: the same dynamics without the scene's visual-only geoms, for runs that never render.
    Those 74 world geoms cost MuJoCo's kinematics in every physics step and their parse and
    compile in every episode (benchmarks/bench_physics.py; docs/benchmarks.md).
    """
    _check_variant(variant)
    spec = mujoco.MjSpec.from_file(str(scene_path() if scenery else vehicle_path()))
    if variant == "planar":
        _make_planar(spec)
    hull = spec.body("hull")
    hull_mass, c, I_com = hull_mass_properties(spec, params, lateral)
    hull.explicitinertial = True
    hull.mass = hull_mass
    hull.ipos = c.tolist()
    hull.fullinertia = [I_com[0, 0], I_com[1, 1], I_com[2, 2], I_com[0, 1], I_com[0, 2], I_com[1, 2]]
    fin_range = [-params.fin_max, params.fin_max]
    for name in FIN_NAMES:
        joint = spec.joint(name)
        joint.range = fin_range
        joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        spec.actuator(name).ctrlrange = fin_range
    spec.actuator("thrust").ctrlrange = [-params.thrust_max, params.thrust_max]
    spec.option.gravity = [0.0, 0.0, -params.W / params.m]  # MuJoCo's weight is Table 1's W
    if timestep is not None:
        if not (timestep > 0 and math.isfinite(timestep)):
            raise ValueError(f"timestep must be positive and finite, got {timestep!r}")
        spec.option.timestep = float(timestep)
    return spec


def load_physics(
    variant: str = "planar",
    *,
    params: VehicleParams = VehicleParams(),
    lateral: LateralParams = LateralParams(),
    fins: FinGeometry = FinGeometry(),
    timestep: float | None = None,
    disturbance: Disturbance = no_disturbance,
    stuck_fins: Mapping[int, float] | None = None,
    ideal_fins: bool = False,
    paper_coupling: bool = False,
    current: CurrentField | None = None,
    stall: FinStall | None = None,
    scenery: bool = True,
) -> AUVPhysics:
    """Build the vehicle in ``variant`` ("planar" or "free") as an :class:`AUVPhysics`.

    Parameters
    ----------
    fins : the fin force model's geometry (the fins' bodies are the XML's).
    timestep : physics step, s; default the XML's 0.005 s.
    disturbance : d(t, u, w, q) -> (d_u, d_w, d_q) accelerations of Section 4.3.
    stuck_fins : {fin number 1..4: angle rad}; a stuck fin is held at its angle whatever the command.
    ideal_fins : fins follow their (clipped) commands at once instead of through the servos.
    paper_coupling : cancel the rigid-body couplings m z_g qdot (surge) and m z_g udot (pitch)
        that eq. (2) omits (erratum 9), so the planar model is eq. (2) exactly. Default False:
        MuJoCo's physical rigid body.
    current : a steady water current (:mod:`xauv_mj.vehicle.currents`); None: still water.
    stall : fin stall and drag (:mod:`xauv_mj.vehicle.fin_stall`); None: eq. (4)'s linear lift.
    scenery : the scene's visual surroundings (:func:`build_spec`); False for runs that never render.
    """
    _check_variant(variant)
    stuck = check_stuck_fins(stuck_fins, params.fin_max)
    model = build_spec(variant, params=params, lateral=lateral, timestep=timestep, scenery=scenery).compile()
    physics = AUVPhysics.from_model(dm_core.MjModel(model))
    physics.configure(
        variant,
        params=params,
        lateral=lateral,
        fins=fins,
        disturbance=disturbance,
        stuck_fins=stuck,
        ideal_fins=ideal_fins,
        paper_coupling=paper_coupling,
    )
    physics.set_current(current)
    physics.set_stall(stall)
    return physics


class AUVPhysics(dm_mujoco.Physics):
    """dm_control Physics of the AUV whose step() applies eq. (2)'s loads in every physics step."""

    _kernel = None  # set by configure(); dm_control's constructor runs forward() before it

    def configure(
        self,
        variant: str,
        *,
        params: VehicleParams,
        lateral: LateralParams,
        fins: FinGeometry,
        disturbance: Disturbance,
        stuck_fins: Mapping[int, float],
        ideal_fins: bool,
        paper_coupling: bool,
    ) -> None:
        """Attach the hydrodynamics of ``variant`` to this physics (load_physics and copy call it)."""
        self.variant = _check_variant(variant)
        self.params = params
        self.ideal_fins = bool(ideal_fins)
        self._settings = dict(
            params=params, lateral=lateral, fins=fins, ideal_fins=ideal_fins, paper_coupling=paper_coupling
        )
        if getattr(self, "_nominal", None) is None:  # what set_perturbation perturbs
            named = self.named.model
            self._nominal = dict(
                params=params,
                lateral=lateral,
                body_mass=self.model.body_mass.copy(),
                body_inertia=self.model.body_inertia.copy(),
                hull_ipos=named.body_ipos["hull"].copy(),
            )
        model, data = self.model.ptr, self.data.ptr
        if variant == "planar":
            self._kernel = PlanarKernel(model, params, fins, disturbance, paper_coupling)
        else:
            self._kernel = FreeKernel(model, params, lateral, fins, disturbance, paper_coupling)
        self._kernel.bind(model, data)
        self._fin_qposadr = [int(model.joint(name).qposadr[0]) for name in FIN_NAMES]
        self._fin_dofadr = [int(model.joint(name).dofadr[0]) for name in FIN_NAMES]
        self._bind_read_outs()
        self._leapfrog = LeapfrogKernel(model, data, self._kernel, self._hold_fins)
        self._a0 = np.zeros(model.nv)  # reference_step: acceleration of a call's first step
        self._a_prev = np.zeros(model.nv)  # reference_step: acceleration of the step before the last
        self._stuck: dict[int, float] = {}
        self.set_stuck_fins(stuck_fins)

    def _bind_read_outs(self) -> None:
        """Named views into data for the read-outs, resolved once.

        A named look-up (physics.named.data.qpos["pitch"]) costs twenty times its cached view,
        and the task reads five of them per control step: worth more than 5 % of the planar
        closed-loop step (benchmarks/bench_tasks.py; docs/benchmarks.md).
        """
        named = self.named.data
        self._hull_xpos = named.xpos["hull"]
        self._hull_xmat = named.xmat["hull"].reshape(3, 3)
        joints = ("x", "depth", "pitch") if self.variant == "planar" else ("root",)
        self._qpos = {name: named.qpos[name] for name in joints}
        self._qvel = {name: named.qvel[name] for name in joints}
        first = self._fin_qposadr[0]
        if self._fin_qposadr != list(range(first, first + 4)):
            raise ValueError(f"the fin joints must follow each other in qpos, got {self._fin_qposadr}")
        self._fin_qpos = self.data.qpos[first : first + 4]

    def copy(self, share_model: bool = False) -> AUVPhysics:
        """A copy with the same hydrodynamics (dm_control's copy drops subclass state)."""
        new = super().copy(share_model=share_model)
        new._nominal = self._nominal
        disturbance = self._kernel.disturbance or no_disturbance
        new.configure(self.variant, disturbance=disturbance, stuck_fins=self._stuck, **self._settings)
        new.set_current(self._kernel.current)
        new.set_stall(self._kernel.stall)
        new.set_fin_effectiveness(self.fin_effectiveness())
        return new

    def set_stall(self, stall: FinStall | None) -> None:
        """Stall the fins per ``stall`` (a FinStall, a model name or True; None: linear lift)."""
        self._kernel.set_stall(check_stall(stall))

    def set_fin_effectiveness(self, effectiveness: Mapping[int, float] | None) -> None:
        """Scale the lift of fins {number 1..4: factor in [0, 1]} (a damaged fin); None: all whole."""
        self._kernel.set_fin_effectiveness(check_fin_effectiveness(effectiveness))

    def fin_effectiveness(self) -> dict[int, float]:
        """The fins whose lift is scaled {number: factor} ({} when every fin is whole)."""
        scale = self._kernel.fin_effectiveness or (1.0,) * 4
        return {i + 1: e for i, e in enumerate(scale) if e != 1.0}

    def set_current(self, current: CurrentField | None) -> None:
        """Flow the water at ``current`` (a CurrentField or a uniform (vx, vy, vz) m/s, paper inertial
        frame) from the next step on; None: still water. The planar variant refuses a sideways one."""
        current = check_current(current)
        if self.variant == "planar":
            check_planar_current(current)
        self._kernel.set_current(current)

    def current(self) -> CurrentField | None:
        """The water current the hydrodynamics see (None: still water)."""
        return self._kernel.current

    def set_perturbation(self, perturbation: Perturbation | None) -> None:
        """Simulate the nominal vehicle perturbed by ``perturbation`` (None: the nominal one).

        Coefficients, added mass, fin lift and buoyancy go to the kernels; the mass factor scales
        every body's mass and inertia and the CG shift moves the hull's centre of mass, in the
        MuJoCo model's fields (the MJCF stays the source of the nominal values).
        """
        nominal = self._nominal
        p, lat, factor, shift = nominal["params"], nominal["lateral"], 1.0, (0.0, 0.0)
        if perturbation is not None:
            p, lat = perturbation.vehicle(p), perturbation.lateral(lat)
            factor, shift = perturbation.mass_factor, perturbation.cg_shift
        mass = nominal["body_mass"]
        hull = self.model.ptr.body("hull").id
        self.model.body_mass[:] = mass * factor
        self.model.body_inertia[:] = nominal["body_inertia"] * factor
        # Move the hull's CoM so that the vehicle's (hull and fins) moves by the shift.
        total = mass[hull] + sum(mass[self.model.ptr.body(f"fin{i + 1}").id] for i in range(4))
        arm = np.array(frames.flip((shift[0], 0.0, shift[1]))) * (total / mass[hull])
        self.named.model.body_ipos["hull"] = nominal["hull_ipos"] + arm
        mujoco.mj_setConst(self.model.ptr, mujoco.MjData(self.model.ptr))
        current, disturbance = self._kernel.current, self._kernel.disturbance or no_disturbance
        settings = dict(self._settings, params=p, lateral=lat)
        stall, effectiveness = self._kernel.stall, self.fin_effectiveness()
        self.configure(self.variant, disturbance=disturbance, stuck_fins=self._stuck, **settings)
        self.set_current(current)
        self.set_stall(stall)
        self.set_fin_effectiveness(effectiveness)

    # Configuration.
    def set_disturbance(self, disturbance: Disturbance | None) -> None:
        """Apply ``disturbance(t, u, w, q) -> (d_u, d_w, d_q)`` from the next step on (None: off)."""
        self._kernel.set_disturbance(disturbance)

    def disturbance_now(self) -> tuple[float, float, float]:
        """The (d_u, d_w, d_q) accelerations applied in the last physics step."""
        return self._kernel.last_disturbance

    def set_stuck_fins(self, stuck_fins: Mapping[int, float] | None) -> None:
        """Hold fins {number 1..4: angle rad} at their angles whatever the command ({} or None: none)."""
        self._stuck = check_stuck_fins(stuck_fins, self.params.fin_max)
        locked = [self.ideal_fins or (i + 1) in self._stuck for i in range(4)]
        self._kernel.set_locked(locked)
        if any(locked) and self._hold_fins():
            self.forward()

    def stuck_fins(self) -> dict[int, float]:
        """The stuck fins {number: angle rad}."""
        return dict(self._stuck)

    # Control.
    def set_control(self, action: Sequence[float]) -> None:
        """Set the actuators from ``action`` = [thrust (N), fin1..fin4 (rad)], dm_control's signature.

        MuJoCo clips to the ctrlrange (Table 1's limits: thrust +-6.48 N, fins +-30 deg).
        """
        self.data.ctrl[:] = check_action(action)

    def _hold_fins(self) -> bool:
        """Put locked fins at their angles (stuck, or the clipped command) with zero rate; True if
        anything changed."""
        # Element by element on Python floats: this runs in every physics step with a locked fin,
        # where np.clip of the four commands is worth more than 5 % of case 5's closed-loop step
        # on both MuJoCo plants (benchmarks/bench_physics.py --stuck; docs/benchmarks.md).
        qpos, qvel, ctrl = self.data.qpos, self.data.qvel, self.data.ctrl
        fin_max = self.params.fin_max
        changed = False
        for i in self._kernel.locked_fins:
            target = self._stuck.get(i + 1)
            if target is None:  # an ideal fin: at its command, clipped as MuJoCo clips the ctrlrange
                target = min(max(float(ctrl[1 + i]), -fin_max), fin_max)
            adr, dof = self._fin_qposadr[i], self._fin_dofadr[i]
            if qpos[adr] != target or qvel[dof] != 0.0:
                qpos[adr] = target
                qvel[dof] = 0.0
                changed = True
        return changed

    # Stepping.
    def step(self, nstep: int = 1) -> None:
        """Advance ``nstep`` physics steps, applying the hydrodynamics in each (docs/stepping.md).

        MuJoCo's semi-implicit Euler read as leapfrog: inside the call ``data.qvel`` holds
        v(t + h/2), and every velocity-dependent force is evaluated at the synchronous
        v(t) = qvel + (h/2) qacc_prev. Each call starts and ends with the synchronous v(t) in
        ``data.qvel``, so states, copies and dm_control's conventions keep their usual meaning.
        With one step per call the scheme is first order; use nstep >= 2 (the control step gives 4).

        A new MuJoCo warning raises DivergenceError (inside dm_control's suppress_physics_errors
        it is logged instead): MuJoCo's own checks of the final positions and velocities (as
        mj_step1 runs them) flag a state that is not finite or beyond 1e10, and the kernels raise
        on accelerations beyond 1e8.
        """
        try:
            with self.check_invalid_state():
                self._leapfrog.run(nstep)
        except FloatingPointError as e:
            raise DivergenceError(f"simulation diverged at t = {self.data.time:.3f} s: {e}") from e
        except DivergenceError:
            raise
        except control.PhysicsError as e:
            raise DivergenceError(f"at t = {self.data.time:.3f} s: {e}") from e

    def reference_step(self, nstep: int) -> None:
        """The readable form of :meth:`step`'s scheme, without its checks: a first half kick, full
        steps and an end half kick. step() runs hydro_kernels.LeapfrogKernel, its unrolled form;
        tests/vehicle/test_hydro_kernels.py holds the two bit-equal."""
        model, data = self.model.ptr, self.data.ptr
        qvel, qacc = data.qvel, data.qacc
        h = model.opt.timestep
        if self._kernel.locked_fins and self._hold_fins():
            mujoco.mj_fwdPosition(model, data)
        # Velocity quantities afresh: dm_control's reset and after_reset run mj_forward with
        # actuation disabled, which leaves actuator_velocity (servo damping) at 0.
        mujoco.mj_fwdVelocity(model, data)
        if nstep > 0:
            self._first_step(model, data, h, keep_a0=nstep > 1)
        for k in range(1, nstep):
            self._full_step(model, data, h, first=k == 1, last=k == nstep - 1)
        # End half kick with a(t - h/4), extrapolated from the last two accelerations.
        if nstep > 1:
            mujoco.mju_addToScl(qvel, qacc, 1.75 * 0.5 * h)
            mujoco.mju_addToScl(qvel, self._a_prev, -0.75 * 0.5 * h)
        else:
            mujoco.mju_addToScl(qvel, qacc, 0.5 * h)
        if self._kernel.locked_fins:
            self._hold_fins()
        mujoco.mj_fwdVelocity(model, data)
        mujoco.mj_sensorPos(model, data)
        mujoco.mj_sensorVel(model, data)
        mujoco.mj_checkPos(model, data)
        mujoco.mj_checkVel(model, data)

    def _first_step(self, model: mujoco.MjModel, data: mujoco.MjData, h: float, keep_a0: bool) -> None:
        """One Euler step from the synchronous v(t), then back to leapfrog's half kick."""
        mujoco.mj_fwdActuation(model, data)
        self._kernel.apply()
        mujoco.mj_step2(model, data)
        # Euler took the full kick v + h a; leapfrog's first kick is h/2, with the controls just
        # set (a control jump splits the kick at the right instant).
        mujoco.mju_addToScl(data.qvel, data.qacc, -0.5 * h)
        mujoco.mj_integratePos(model, data.qpos, data.qacc, -h * 0.5 * h)
        if keep_a0:
            self._a0[:] = data.qacc
        if self._kernel.locked_fins:
            self._hold_fins()
        mujoco.mj_fwdPosition(model, data)

    def _full_step(
        self, model: mujoco.MjModel, data: mujoco.MjData, h: float, first: bool, last: bool
    ) -> None:
        """One leapfrog step: forces at the synchronous v(t), kick and drift from v(t - h/2)."""
        qvel, qacc = data.qvel, data.qacc
        v_half = qvel.copy()  # v(t - h/2), restored exactly below
        mujoco.mju_addToScl(qvel, qacc, 0.5 * h)  # synchronous v(t)
        mujoco.mj_fwdVelocity(model, data)
        mujoco.mj_fwdActuation(model, data)
        self._kernel.apply()
        qvel[:] = v_half
        if last:
            self._a_prev[:] = qacc
        mujoco.mj_step2(model, data)
        if first:
            # The first half kick used a(t0); it should have used a(t0 + h/4).
            mujoco.mju_addToScl(qvel, qacc, 0.25 * 0.5 * h)
            mujoco.mju_addToScl(qvel, self._a0, -0.25 * 0.5 * h)
        if self._kernel.locked_fins:
            self._hold_fins()
        mujoco.mj_fwdPosition(model, data)

    def forward(self) -> None:
        """mj_forward with locked fins put at their angles first."""
        if self._kernel is not None and self._kernel.locked_fins:
            self._hold_fins()
        super().forward()

    # Read-outs, paper frame.
    def inertial_position(self) -> np.ndarray:
        """Inertial position (x, y, depth) of the CB, m: x forward, y starboard, depth positive down."""
        return frames.world_to_paper_position(self._hull_xpos)

    def depth(self) -> float:
        """Depth of the CB, m, positive down."""
        return float(self.inertial_position()[2])

    def attitude(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw), rad; pitch positive nose-up (z-y-x Euler angles in the paper frame)."""
        if self.variant == "planar":
            return 0.0, self.pitch(), 0.0
        return frames.attitude_from_xmat(self._hull_rotation())

    def pitch(self) -> float:
        """Pitch angle theta, rad, positive nose-up."""
        if self.variant == "planar":
            return self._qpos["pitch"].item()
        return self.attitude()[1]

    def _hull_rotation(self) -> np.ndarray:
        """The hull's rotation matrix (9 entries) from the free joint's quaternion.

        Not data.xmat: MuJoCo normalizes the quaternion first, which moves the last bits, and the
        SMC statistics of the regression test (tests/experiments/test_regression.py) depend on them.
        """
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, self._qpos["root"][3:])
        return R

    def body_velocity(self) -> np.ndarray:
        """(u, v, w, p, q, r) in the paper body frame (m/s, rad/s); v, p, r are 0 in planar."""
        qvel = self._qvel
        if self.variant == "planar":
            u, w = frames.planar_velocity_to_body(self.pitch(), qvel["x"].item(), qvel["depth"].item())
            return np.array([u, 0.0, w, 0.0, qvel["pitch"].item(), 0.0])
        root = qvel["root"]  # free joint: world linear velocity, then body angular velocity
        return frames.flip6(np.concatenate([self._hull_xmat.T @ root[:3], root[3:]]))

    def pitch_rate(self) -> float:
        """Body pitch rate q, rad/s (paper frame)."""
        if self.variant == "planar":
            return self._qvel["pitch"].item()
        return -self._qvel["root"][4].item()

    def fin_angles(self) -> np.ndarray:
        """Measured hinge angles delta_1..delta_4, rad, in Table 1's sign convention (a copy)."""
        return self._fin_qpos.copy()

    def planar_state(self) -> np.ndarray:
        """[x, z, theta, u, w, q] as xauv_mj.vehicle.paper_model.STATE_NAMES (paper frame)."""
        x, _, z = self.inertial_position()
        u, _, w, _, q, _ = self.body_velocity()
        return np.array([x, z, self.pitch(), u, w, q])

    def set_planar_state(self, state: Sequence[float], roll: float = 0.0) -> None:
        """Set [x, z, theta, u, w, q] (paper frame); in free the 6-DOF state with y = yaw = 0, the
        given ``roll`` (rad; 0 unless free) and v = p = r = 0, u, w and q in the rolled body
        frame. Recomputes the derived quantities (mj_forward)."""
        s = np.asarray(state, dtype=float)
        if s.shape != (6,):
            raise ValueError(f"planar state must be [x, z, theta, u, w, q], got shape {s.shape}: {state!r}")
        check_finite("planar state", s)
        check_finite("roll (rad)", roll)
        if roll != 0.0 and self.variant != "free":
            raise ValueError(f"a roll of {roll!r} rad needs the free variant, got {self.variant!r}")
        x, z, theta, u, w, q = s.tolist()
        qpos, qvel = self._qpos, self._qvel
        if self.variant == "planar":
            qpos["x"][:], qpos["depth"][:], qpos["pitch"][:] = x, z, theta
            (qvel["x"][:], qvel["depth"][:]) = frames.planar_body_to_velocity(theta, u, w)
            qvel["pitch"][:] = q
        else:
            quat = frames.quat_from_paper_euler(roll, theta, 0.0)
            qpos["root"][:] = np.concatenate([frames.paper_to_world_position((x, 0.0, z)), quat])
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, quat)
            v_world = R.reshape(3, 3) @ np.array(frames.flip((u, 0.0, w)))
            qvel["root"][:] = np.concatenate([v_world, frames.flip((0.0, q, 0.0))])
        self.forward()
