"""The virtual upright frame of a vehicle flying rolled over; the only module that converts to it.

The virtual body frame is the paper body frame turned pi about its x axis: x' = x, y' = -y,
z' = -z, the map R = diag(1, -1, -1) (the same matrix as :data:`xauv_mj.vehicle.frames.P_DIAG`,
here a rotation of the body, there the change from MuJoCo's axes). It is its own inverse, so
every conversion below goes both ways. A vehicle at roll phi is, in it, at roll phi - pi (pitch and
yaw unchanged: R_world_body Rx(pi) = Rz(psi) Ry(theta) Rx(phi + pi)); its body rates are
(p, -q, -r), its velocities (u, -v, -w), its CG at (x_g, 0, -z_g): above the CB.

The X-tail maps onto itself: fin i at roll angle phi_i (45, 135, 225, 315 deg) sits, in the virtual
frame, at phi_i + 180 deg, where fin j = :data:`FIN_PARTNER` [i] sits (1 <-> 3, 2 <-> 4); its force
direction sigma_i t_i, t = (0, sin phi, -cos phi), turns into R sigma_i t_i = -sigma_j t_j
(sigma = (1, 1, -1, -1), :class:`xauv_mj.vehicle.params.FinGeometry`). So real fin i at delta
acts as virtual fin j at -delta, and the axisymmetric hull's loads are the same in both frames:
the vertical-plane laws, their model (with z_g -> -z_g) and the allocators run unchanged in the
virtual frame. tests/vehicle/test_inverted_frame.py holds this against
:func:`xauv_mj.vehicle.hydrodynamics.fin_wrench_matrix`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np

from xauv_mj.errors import N_FINS
from xauv_mj.vehicle.params import VehicleParams

ROTATION = (1.0, -1.0, -1.0)  # diag of R: body <-> virtual body components
FIN_PARTNER = (2, 3, 0, 1)  # index of the virtual fin that real fin i acts as (its own inverse)


def rotate(v: Sequence[float]) -> np.ndarray:
    """R v of a 3-vector, or diag(R, R) v of a 6-vector (twist, wrench): body <-> virtual body."""
    v = np.asarray(v, dtype=float)
    return np.tile(ROTATION, len(v) // 3) * v


def attitude(roll: float, pitch: float, yaw: float) -> tuple[float, float, float]:
    """Virtual (roll, pitch, yaw), rad, of a real attitude, roll wrapped to [-pi, pi); and back."""
    return math.remainder(roll - math.pi, 2.0 * math.pi), pitch, yaw


def fins(angles: Sequence[float]) -> np.ndarray:
    """Virtual fin angles (rad) of real ones: virtual fin FIN_PARTNER[i] at -delta_i; and back."""
    angles = np.asarray(angles, dtype=float)
    out = np.empty(N_FINS)
    out[list(FIN_PARTNER)] = -angles
    return out


def stuck_fins(stuck: Mapping[int, float]) -> dict[int, float]:
    """The virtual stuck set {fin number: rad} of a real one (fin numbers 1-4); and back."""
    return {FIN_PARTNER[k - 1] + 1: -float(a) for k, a in stuck.items()}


def params(p: VehicleParams) -> VehicleParams:
    """The vehicle as the virtual frame sees it: the CG and CB heights negated (z_g -> -z_g)."""
    return dataclasses.replace(p, z_g=-p.z_g, z_b=-p.z_b)
