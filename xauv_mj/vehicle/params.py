"""Vehicle parameters: Table 1 of Xia et al. (2020) and the REMUS-100 values that complete it.

Every field carries its unit and source. Frames: the paper's body frame, x forward, y starboard,
z down, origin at the centre of buoyancy (CB). Angles in radians.

Sources:
  [T1]  Xia et al. (2020), Table 1 (= Prestero 2001, REMUS-100 "adjusted" coefficients).
  [P]   Prestero, "Verification of a six-degree of freedom simulation model for the REMUS AUV",
        MIT 2001, Appendices B/C, as collected in docs/vehicle.md.
  [E#]  docs/errata.md, item #.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

_DEG = math.pi / 180.0


@dataclasses.dataclass(frozen=True)
class VehicleParams:
    """Vertical-plane rigid-body and hydrodynamic parameters, eqs. (2)-(4) and Table 1."""

    # Rigid body.
    m: float = 30.48  # kg, total mass including fins [T1]
    W: float = 299.0  # N, weight [T1]
    B: float = 306.0  # N, buoyancy; B > W: slightly positively buoyant [T1]
    x_g: float = 0.0  # m, CG forward of CB [T1]
    z_g: float = 0.0196  # m, CG below CB [T1]
    x_b: float = 0.0  # m, CB in the CB-origin body frame; Table 1 prints -0.611 [E1]
    z_b: float = 0.0  # m [T1]
    I_yy: float = 3.45  # kg m^2, about the body origin (CB) [T1]

    # Surge.
    X_uu: float = -1.62  # kg/m, X_u|u| [T1]
    X_udot: float = -0.93  # kg, added mass [T1]
    X_wq: float = -35.5  # kg/rad [T1]
    X_qq: float = -1.93  # kg m/rad^2 (Table 1 prints kg m^2/rad^2; N = kg m/rad^2 * rad^2/s^2) [T1]

    # Heave.
    Z_ww: float = -131.0  # kg/m, Z_w|w| [T1]
    Z_qq: float = -0.632  # kg m/rad^2, Z_q|q| [T1]
    Z_uq: float = -5.22  # kg/rad [T1]
    Z_uw: float = -28.6  # kg/m [T1]
    Z_wdot: float = -35.5  # kg, added mass; exceeds m [T1]

    # Pitch.
    M_ww: float = 3.18  # kg, M_w|w| [T1]
    M_qq: float = -188.0  # kg m^2/rad^2, M_q|q| [T1]
    M_uq: float = -2.0  # kg m/rad [T1]
    M_uw: float = 24.0  # kg, Munk moment plus body lift [T1]
    M_qdot: float = -4.88  # kg m^2/rad, added inertia [T1]

    # Fins, per fin 1..4 (signs - + - +). tau_w = sum Z_uud_i u^2 d_i, eq. (4).
    Z_uud: tuple[float, float, float, float] = (-3.4083, 3.4083, -3.4083, 3.4083)  # kg/(m rad) [T1]
    M_uud: tuple[float, float, float, float] = (-2.1744, 2.1744, -2.1744, 2.1744)  # kg/rad [T1]

    # Actuator limits (Remark 1).
    thrust_max: float = 6.48  # N, X_T bar [T1]
    fin_max: float = 30.0 * _DEG  # rad, delta bar [T1]; REMUS stalls near 13.6 deg [E10]

    # Reading of f_q: False divides every term by (I_yy - M_qdot), True keeps the printed
    # parentheses, which leave the hydrodynamic moments undivided [E2].
    fq_as_printed: bool = False

    @classmethod
    def as_printed(cls) -> VehicleParams:
        """Table 1 and eq. (3) exactly as printed: x_b = -0.611 m and the printed f_q [E1, E2]."""
        return cls(x_b=-0.611, fq_as_printed=True)

    # Derived quantities: the paper's g-terms of eq. (3).
    @property
    def m_u(self) -> float:
        """Surge inertia m - X_udot, kg."""
        return self.m - self.X_udot

    @property
    def m_w(self) -> float:
        """Heave inertia m - Z_wdot, kg."""
        return self.m - self.Z_wdot

    @property
    def I_q(self) -> float:
        """Pitch inertia I_yy - M_qdot, kg m^2."""
        return self.I_yy - self.M_qdot

    @property
    def Z_fins(self) -> np.ndarray:
        """Heave-force row of eq. (4), kg/(m rad)."""
        return np.asarray(self.Z_uud, dtype=float)

    @property
    def M_fins(self) -> np.ndarray:
        """Pitch-moment row of eq. (4), kg/rad."""
        return np.asarray(self.M_uud, dtype=float)


@dataclasses.dataclass(frozen=True)
class LateralParams:
    """Sway, roll and yaw coefficients of REMUS-100 for the 6-DOF model [P, docs/vehicle.md]."""

    I_xx: float = 0.177  # kg m^2 [P]
    I_zz: float = 3.45  # kg m^2 [P]
    Y_vv: float = -1310.0  # kg/m, Y_v|v| [P]
    Y_uv: float = -28.6  # kg/m [P]
    Y_vdot: float = -35.5  # kg [P]
    Y_rdot: float = 1.93  # kg m/rad [P]
    Y_ur: float = 5.22  # kg/rad [P]
    Y_rr: float = 0.632  # kg m/rad^2, Y_r|r|, by axisymmetry with Z_q|q| [docs/vehicle.md]
    N_vv: float = -3.18  # kg, N_v|v| [P]
    N_rr: float = -94.0  # kg m^2/rad^2, N_r|r| [P]
    N_uv: float = -24.0  # kg [P]
    N_rdot: float = -4.88  # kg m^2/rad [P]
    N_ur: float = -2.0  # kg m/rad [P]
    N_vdot: float = 1.93  # kg m, by axisymmetry with M_wdot [docs/vehicle.md]
    K_pp: float = -0.130  # kg m^2/rad^2, K_p|p| [P]
    K_pdot: float = -0.0704  # kg m^2/rad [P]
    X_vr: float = 35.5  # kg/rad, by axisymmetry with X_wq (= -Y_vdot) [P]
    X_rr: float = -1.93  # kg m/rad^2, by axisymmetry with X_qq [P]
    prop_roll_torque: float = -0.543  # N m, propeller reaction at full thrust [P]


@dataclasses.dataclass(frozen=True)
class FinGeometry:
    """Lift of the four X fins and where it acts [docs/vehicle.md, P]: the force model's geometry.

    The hydrodynamics and the allocation use these; the fins' mechanical bodies (hinge posts,
    axes, mass, inertia) are in models/xauv.xml, and tests/vehicle/test_model.py holds the two
    consistent.

    Fin i sits at roll angle phi_i measured from +y (starboard) toward +z (down); its normal force
    for a deflection delta_i is k u^2 delta_i sigma_i t_i with t = (0, sin phi, -cos phi), applied at
    (x_hinge, r_cp e_r). This numbering and these hinge signs reproduce Table 1's signs.
    """

    x_hinge: float = -0.638  # m, hinge post, aft of CB [P]
    r_cp: float = 0.086  # m, radius of the area centroid (the roll arm) [P]
    phi: tuple[float, float, float, float] = (45 * _DEG, 135 * _DEG, 225 * _DEG, 315 * _DEG)  # rad
    sigma: tuple[int, int, int, int] = (1, 1, -1, -1)  # hinge direction signs [docs/vehicle.md]
    # Per-fin normal-force coefficient, kg/(m rad): the stern-plane pair value 9.64 halved [P];
    # its 45-deg projection 4.82 cos 45 = 3.408 is Table 1's Z_uud.
    k_lift: float = 4.82

    def tangent(self, i: int) -> np.ndarray:
        """Unit direction of fin i's force for positive deflection (paper body frame), i in 0..3."""
        p = self.phi[i]
        return self.sigma[i] * np.array([0.0, math.sin(p), -math.cos(p)])

    def radial(self, i: int) -> np.ndarray:
        """Outward radial unit vector of fin i (paper body frame), i in 0..3."""
        p = self.phi[i]
        return np.array([0.0, math.cos(p), math.sin(p)])


@dataclasses.dataclass(frozen=True)
class HullGeometry:
    """Myring profile of the REMUS-100 hull, Prestero Table 2.1 [P]."""

    a: float = 0.191  # m, nose length
    a_offset: float = 0.0165  # m
    b: float = 0.654  # m, parallel mid-body length
    c: float = 0.541  # m, tail length
    c_offset: float = 0.0368  # m
    n: float = 2.0  # nose exponent
    theta_tail: float = 0.436  # rad, tail half-angle
    d: float = 0.191  # m, maximum diameter
    x_nose: float = 0.611  # m, nose tip in the CB-origin frame [P]

    @property
    def length(self) -> float:
        """Overall length, m (about 1.33)."""
        return self.a + self.b + self.c - self.a_offset - self.c_offset

    def radius(self, s: np.ndarray) -> np.ndarray:
        """Hull radius at distance s aft of the nose tip, m (Myring 1976, as in Prestero eq. 2.1-2.2)."""
        s = np.asarray(s, dtype=float)
        xs = s + self.a_offset  # Myring's coordinate starts a_offset ahead of the tip
        r_nose = (
            0.5 * self.d * np.power(np.clip(1.0 - ((xs - self.a) / self.a) ** 2, 0.0, None), 1.0 / self.n)
        )
        lf = self.a + self.b
        xt = xs - lf
        t = self.theta_tail
        r_tail = (
            0.5 * self.d
            - (3.0 * self.d / (2.0 * self.c**2) - math.tan(t) / self.c) * xt**2
            + (self.d / self.c**3 - math.tan(t) / self.c**2) * xt**3
        )
        r = np.where(xs < self.a, r_nose, np.where(xs <= lf, 0.5 * self.d, r_tail))
        return np.clip(r, 0.0, None)
