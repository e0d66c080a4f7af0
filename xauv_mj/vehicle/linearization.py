"""The MuJoCo 6-DOF plant linearized about a trim over one control step (beyond the paper).

The discrete model s_{k+1} - s*_{k+1} = A (s_k - s*_k) + B (a_k - a*) of the free plant
(:class:`~xauv_mj.vehicle.physics.AUVPhysics`, its own ``step``: MuJoCo's rigid body and the loads
of :mod:`xauv_mj.vehicle.hydrodynamics`) about the trim trajectory s*_k of a
:class:`~xauv_mj.vehicle.trim.Trim`, by central finite differences of one control step. The state
is the paper frame's s = (y, z, phi, theta, psi, u, v, w, p, q, r) (the position x along the path
is left out: no load depends on position), the action a = (thrust, delta_1..delta_4); the fins
follow their commands at once (``ideal_fins``) and a stuck fin's column is zero. The eigenvalues
say which modes of the trim are unstable and the PBH test [A - z I, B] whether the inputs reach
them (docs/six_dof.md: rolled over, roll, pitch-heave and sway-yaw are unstable).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import mujoco
import numpy as np

from xauv_mj.vehicle import frames
from xauv_mj.vehicle.physics import AUVPhysics, load_physics
from xauv_mj.vehicle.trim import Trim, set_trim_state, trim_vector

STATE_NAMES = ("y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
ANGLES = slice(2, 5)  # the attitude entries of the state, wrapped to (-pi, pi] in differences
_STEP = 1e-6  # central-difference step (m, rad, m/s, rad/s, N)


def paper_state(physics: AUVPhysics) -> np.ndarray:
    """(x, y, z, phi, theta, psi, u, v, w, p, q, r) of a free ``physics`` (paper frame, m, rad, s)."""
    return np.concatenate([physics.inertial_position(), physics.attitude(), physics.body_velocity()])


def set_paper_state(physics: AUVPhysics, state) -> None:
    """Put a free ``physics`` in the paper-frame state (x, y, z, phi, theta, psi, u, v, w, p, q, r)
    of :func:`paper_state` (fins and controls untouched); derived quantities computed."""
    s = np.asarray(state, dtype=float)
    m, d = physics.model.ptr, physics.data.ptr
    root = m.joint("root")
    a, v = int(root.qposadr[0]), int(root.dofadr[0])
    quat = frames.quat_from_paper_euler(*s[3:6])
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, quat)
    d.qpos[a : a + 3] = frames.paper_to_world_position(s[:3])
    d.qpos[a + 3 : a + 7] = quat
    # the free joint's velocity: world linear, body angular (the inverse of body_velocity)
    d.qvel[v : v + 3] = R.reshape(3, 3) @ np.array(frames.flip(s[6:9]))
    d.qvel[v + 3 : v + 6] = frames.flip(s[9:12])
    physics.forward()


def wrap_angles(a) -> np.ndarray:
    """Angles ``a`` (rad, an array) wrapped to (-pi, pi]."""
    return np.angle(np.exp(1j * np.asarray(a, dtype=float)))


def state_error(s, s_ref) -> np.ndarray:
    """s - s_ref for the 11-entry state of :data:`STATE_NAMES`, the angles wrapped to (-pi, pi]."""
    e = np.asarray(s, dtype=float) - np.asarray(s_ref, dtype=float)
    e[ANGLES] = wrap_angles(e[ANGLES])
    return e


def linearize(
    trim: Trim, stuck_fins: Mapping[int, float], nstep: int = 4, **physics_kwargs
) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the free plant about ``trim`` (11 x 11, 11 x 5) over ``nstep`` physics steps
    (4: the 0.02 s control step), the fins ``stuck_fins`` {fin: rad} stuck, by central differences."""
    physics = load_physics("free", ideal_fins=True, stuck_fins=stuck_fins, scenery=False, **physics_kwargs)
    set_trim_state(physics, trim_vector(trim), trim.speed, trim.path_rate, trim.path_angle)
    s0, a0 = paper_state(physics), physics.data.ctrl.copy()

    def step(ds: np.ndarray, da: np.ndarray) -> np.ndarray:
        physics.data.ctrl[:] = a0 + da
        set_paper_state(physics, s0 + np.concatenate([[0.0], ds]))
        physics.step(nstep)
        return paper_state(physics)[1:]

    def column(ds: np.ndarray, da: np.ndarray) -> np.ndarray:
        return state_error(step(ds, da), step(-ds, -da)) / (2.0 * _STEP)

    n, k = len(STATE_NAMES), len(a0)
    A = np.column_stack([column(_STEP * np.eye(n)[i], np.zeros(k)) for i in range(n)])
    B = np.column_stack([column(np.zeros(n), _STEP * np.eye(k)[i]) for i in range(k)])
    return A, B


def continuous_eigenvalues(A: np.ndarray, dt: float) -> np.ndarray:
    """The continuous-time eigenvalues log(z) / dt (1/s) of the discrete A over ``dt`` (s),
    largest real part first."""
    s = np.log(np.linalg.eigvals(A).astype(complex)) / dt
    return s[np.argsort(-s.real)]


def pbh_margin(A: np.ndarray, B: np.ndarray, z: complex) -> tuple[int, float]:
    """(rank, least singular value) of the PBH matrix [A - z I, B]: full rank (len(A)) means the
    mode at z is reachable from the inputs, the singular value says how well (0: not at all)."""
    M = np.hstack([A - z * np.eye(len(A)), B])
    sv = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(sv > 1e-9 * sv[0])), float(sv[-1])


def unstable_modes(A: np.ndarray, B: np.ndarray, dt: float) -> list[tuple[float, int, float]]:
    """(continuous eigenvalue's real part 1/s, PBH rank, PBH least singular value) of every mode of
    A outside the unit circle (beyond 1e-6), fastest first."""
    z = np.linalg.eigvals(A)
    out = [(float(math.log(abs(zi)) / dt), *pbh_margin(A, B, zi)) for zi in z if abs(zi) > 1.0 + 1e-6]
    return sorted(out, reverse=True)
