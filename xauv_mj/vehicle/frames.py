"""Conversions between MuJoCo's frames and the paper's frames; the only module that does this.

MuJoCo world: x forward, y left, z up. MuJoCo hull body: x forward, y left (port), z up.
Paper inertial frame: x forward, y starboard, z down (z is depth). Paper body frame: x forward,
y starboard, z down; pitch theta positive nose-up (eq. (1)). Origin at the centre of buoyancy.

Both pairs differ by a rotation of 180 deg about x, P = diag(1, -1, -1). It is a proper rotation,
so positions, velocities, forces, angular velocities and moments all map with the same P.
The unrolled kernels of :mod:`xauv_mj.vehicle.hydro_kernels` apply P_DIAG inline, on plain floats;
tests/vehicle/test_hydro_kernels.py holds them equal to :mod:`xauv_mj.vehicle.hydrodynamics`, which
converts with these functions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

P_DIAG = (1.0, -1.0, -1.0)  # P = diag(P_DIAG): MuJoCo axes <-> paper axes
_P3 = np.array(P_DIAG)
_P6 = np.array(P_DIAG * 2)

# Pitch hinge axis of the planar configuration in MuJoCo body axes: the paper's +y (starboard),
# so that the hinge angle is the paper's theta (positive nose-up).
PITCH_AXIS_MJ = (0.0, -1.0, 0.0)
# Depth slide axis of the planar configuration in MuJoCo world axes: qpos is depth, positive down.
DEPTH_AXIS_MJ = (0.0, 0.0, -1.0)


def flip(v: Sequence[float]) -> tuple[float, float, float]:
    """Apply P = diag(1, -1, -1): MuJoCo axes <-> paper axes (its own inverse)."""
    return (P_DIAG[0] * float(v[0]), P_DIAG[1] * float(v[1]), P_DIAG[2] * float(v[2]))


def flip6(v: Sequence[float]) -> np.ndarray:
    """Apply diag(P, P) to a 6-vector (a twist or a wrench): MuJoCo axes <-> paper axes."""
    return _P6 * np.asarray(v, dtype=float)


def flip6_matrix(A: np.ndarray) -> np.ndarray:
    """diag(P, P) A diag(P, P) of a 6x6 matrix (an inertia): MuJoCo axes <-> paper axes."""
    return _P6[:, None] * np.asarray(A, dtype=float) * _P6[None, :]


def world_to_paper_position(p_mj: Sequence[float]) -> np.ndarray:
    """Paper inertial position (x, y, z = depth) of a MuJoCo world point."""
    return _P3 * np.asarray(p_mj, dtype=float)


def paper_to_world_position(p_paper: Sequence[float]) -> np.ndarray:
    """MuJoCo world point of a paper inertial position (x, y, depth)."""
    return np.array(flip(p_paper))


def body_mj_to_paper(v_mj: Sequence[float]) -> np.ndarray:
    """Paper body-frame components of a vector given in MuJoCo hull-body axes."""
    return np.array(flip(v_mj))


def attitude_from_xmat(xmat_mj: Sequence[float]) -> tuple[float, float, float]:
    """Roll, pitch (positive nose-up), yaw (rad) of the hull from its MuJoCo xmat (9 entries).

    The paper rotation is P R P, whose entries are p_i p_j R_ij; z-y-x convention,
    R = Rz(psi) Ry(theta) Rx(phi).
    """
    r00, _, _, r10, _, _, r20, r21, r22 = np.asarray(xmat_mj, dtype=float).reshape(9).tolist()
    p0, p1, p2 = P_DIAG
    theta = -math.asin(max(-1.0, min(1.0, p2 * p0 * r20)))
    phi = math.atan2(p2 * p1 * r21, p2 * p2 * r22)
    psi = math.atan2(p1 * p0 * r10, p0 * p0 * r00)
    return phi, theta, psi


def quat_from_paper_euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """MuJoCo world-from-body quaternion (w, x, y, z) of a paper attitude (rad)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    # Paper quaternion of Rz Ry Rx (Hamilton convention).
    w = cr * cp * cy + sr * sp * sy
    x = sr * cp * cy - cr * sp * sy
    y = cr * sp * cy + sr * cp * sy
    z = cr * cp * sy - sr * sp * cy
    # P q P for a 180-deg rotation about x keeps w and x and negates y and z.
    return np.array([w, x, -y, -z])


def planar_velocity_to_body(theta: float, xdot: float, zdot: float) -> tuple[float, float]:
    """Body surge u and heave w from inertial x-rate and depth rate, inverse of eq. (1)."""
    c, s = math.cos(theta), math.sin(theta)
    return c * xdot - s * zdot, s * xdot + c * zdot


def planar_body_to_velocity(theta: float, u: float, w: float) -> tuple[float, float]:
    """Inertial x-rate and depth rate from body surge and heave, eq. (1)."""
    c, s = math.cos(theta), math.sin(theta)
    return u * c + w * s, -u * s + w * c
