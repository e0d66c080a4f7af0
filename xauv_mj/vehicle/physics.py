"""The X-rudder AUV on MuJoCo: model building and a dm_control Physics with hydrodynamics per step.

``load_physics("planar" | "free")`` builds one of two mechanical configurations from the single
vehicle description models/xauv.xml (included by models/scene.xml):

* ``planar``: the free joint replaced by slide x, slide depth (axis down) and hinge pitch (axis
  starboard) at the CB: the paper's 3 DOF with qpos = (x, depth, theta) in the paper's signs;
* ``free``: the file's 6-DOF free joint.

Mass properties, fin placement, servo gains, gravity (W / m) and the timestep are set from
:mod:`xauv_mj.vehicle.params`. :class:`AUVPhysics` runs single physics steps and applies the loads of
:mod:`xauv_mj.vehicle.hydrodynamics` in every one of them, including exact added mass. Read-outs are in the
paper's frames (x forward, y starboard, z down; pitch positive nose-up).

Default physics timestep: 0.005 s, 4 steps per 0.02 s control step. Stepping reads MuJoCo's
semi-implicit Euler as leapfrog (see :meth:`AUVPhysics.step`), second-order accurate: against the
RK4 solution of the paper ODE the planar model stays within 0.15 mm and 0.001 deg over 60 s at
0.005 s (tests/test_equivalence.py), far inside the 1 cm / 0.2 deg requirement; the fin servos
(60 rad/s) are resolved with omega h = 0.3; and a 150 s closed-loop episode is 30 000 steps of
about 7 us, 0.2 s of physics. The servo fins need a step of 0.0075 s or less (at 0.008 s they no
longer settle, at 0.01 s they diverge); with ideal fins 0.01 s still gives 0.9 mm / 0.005 deg.
"""

from __future__ import annotations

import importlib.resources
import logging
import math
import pathlib
from collections.abc import Mapping, Sequence

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco.wrapper import core as dm_core

from xauv_mj.errors import DivergenceError, check_finite
from xauv_mj.vehicle import frames
from xauv_mj.vehicle.disturbances import Disturbance, no_disturbance
from xauv_mj.vehicle.hydrodynamics import FreeHydrodynamics, PlanarHydrodynamics
from xauv_mj.vehicle.params import ActuatorParams, FinGeometry, LateralParams, VehicleParams

CONFIGS = ("planar", "free")
DEFAULT_TIMESTEP = 0.005  # (Seconds) see the module docstring
ACTUATOR_NAMES = ("thrust", "fin1", "fin2", "fin3", "fin4")
FIN_THICKNESS_RATIO = 0.12  # NACA 0012: thickness / chord


def model_dir() -> pathlib.Path:
    """Directory of the installed MJCF files (models/ in a checkout, xauv_mj/models when installed)."""
    return pathlib.Path(str(importlib.resources.files("xauv_mj.models")))


def scene_path() -> pathlib.Path:
    """Path of models/scene.xml."""
    return model_dir() / "scene.xml"


def _check_config(config: str) -> str:
    if config not in CONFIGS:
        raise ValueError(f"unknown configuration {config!r}; expected one of {CONFIGS}")
    return config


def _check_stuck(stuck_fins: Mapping[int, float] | None, fin_max: float) -> dict[int, float]:
    if stuck_fins is None:
        return {}
    try:
        items = dict(stuck_fins).items()
    except (TypeError, ValueError):
        raise ValueError(
            f"stuck_fins must map fin number 1..4 to an angle in rad, got {stuck_fins!r}"
        ) from None
    out: dict[int, float] = {}
    for k, a in items:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= int(k) <= 4:
            raise ValueError(f"stuck fin number must be 1..4, got {k!r}")
        a = float(a)
        if not math.isfinite(a):
            raise ValueError(f"stuck angle of fin {k} must be finite, got {a!r}")
        if abs(a) > fin_max + 1e-12:
            raise ValueError(f"stuck angle of fin {k} is {a!r} rad, beyond the fin limit {fin_max!r} rad")
        out[int(k)] = a
    return out


def fin_inertia(fins: FinGeometry, actuators: ActuatorParams) -> tuple[np.ndarray, np.ndarray]:
    """A fin's centre of mass and principal inertia (kg m^2) in its body frame (x chord, y span).

    A thin NACA 0012 plate of the fin's chord and span; its centre of mass is on the hinge axis
    at the area centroid r_cp, so hull translation does not torque the hinge.
    """
    m = actuators.fin_mass
    c = fins.chord
    s = fins.r_tip - fins.r_root
    t = FIN_THICKNESS_RATIO * c
    com = np.array([0.0, fins.r_cp - fins.r_root, 0.0])
    inertia = m / 12.0 * np.array([s * s + t * t, c * c + t * t, c * c + s * s])
    return com, inertia


def _fin_frame(fins: FinGeometry, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fin i's body position, quaternion and rotation matrix in MuJoCo hull axes."""
    phi = fins.phi[i]
    pos = np.array(frames.flip(fins.x_hinge * np.eye(3)[0] + fins.r_root * fins.radial(i)))
    a = phi + math.pi  # rotate the body y axis onto the outward radial P e_r (P: pi about x)
    quat = np.array([math.cos(0.5 * a), math.sin(0.5 * a), 0.0, 0.0])
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, quat)
    return pos, quat, R.reshape(3, 3)


def hull_mass_properties(
    params: VehicleParams, lateral: LateralParams, fins: FinGeometry, actuators: ActuatorParams
) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass (kg), centre of mass (MuJoCo hull axes, m) and inertia about it (3x3) of the hull
    without fins, such that hull plus four fins has Table 1's m, CG and I about the CB."""
    mf = actuators.fin_mass
    m_hull = params.m - 4.0 * mf
    if m_hull <= 0:
        raise ValueError(f"fin mass {mf!r} kg leaves no hull mass from m = {params.m!r} kg")
    r_G = np.array(frames.flip((params.x_g, 0.0, params.z_g)))
    com_f, I_f = fin_inertia(fins, actuators)
    I_cb = np.diag([lateral.I_xx, params.I_yy, lateral.I_zz])
    first = params.m * r_G
    for i in range(4):
        pos, _, R = _fin_frame(fins, i)
        r = pos + R @ com_f
        first = first - mf * r
        I_cb = I_cb - (R @ np.diag(I_f) @ R.T + mf * (r @ r * np.eye(3) - np.outer(r, r)))
    c = first / m_hull
    I_com = I_cb - m_hull * (c @ c * np.eye(3) - np.outer(c, c))
    if np.min(np.linalg.eigvalsh(I_com)) <= 0:
        raise ValueError("the fins' inertia exceeds the vehicle's: no physical hull inertia remains")
    return m_hull, c, I_com


def build_spec(
    config: str = "planar",
    *,
    params: VehicleParams = VehicleParams(),
    lateral: LateralParams = LateralParams(),
    fins: FinGeometry = FinGeometry(),
    actuators: ActuatorParams = ActuatorParams(),
    timestep: float | None = None,
) -> mujoco.MjSpec:
    """The MjSpec of models/scene.xml in configuration ``config`` with the parameters applied."""
    _check_config(config)
    spec = mujoco.MjSpec.from_file(str(scene_path()))
    hull = spec.body("hull")
    if config == "planar":
        for j in list(hull.joints):
            spec.delete(j)
        for name, jtype, axis in (
            ("x", mujoco.mjtJoint.mjJNT_SLIDE, (1.0, 0.0, 0.0)),
            ("depth", mujoco.mjtJoint.mjJNT_SLIDE, frames.DEPTH_AXIS_MJ),
            ("pitch", mujoco.mjtJoint.mjJNT_HINGE, frames.PITCH_AXIS_MJ),
        ):
            j = hull.add_joint()
            j.name = name
            j.type = jtype
            j.axis = list(axis)
            j.pos = [0.0, 0.0, 0.0]
            j.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    m_hull, c, I_com = hull_mass_properties(params, lateral, fins, actuators)
    hull.mass = m_hull
    hull.ipos = c.tolist()
    hull.fullinertia = [I_com[0, 0], I_com[1, 1], I_com[2, 2], I_com[0, 1], I_com[0, 2], I_com[1, 2]]
    com_f, I_f = fin_inertia(fins, actuators)
    rng = [-params.fin_max, params.fin_max]
    for i in range(4):
        name = f"fin{i + 1}"
        pos, quat, _ = _fin_frame(fins, i)
        body = spec.body(name)
        body.pos = pos.tolist()
        body.quat = quat.tolist()
        body.mass = actuators.fin_mass
        body.ipos = com_f.tolist()
        body.inertia = I_f.tolist()
        body.fullinertia = [math.nan] * 6
        site = spec.site(name)
        site.pos = com_f.tolist()
        joint = spec.joint(name)
        joint.axis = [0.0, float(fins.sigma[i]), 0.0]
        joint.range = rng
        act = spec.actuator(name)
        act.ctrlrange = rng
        act.gainprm[0] = actuators.fin_servo_kp
        act.biasprm[0] = 0.0
        act.biasprm[1] = -actuators.fin_servo_kp
        act.biasprm[2] = -actuators.fin_servo_kv
    thrust = spec.actuator("thrust")
    thrust.ctrlrange = [-params.thrust_max, params.thrust_max]
    thrust.gear[0] = actuators.propeller_gear
    spec.option.gravity = [0.0, 0.0, -params.W / params.m]
    if timestep is not None:
        if not (timestep > 0 and math.isfinite(timestep)):
            raise ValueError(f"timestep must be positive and finite, got {timestep!r}")
        spec.option.timestep = float(timestep)
    else:
        spec.option.timestep = DEFAULT_TIMESTEP
    return spec


def load_physics(
    config: str = "planar",
    *,
    params: VehicleParams = VehicleParams(),
    lateral: LateralParams = LateralParams(),
    fins: FinGeometry = FinGeometry(),
    actuators: ActuatorParams = ActuatorParams(),
    timestep: float | None = None,
    disturbance: Disturbance = no_disturbance,
    stuck_fins: Mapping[int, float] | None = None,
    ideal_fins: bool = False,
    paper_coupling: bool = False,
) -> AUVPhysics:
    """Build the vehicle in configuration ``config`` ("planar" or "free") as an :class:`AUVPhysics`.

    Parameters
    ----------
    timestep : physics step, s; default :data:`DEFAULT_TIMESTEP`.
    disturbance : d(t, u, w, q) -> (d_u, d_w, d_q) accelerations of Section 4.3.
    stuck_fins : {fin number 1..4: angle rad}; a stuck fin is held at its angle whatever the command.
    ideal_fins : fins follow their (clipped) commands at once instead of through the servos.
    paper_coupling : cancel the rigid-body couplings m z_g qdot (surge) and m z_g udot (pitch)
        that eq. (2) omits (erratum 9), so the planar model is eq. (2) exactly. Default False:
        MuJoCo's physical rigid body.
    """
    _check_config(config)
    stuck = _check_stuck(stuck_fins, params.fin_max)
    spec = build_spec(
        config, params=params, lateral=lateral, fins=fins, actuators=actuators, timestep=timestep
    )
    model = spec.compile()
    physics = AUVPhysics.from_model(dm_core.MjModel(model))
    physics._configure(
        config,
        params=params,
        lateral=lateral,
        fins=fins,
        actuators=actuators,
        disturbance=disturbance,
        stuck_fins=stuck,
        ideal_fins=ideal_fins,
        paper_coupling=paper_coupling,
    )
    return physics


class AUVPhysics(dm_mujoco.Physics):
    """dm_control Physics of the AUV whose step() applies eq. (2)'s loads in every physics step."""

    _hydro = None
    _d = None  # MuJoCo's MjData, cached by _configure

    def _configure(
        self,
        config: str,
        *,
        params: VehicleParams,
        lateral: LateralParams,
        fins: FinGeometry,
        actuators: ActuatorParams,
        disturbance: Disturbance,
        stuck_fins: dict[int, float],
        ideal_fins: bool,
        paper_coupling: bool,
    ) -> None:
        self.config = config
        self.params = params
        self.lateral = lateral
        self.fins = fins
        self.actuators = actuators
        self.ideal_fins = bool(ideal_fins)
        self.paper_coupling = bool(paper_coupling)
        self._settings = dict(
            params=params,
            lateral=lateral,
            fins=fins,
            actuators=actuators,
            disturbance=disturbance,
            stuck_fins=dict(stuck_fins),
            ideal_fins=ideal_fins,
            paper_coupling=paper_coupling,
        )
        m = self.model.ptr
        self._m, self._d = m, self.data.ptr
        if config == "planar":
            self._hydro = PlanarHydrodynamics(m, params, fins, disturbance, paper_coupling)
        else:
            self._hydro = FreeHydrodynamics(m, params, lateral, fins, disturbance, paper_coupling)
        self._hydro.bind(m, self.data.ptr)
        self._a0 = np.zeros(m.nv)  # acceleration of a call's first step
        self._a_prev = np.zeros(m.nv)  # acceleration of the step before the last
        # Byte views for copies in step(): a memoryview slice copy costs ~0.1 us, mju_copy ~0.45 us.
        self._qvel_bytes = memoryview(self.data.qvel).cast("B")
        self._qacc_bytes = memoryview(self.data.qacc).cast("B")
        self._a0_bytes = memoryview(self._a0).cast("B")
        self._a_prev_bytes = memoryview(self._a_prev).cast("B")
        # Cached views of the buffers step() uses (attribute lookups on MjData cost ~0.1 us each).
        self._opt = m.opt
        self._qpos_a, self._qvel_a, self._qacc_a = self.data.qpos, self.data.qvel, self.data.qacc
        self._qpos_mv, self._qvel_mv = memoryview(self.data.qpos), memoryview(self.data.qvel)
        self._R9 = np.zeros(9)  # scratch for _hull_rotation
        self._quat = self.data.qpos[3:7] if config == "free" else None
        self._fin_qpos = list(self._hydro.fin_qpos)
        a = self._fin_qpos[0]
        # The hinges follow each other in qpos (checked): fin_angles() copies one slice view.
        self._fin_view = self.data.qpos[a : a + 4] if self._fin_qpos == [a, a + 1, a + 2, a + 3] else None
        self._fin_dof = list(self._hydro.fin_dof)
        self._fin_max = float(params.fin_max)
        self._stuck: dict[int, float] = {}
        self.set_stuck_fins(stuck_fins)

    def copy(self, share_model: bool = False) -> AUVPhysics:
        """A copy with the same hydrodynamic configuration (dm_control's copy drops subclass state)."""
        new = super().copy(share_model=share_model)
        s = self._settings
        new._configure(self.config, **s)
        new.set_disturbance(self._hydro.disturbance or no_disturbance)
        new.set_stuck_fins(self._stuck)
        return new

    # Configuration.
    def set_disturbance(self, disturbance: Disturbance | None) -> None:
        """Apply ``disturbance(t, u, w, q) -> (d_u, d_w, d_q)`` from the next step on (None: off)."""
        self._hydro.set_disturbance(disturbance)

    def disturbance_now(self) -> tuple[float, float, float]:
        """The (d_u, d_w, d_q) accelerations applied in the last physics step."""
        return self._hydro.last_disturbance

    def set_stuck_fins(self, stuck_fins: Mapping[int, float] | None) -> None:
        """Hold fins {number 1..4: angle rad} at their angles whatever the command ({} or None: none)."""
        self._stuck = _check_stuck(stuck_fins, self._fin_max)
        locked = [self.ideal_fins or (i + 1) in self._stuck for i in range(4)]
        self._hydro.set_locked(locked)
        if any(locked) and self._hold_fins():
            self.forward()

    def stuck_fins(self) -> dict[int, float]:
        """The stuck fins {number: angle rad}."""
        return dict(self._stuck)

    # Control.
    def set_control(self, control_or_thrust, fins: Sequence[float] | None = None) -> None:
        """Set the actuators: ``set_control(thrust, fins)`` (N, four rad) or ``set_control(ctrl5)``.

        The one-argument form is dm_control's (Task.before_step); both check finiteness. MuJoCo clips
        to the ctrlrange (thrust +-6.48 N, fins +-30 deg).
        """
        ctrl = self.data.ctrl
        if fins is None:
            a = np.asarray(control_or_thrust, dtype=float)
            if a.shape != (5,):
                raise ValueError(
                    f"control must be [thrust, fin1..fin4], got shape {a.shape}: {control_or_thrust!r}"
                )
            check_finite("control", a)
            ctrl[:] = a
            return
        thrust = float(control_or_thrust)
        try:
            f1, f2, f3, f4 = (float(x) for x in fins)
        except (TypeError, ValueError):
            raise ValueError(f"fins must be four angles (fin1..fin4, rad), got {fins!r}") from None
        if not math.isfinite(thrust):
            raise ValueError(f"thrust must be finite, got {thrust!r}")
        if not (math.isfinite(f1) and math.isfinite(f2) and math.isfinite(f3) and math.isfinite(f4)):
            raise ValueError(f"fin angles must be finite, got {[f1, f2, f3, f4]!r}")
        ctrl[0:5] = (thrust, f1, f2, f3, f4)

    def _fin_targets(self) -> list[float]:
        ctrl = self.data.ctrl.tolist()
        lim = self._fin_max
        out = []
        for i in range(4):
            if (i + 1) in self._stuck:
                out.append(self._stuck[i + 1])
            else:
                out.append(min(max(ctrl[1 + i], -lim), lim))
        return out

    def _hold_fins(self) -> bool:
        """Put locked fins at their angles with zero rate; True if anything changed."""
        qpos, qvel = self.data.qpos, self.data.qvel
        targets = self._fin_targets()
        changed = False
        for i in self._hydro.locked_fins:
            a = self._fin_qpos[i]
            dof = self._fin_dof[i]
            if qpos[a] != targets[i] or qvel[dof] != 0.0:
                qpos[a] = targets[i]
                qvel[dof] = 0.0
                changed = True
        return changed

    # Stepping.
    def step(self, nstep: int = 1) -> None:
        """Advance ``nstep`` physics steps, applying the hydrodynamics in each.

        Integration: MuJoCo's semi-implicit Euler read as leapfrog (velocities at half steps),
        which makes it second-order accurate. Inside the call ``data.qvel`` holds v(t + h/2);
        every velocity-dependent force (MuJoCo's Coriolis terms, the servo damping and all
        hydrodynamics) is evaluated at the synchronous v(t) = qvel + (h/2) qacc_prev, at the
        cost of one extra mj_fwdVelocity. Each call starts and ends with the synchronous v(t) in
        ``data.qvel``, so states, copies and dm_control's conventions keep their usual meaning:
        the first step takes leapfrog's half kick with the controls just set (a control jump
        splits the kick at the right instant), corrected once the second acceleration is known,
        and the end half kick uses the acceleration extrapolated to t - h/4. With one step per
        call the scheme is first order; use nstep >= 2 (the 0.02 s control step gives 4).

        As dm_control's legacy stepping, it assumes position-dependent quantities are current
        (reset_context, forward() and the setters here ensure it; velocity-dependent ones are
        recomputed) and leaves both current at the end.
        """
        m, d = self._m, self._d
        hydro = self._hydro
        locked = bool(hydro.locked_fins)
        qpos, qvel, qacc = self._qpos_a, self._qvel_a, self._qacc_a
        a0, a_prev = self._a0, self._a_prev
        qvel_bytes, qacc_bytes, a_prev_bytes = self._qvel_bytes, self._qacc_bytes, self._a_prev_bytes
        h = self._opt.timestep
        h2 = 0.5 * h
        last = nstep - 1
        # Local names for the calls of the per-step loop (saves a global and an attribute lookup each).
        apply = hydro.apply
        fwd_position, fwd_velocity, fwd_actuation = (
            mujoco.mj_fwdPosition,
            mujoco.mj_fwdVelocity,
            mujoco.mj_fwdActuation,
        )
        step2, add_to_scl = mujoco.mj_step2, mujoco.mju_addToScl
        warnings = self._warnings  # dm_control's view of data.warning.number
        before = warnings.tolist()
        try:
            if locked and self._hold_fins():
                fwd_position(m, d)
            # Velocity quantities afresh: dm_control's reset and after_reset run mj_forward with
            # actuation disabled, which leaves actuator_velocity (servo damping) at 0.
            fwd_velocity(m, d)
            if nstep > 0:
                fwd_actuation(m, d)
                apply()
                step2(m, d)
                # Euler took the full kick v + h a; leapfrog's first kick is h/2.
                add_to_scl(qvel, qacc, -h2)
                mujoco.mj_integratePos(m, qpos, qacc, -h * h2)
                if last:
                    self._a0_bytes[:] = qacc_bytes
                if locked:
                    self._hold_fins()
                fwd_position(m, d)
            for k in range(1, nstep):
                v_half = bytes(qvel_bytes)  # v(t - h/2), restored exactly below
                add_to_scl(qvel, qacc, h2)  # synchronous v(t)
                fwd_velocity(m, d)
                fwd_actuation(m, d)
                apply()
                qvel_bytes[:] = v_half  # back to v(t - h/2)
                if k == last:
                    a_prev_bytes[:] = qacc_bytes
                step2(m, d)
                if k == 1:
                    # The first half kick used a(t0); it should have used a(t0 + h/4).
                    add_to_scl(qvel, qacc, 0.25 * h2)
                    add_to_scl(qvel, a0, -0.25 * h2)
                if locked:
                    self._hold_fins()
                fwd_position(m, d)
            # End half kick with a(t - h/4), extrapolated from the last two accelerations.
            if last:
                add_to_scl(qvel, qacc, 1.75 * h2)
                add_to_scl(qvel, a_prev, -0.75 * h2)
            else:
                add_to_scl(qvel, qacc, h2)
            if locked:
                self._hold_fins()
            fwd_velocity(m, d)
        except FloatingPointError as e:
            raise DivergenceError(f"simulation diverged at t = {d.time:.3f} s: {e}") from e
        if warnings.tolist() != before:
            self._report_warnings(before)
        # Plain-float checks (sums propagate NaN and inf): much cheaper than numpy calls here.
        if not (sum(map(abs, self._qvel_mv.tolist())) < 1e4 and math.isfinite(sum(self._qpos_mv.tolist()))):
            raise DivergenceError(f"simulation diverged at t = {d.time:.3f} s: qvel {qvel}")

    def _report_warnings(self, before: list) -> None:
        """Raise DivergenceError (or log, inside suppress_physics_errors) for new MuJoCo warnings."""
        now = self._warnings.tolist()
        names = [n for n, b, a in zip(mujoco.mjtWarning.__members__, before, now) if a > b]
        message = f"physics state is invalid at t = {self._d.time:.3f} s, MuJoCo warnings: {', '.join(names)}"
        if self._warnings_cause_exception:
            raise DivergenceError(message)
        logging.warning(message)

    def time(self) -> float:
        """Simulation time, s (dm_control's, read without its data wrapper once configured)."""
        d = self._d
        return d.time if d is not None else self.data.time

    def velocity_now(self) -> np.ndarray:
        """Generalized velocity v(t) at the current time (a copy of data.qvel, see step())."""
        return self.data.qvel.copy()

    # Read-outs, paper frame.
    def position(self) -> np.ndarray:
        """Inertial position (x, y, z) of the CB, m: x forward, y starboard, z depth positive down.

        (This replaces dm_control's ``position()``, which returned qpos; use ``data.qpos`` for that.)
        """
        if self.config == "planar":
            qp = self._qpos_mv
            return np.array([qp[0], 0.0, qp[1]])
        return frames.world_to_paper_position(self.data.qpos[0:3])

    def position_tuple(self) -> tuple[float, float, float]:
        """:meth:`position` as a tuple of floats (the task's per-step read-out, without an array)."""
        if self.config == "planar":
            qp = self._qpos_mv
            return qp[0], 0.0, qp[1]
        return frames.flip(self._qpos_mv[0:3].tolist())

    def depth(self) -> float:
        """Depth of the CB, m, positive down."""
        return float(self.data.qpos[1] if self.config == "planar" else -self.data.qpos[2])

    def attitude(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw), rad; pitch positive nose-up (z-y-x Euler angles in the paper frame)."""
        if self.config == "planar":
            return 0.0, float(self.data.qpos[2]), 0.0
        return frames.attitude_from_xmat(self._hull_rotation())

    def _hull_rotation(self) -> np.ndarray:
        """Hull body-to-world rotation (9 entries, row-major) from the free joint's quaternion.

        Written into one preallocated array: read-outs call this every control step.
        """
        mujoco.mju_quat2Mat(self._R9, self._quat)
        return self._R9

    def pitch(self) -> float:
        """Pitch angle theta, rad, positive nose-up."""
        if self.config == "planar":
            return self._qpos_mv[2]
        return self.attitude()[1]

    def body_velocity(self) -> np.ndarray:
        """(u, v, w, p, q, r) in the paper body frame (m/s, rad/s); v, p, r are 0 in planar."""
        if self.config == "planar":
            qv = self._qvel_mv  # read-only here: no copy needed
            u, w = frames.planar_velocity_to_body(self._qpos_mv[2], qv[0], qv[1])
            return np.array([u, 0.0, w, 0.0, qv[2], 0.0])
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._hull_rotation().tolist()
        vx, vy, vz, wx, wy, wz = self._qvel_mv[0:6].tolist()
        v_b = (r00 * vx + r10 * vy + r20 * vz, r01 * vx + r11 * vy + r21 * vz, r02 * vx + r12 * vy + r22 * vz)
        return np.array(frames.flip(v_b) + frames.flip((wx, wy, wz)))

    def pitch_rate(self) -> float:
        """Body pitch rate q, rad/s (paper frame)."""
        qv = self._qvel_mv  # read-only here: no copy needed
        if self.config == "planar":
            return qv[2]
        return -qv[4]

    def fin_angles(self) -> np.ndarray:
        """Measured hinge angles delta_1..delta_4, rad, in Table 1's sign convention."""
        if self._fin_view is not None:
            return self._fin_view.copy()
        qp = self._qpos_mv
        return np.array([qp[a] for a in self._fin_qpos])

    def fin_commands(self) -> np.ndarray:
        """Commanded fin angles (ctrl, before the ctrlrange clip), rad."""
        return self.data.ctrl[1:5].copy()

    def thrust(self) -> float:
        """Propeller thrust command X_T, N."""
        return float(self.data.ctrl[0])

    def planar_state(self) -> np.ndarray:
        """[x, z, theta, u, w, q] as xauv_mj.vehicle.paper_model.STATE_NAMES (paper frame)."""
        if self.config == "planar":
            qp, qv = self.data.qpos, self.velocity_now()
            th = float(qp[2])
            u, w = frames.planar_velocity_to_body(th, float(qv[0]), float(qv[1]))
            return np.array([qp[0], qp[1], th, u, w, qv[2]])
        x, _, z = self.position()
        nu = self.body_velocity()
        return np.array([x, z, self.pitch(), nu[0], nu[2], nu[4]])

    def set_planar_state(self, state: Sequence[float]) -> None:
        """Set [x, z, theta, u, w, q] (paper frame); in free the 6-DOF state with y = roll = yaw = 0
        and v = p = r = 0. Recomputes the derived quantities (mj_forward)."""
        s = np.asarray(state, dtype=float)
        if s.shape != (6,):
            raise ValueError(f"planar state must be [x, z, theta, u, w, q], got shape {s.shape}: {state!r}")
        check_finite("planar state", s)
        x, z, th, u, w, q = s.tolist()
        qp, qv = self.data.qpos, self.data.qvel
        if self.config == "planar":
            xd, zd = frames.planar_body_to_velocity(th, u, w)
            qp[0:3] = (x, z, th)
            qv[0:3] = (xd, zd, q)
        else:
            qp[0:3] = frames.paper_to_world_position((x, 0.0, z))
            quat = frames.quat_from_paper_euler(0.0, th, 0.0)
            qp[3:7] = quat
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, quat)
            qv[0:3] = R.reshape(3, 3) @ np.array(frames.flip((u, 0.0, w)))
            qv[3:6] = frames.flip((0.0, q, 0.0))
        self.forward()

    def forward(self) -> None:
        """mj_forward with locked fins put at their angles first."""
        if self._hydro is not None and self._hydro.locked_fins:
            self._hold_fins()
        super().forward()
