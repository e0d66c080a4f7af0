"""Horizontal-plane and roll stabiliser for the 6-DOF plant: an extension beyond the paper.

The paper controls the vertical plane only (surge, heave, pitch). On the 6-DOF plant the
propeller's roll torque, roll-pitch coupling and any stuck fin produce roll and yaw moments that
nothing opposes: heading drifts and tracking is lost. This module adds

- heading guidance toward the vertical plane y = 0 of the path (every reference of this project
  lies in the x-z plane, so the path heading is 0): psi_d = -atan(y / Delta_h), a LOS law on the
  lateral deviation y, the horizontal counterpart of eq. (12);
- a yaw-moment law N_d = -k_psi e_psi - k_r r - k_ipsi int(e_psi), e_psi = wrap(psi - psi_d);
- a roll-moment law K_d = -k_phi phi - k_p p - k_iphi int(phi);
- optionally (``LateralGains.ilos_gain`` sigma > 0) the integral LOS of Borhaug, Pavlov and
  Pettersen (2008; Fossen, Handbook of Marine Craft Hydrodynamics and Motion Control, 2011,
  eqs. 10.77-10.78): psi_d = -atan((y + sigma y_int) / Delta_h) with y_int' = Delta_h y /
  ((y + sigma y_int)^2 + Delta_h^2). A current across the path needs a crab angle; the plain LOS
  gets it only from a steady deviation y = Delta_h tan(crab), the integral supplies it at y = 0.

:meth:`LateralHold.set_references` shifts both: roll phi - phi_r, and psi_d = psi_o - atan(y /
Delta_h) with a crab angle psi_o (the trim's, :mod:`xauv_mj.control.six_dof.trim_references`); 0 and 0 by
default.

They read only the position's y, heading psi, roll phi and the gyro rates p, r: no linear
velocity (the spirit of Assumption 3). The demands are allocated together with the paper's pitch
demand tau_qd by :class:`xauv_mj.control.paper.allocation.ThreeAxisFinAllocator`.

Discretisation as in :mod:`xauv_mj.control.paper.controllers`: integrals advance by explicit Euler over
h = t_k - t_(k-1) with the previous step's error (zero-order hold).
"""

from __future__ import annotations

import dataclasses
import math

from xauv_mj.control.paper.guidance import wrap_angle
from xauv_mj.control.paper.laws import saturate
from xauv_mj.errors import check_finite
from xauv_mj.vehicle.params import LateralParams, VehicleParams

_LAT = LateralParams()
_VEH = VehicleParams()
# Moments of inertia including added inertia, kg m^2 (docs/vehicle.md, Prestero):
YAW_INERTIA = _LAT.I_zz - _LAT.N_rdot  # 3.45 + 4.88 = 8.33
ROLL_INERTIA = _LAT.I_xx - _LAT.K_pdot  # 0.177 + 0.0704 = 0.247
# Hydrostatic roll stiffness W z_g, N m/rad: the CG 0.0196 m below the CB (docs/vehicle.md).
ROLL_STIFFNESS = _VEH.W * _VEH.z_g  # 299 x 0.0196 = 5.86
# Design values behind the default gains (see LateralGains).
_OMEGA_PSI = 1.0  # rad/s, heading-loop bandwidth (triple pole)
_ZETA_PHI = 0.7  # roll damping ratio at the hydrostatic natural frequency
_T_PHI = 5.0  # s, roll integral time
_U_DESIGN = 1.0  # m/s, the paper's cruise speed U_d


def design_gains(
    omega_psi: float = _OMEGA_PSI,
    zeta_phi: float = _ZETA_PHI,
    T_phi: float = _T_PHI,
    U: float = _U_DESIGN,
    yaw_inertia: float = YAW_INERTIA,
    roll_inertia: float = ROLL_INERTIA,
    roll_stiffness: float = ROLL_STIFFNESS,
) -> dict[str, float]:
    """Pole placement of :class:`LateralGains` from the yaw bandwidth omega_psi (rad/s), the roll
    damping ratio zeta_phi and integral time T_phi (s); U (m/s) sets Delta_h = 6 U / omega_psi."""
    for name, value in locals().items():
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be positive and finite, got {value!r}")
    w, J = omega_psi, yaw_inertia
    omega_0 = math.sqrt(roll_stiffness / roll_inertia)  # hydrostatic roll frequency
    return dict(
        lateral_lookahead=6.0 * U / w,
        k_psi=3.0 * J * w * w,
        k_r=3.0 * J * w,
        k_ipsi=J * w**3,
        k_phi=0.0,
        k_p=2.0 * zeta_phi * omega_0 * roll_inertia,
        k_iphi=roll_stiffness / T_phi,
    )


_DESIGN = design_gains()


@dataclasses.dataclass(frozen=True)
class LateralGains:
    """Gains of the lateral guidance and the yaw and roll laws (not in the paper).

    Chosen by pole placement on the rigid-body-plus-added-inertia models, ignoring the small
    hydrodynamic damping (N_ur u = -2 N m s/rad against J_z = 8.33 kg m^2); the defaults are
    :func:`design_gains` at the design values below:

    - yaw: J_z psi'' = N with the PID law puts a triple pole at -omega_psi:
      k_r = 3 J_z omega, k_psi = 3 J_z omega^2, k_ipsi = J_z omega^3, omega_psi = 1 rad/s (the
      heading settles in about 6 s). Measured on the 6-DOF nominal run (pitch-first weights, no
      demand limit): omega_psi = 0.5 leaves a lightly damped lateral oscillation (+-9 deg,
      +-0.4 m after 50 s), 1.0 damps it (0.2 deg, 7 mm), 1.5 changes little more. Large heading
      errors ask for more than the fins have; the allocator's demand limit keeps that from
      overriding its priorities.
    - lateral LOS: y' ~ U psi and psi -> -y / Delta_h give a time constant Delta_h / U; Delta_h =
      6 U / omega_psi with U = 1 m/s keeps it six times slower than the heading loop (same runs:
      Delta_h = 4 m and 8 m left 0.6 and 0.2 deg of heading after 50 s, 6 m 0.2 deg).
    - roll: hydrostatics already give J_x phi'' + W z_g phi = K with omega_0 = sqrt(W z_g / J_x) =
      4.9 rad/s but almost no damping (only K_p|p|); the law adds damping ratio zeta_phi = 0.7 at
      omega_0 (k_p = 2 zeta omega_0 J_x), no extra stiffness (k_phi = 0: the weak roll column,
      0.83 N m/rad at u = 1 m/s, cannot afford it), and an integral k_iphi = W z_g / T_phi with
      T_phi = 5 s that trims the propeller's roll torque (0.543 N m at full thrust).
    - integral clamps (anti-windup): yaw 2 N m (above a 30 deg fin's unbalanced 1.1 N m at
      u = 1 m/s), roll 0.6 N m (the propeller torque at full thrust, plus margin).
    """

    lateral_lookahead: float = _DESIGN["lateral_lookahead"]  # m, lateral LOS look-ahead Delta_h (6 m)
    k_psi: float = _DESIGN["k_psi"]  # N m/rad, heading error (25.0)
    k_r: float = _DESIGN["k_r"]  # N m s/rad, yaw rate (25.0)
    k_ipsi: float = _DESIGN["k_ipsi"]  # N m/(rad s), heading-error integral (8.33)
    k_phi: float = _DESIGN["k_phi"]  # N m/rad, roll angle (beyond the hydrostatic W z_g)
    k_p: float = _DESIGN["k_p"]  # N m s/rad, roll rate (1.69)
    k_iphi: float = _DESIGN["k_iphi"]  # N m/(rad s), roll-angle integral (1.17)
    ilos_gain: float = 0.0  # 1/s, sigma of the integral LOS (0: the plain LOS; docs/real_conditions.md)
    yaw_integral_max: float = 2.0  # N m, clamp on |k_ipsi int(e_psi)|
    roll_integral_max: float = 0.6  # N m, clamp on |k_iphi int(phi)|

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise ValueError(f"LateralGains.{f.name} must be a finite number >= 0, got {v!r}")
        if self.lateral_lookahead <= 0.0:
            raise ValueError(
                f"LateralGains.lateral_lookahead must be positive (m), got {self.lateral_lookahead!r}"
            )


class LateralHold:
    """Heading-to-path and roll stabiliser: (y, psi, phi, p, r) -> (K_d, N_d) (not in the paper).

    Parameters
    ----------
    gains : LateralGains
    """

    def __init__(self, gains: LateralGains = LateralGains()):
        if not isinstance(gains, LateralGains):
            raise ValueError(f"gains must be a LateralGains, got {gains!r}")
        self.gains = gains
        g = gains
        self._ipsi_max = g.yaw_integral_max / g.k_ipsi if g.k_ipsi > 0.0 else 0.0  # rad s
        self._iphi_max = g.roll_integral_max / g.k_iphi if g.k_iphi > 0.0 else 0.0
        self.set_references(0.0, 0.0)
        self.set_initial_demands(0.0, 0.0)
        self.reset(0.0)

    def set_references(self, roll: float, heading: float) -> None:
        """Hold roll ``roll`` (rad) instead of level and fly ``heading`` (rad) off the LOS heading
        (a crab angle), e.g. a trim's (:mod:`xauv_mj.control.six_dof.trim_references`); 0, 0 by default."""
        check_finite("roll reference", roll)
        check_finite("heading offset", heading)
        self.roll_ref, self.heading_offset = float(roll), float(heading)

    def set_initial_demands(self, roll_moment: float, yaw_moment: float) -> None:
        """Start the integrals, at every :meth:`reset`, where they ask ``roll_moment`` and
        ``yaw_moment`` (N m, within the clamps): a known start's steady moments, e.g. a trim's
        (:mod:`xauv_mj.control.six_dof.inverted_flight`); 0, 0 (zero integrals) by default."""
        g = self.gains
        for name, value, gain in (("roll", roll_moment, g.k_iphi), ("yaw", yaw_moment, g.k_ipsi)):
            check_finite(f"initial {name} moment", value)
            if value != 0.0 and gain == 0.0:
                raise ValueError(f"an initial {name} moment of {value!r} N m needs its integral gain > 0")
        self._I_phi0 = saturate(-roll_moment / g.k_iphi, self._iphi_max) if roll_moment else 0.0
        self._I_psi0 = saturate(-yaw_moment / g.k_ipsi, self._ipsi_max) if yaw_moment else 0.0

    def reset(self, t: float) -> None:
        """Start at time t (s) with the integrals of :meth:`set_initial_demands` (default zero)."""
        self._t_prev = float(t)
        self._first = True
        self.I_psi = self._I_psi0
        self.I_phi = self._I_phi0
        self.y_int = 0.0  # m, the integral LOS state
        self._y_int_rate = 0.0
        self._e_psi = 0.0
        self._phi = 0.0
        self.psi_d = 0.0
        self.K_d = 0.0
        self.N_d = 0.0

    def step(self, t: float, y: float, psi: float, phi: float, p: float, r: float) -> tuple[float, float]:
        """Roll and yaw moment demands (K_d, N_d), N m, at time t (s) from y (m), psi, phi (rad), p, r (rad/s)."""
        for name, value in (("t", t), ("y", y), ("psi", psi), ("phi", phi), ("p", p), ("r", r)):
            check_finite(f"lateral measurement {name}", value)
        g = self.gains
        h = t - self._t_prev
        if h < 0.0:
            raise ValueError(f"t = {t!r} is earlier than the previous step's {self._t_prev!r}")
        if not self._first and h > 0.0:  # explicit Euler with the previous step's errors, clamped
            self.I_psi = saturate(self.I_psi + h * self._e_psi, self._ipsi_max)
            self.I_phi = saturate(self.I_phi + h * self._phi, self._iphi_max)
            self.y_int += h * self._y_int_rate
        delta = g.lateral_lookahead
        y_los = y + g.ilos_gain * self.y_int  # y itself with the plain LOS (ilos_gain 0)
        psi_d = self.heading_offset - math.atan(y_los / delta)
        self._y_int_rate = delta * y / (y_los * y_los + delta * delta) if g.ilos_gain > 0.0 else 0.0
        e_psi = wrap_angle(psi - psi_d)
        e_phi = phi - self.roll_ref
        N_d = -g.k_psi * e_psi - g.k_r * r - g.k_ipsi * self.I_psi
        K_d = -g.k_phi * e_phi - g.k_p * p - g.k_iphi * self.I_phi
        self._first = False
        self._t_prev = t
        self._e_psi, self._phi = e_psi, e_phi
        self.psi_d, self.K_d, self.N_d = psi_d, K_d, N_d
        return K_d, N_d

    def diagnostics(self) -> dict[str, float]:
        """The last step's desired heading (rad), moment demands (N m) and integrals."""
        return {
            "psi_d": self.psi_d,
            "K_d": self.K_d,
            "N_d": self.N_d,
            "I_psi": self.I_psi,
            "I_phi": self.I_phi,
            "y_int": self.y_int,
        }
