"""Roll steering: the third moment of a vehicle flying inverted on two free fins (beyond the paper).

Two free fins span only a plane of the (K, M, N) moments: the columns of
:func:`~xauv_mj.control.paper.allocation.fin_moment_matrix` are (-a, -b, -b), (-a, b, -b), (a, -b, -b),
(a, b, -b) times u^2 (a = 0.41, b = 2.17 N m s^2/(m^2 rad)), so two adjacent free fins tie the roll
moment to the yaw moment (free 1, 2 or 3, 4: K = +-(a / b) N, M free) or to the pitch moment
(free 1, 4 or 2, 3: K = +-(a / b) M, N free), and two diagonal ones tie M to N (K free). Rolled over
the roll is unstable (the CG above the CB, a pole at sqrt(W z_g / J_x) = 4.9 rad/s) and so is the
pitch: the allocator must meet both, and with three axes asked of two fins it gives the third up.
Measured (docs/six_dof.md): fins 1:+15 2:-15 deg, the yaw demand grows from 0.07 to
5.2 N m in 2 s while the fins hold roll and pitch, and the roll goes at 2.5 s.

The roll angle is the third actuator. In the virtual upright frame of
:mod:`xauv_mj.vehicle.inverted_frame` the hydrostatic roll moment is +W z_g phi (destabilising), so
a roll held at phi needs the fins' K = -W z_g phi in steady state, and with the yaw tied the fins
give N = c K = -c W z_g phi (c = N / K along the tie, +-b / a = +-5.2): 31 N m/rad, 0.54 N m per
deg. :class:`RollSteering` turns the hold's yaw demand N_d into a roll reference offset from the
trim's, phi_r = phi_trim - (N_d - N_trim) / (c W z_g), clipped to a share of what the free fins'
margin holds, and the allocator is asked only for roll and pitch (w_N = 0). The roll loop
(4.9 rad/s) carries it to the yaw with a right-half-plane zero at sqrt(W z_g / J_x): the heading
loop runs a decade slower (control/six_dof/inverted_flight.py, STEERED_LATERAL_GAINS).

Not steered: with the pitch tied to the roll (free 1, 4 or 2, 3) the same offset driven by the
paper's pitch demand tau_qd was measured to fall back upright within 1.4-4.3 s (fins 1:+15 4:-15
and 2:-15 3:+15 deg, filtered or not; unsteered the pitch goes first, after 4.2-8.6 s): the pitch
law, made for a moment it gets at once, does not pass through the roll loop; those pairs are
flown by the LQG of :mod:`xauv_mj.control.six_dof.tied_pitch` instead. Two diagonal free fins (K free, M and N tied) leave nothing for the roll angle to steer.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from xauv_mj.control.paper.allocation import fin_moment_matrix
from xauv_mj.control.six_dof.lateral import ROLL_STIFFNESS
from xauv_mj.errors import N_FINS, check_stuck_fins
from xauv_mj.vehicle.params import VehicleParams

AXES = ("K", "M", "N")
# The share of the free fins' margin the offset may take; the rest is the roll loop's. Measured
# (fins 1:+15 2:-15 deg, 100 s, heading loop 0.5 rad/s): 0.5 tracks within 1.4 cm, the whole
# margin (1.0) falls back upright (docs/six_dof.md).
OFFSET_SHARE = 0.5
# s, the low-pass on the offset, by the sign of the tie c. Measured (100 s, mean error over
# 50-100 s): fins 3:+15 4:-15 deg (c < 0) unfiltered settle into a 2 s roll-yaw limit cycle at
# the offset's clip and fall back after 13 s, with 0.5 / 1 s after 4 / 14 s, with 2 s they track
# within 2.2 cm; fins 1:+15 2:-15 deg (c > 0) track within 1.4 cm unfiltered and fall back with
# 0.5-3 s (after 8-16 s). So the plant's roll-yaw coupling is not mirror-symmetric in c (a
# candidate, not verified: phi' = p + r cos(phi) tan(theta) + ..., nose-down, gives the loop
# roll -> K -> N = c K -> r -> roll the sign of c tan theta).
FILTER_TIME = {1.0: 0.0, -1.0: 2.0}


def tie(stuck_fins: Mapping[int, float], B: np.ndarray | None = None) -> tuple[str, float] | None:
    """(the axis tied to roll, "N" or "M", and c = Y / K along the tie) of two free fins, or None
    (fewer or more than two free fins, or two diagonal ones: K free, M and N tied).

    The free fins' columns B_f (3 x 2) span a plane; where the K row and the Y row of B_f are
    parallel, Y = c K for every fin command and the third axis is met directly. The same holds in
    the real and the virtual frame (:func:`~xauv_mj.vehicle.inverted_frame.stuck_fins` maps
    adjacent fins to adjacent fins)."""
    B = fin_moment_matrix() if B is None else np.asarray(B, dtype=float)
    free = [i for i in range(N_FINS) if i + 1 not in stuck_fins]
    if len(free) != 2:
        return None
    Bf = B[:, free]
    K = Bf[0]
    for name in ("N", "M"):
        y = AXES.index(name)
        if abs(np.linalg.det(Bf[[0, y], :])) <= 1e-9 * np.abs(Bf).max() ** 2 and K @ K > 0.0:
            return name, float(Bf[y] @ K / (K @ K))
    return None


def steerable(stuck_fins: Mapping[int, float]) -> bool:
    """Whether :class:`RollSteering` flies ``stuck_fins`` {fin: rad or deg} inverted: two stuck
    fins that leave the yaw tied to the roll (fins 1, 2 or 3, 4 stuck)."""
    found = tie(stuck_fins)
    return found is not None and found[0] == "N"


class RollSteering:
    """The roll reference of a vehicle flying inverted on two free fins (virtual upright frame).

    Parameters
    ----------
    stuck_fins : the virtual frame's stuck set {fin: rad} (two fins).
    speed : the path speed (m/s) that scales the fins' moments.
    fin_max : the fin limit (rad), default ``VehicleParams().fin_max``.
    stiffness : W z_g (N m/rad), the hydrostatic roll moment per radian (destabilising here).
    """

    def __init__(
        self,
        stuck_fins: Mapping[int, float],
        speed: float,
        fin_max: float | None = None,
        stiffness: float = ROLL_STIFFNESS,
    ):
        self.fin_max = VehicleParams().fin_max if fin_max is None else float(fin_max)
        self.stuck = check_stuck_fins(stuck_fins, self.fin_max)
        self.B = fin_moment_matrix()
        found = tie(self.stuck, self.B)
        if found is None or found[0] != "N":
            raise ValueError(
                f"stuck fins {dict(stuck_fins)!r} do not tie the yaw to the roll: nothing to steer"
            )
        self.axis, self.c = AXES.index("N"), found[1]
        self.speed, self.stiffness = float(speed), float(stiffness)
        self.free = [i for i in range(N_FINS) if i + 1 not in self.stuck]
        self.reset(0.0)

    def weights(self, base) -> tuple[float, float, float]:
        """The allocator's (w_K, w_M, w_N): ``base`` with the tied axis's weight 0 (the fins give
        it only through the roll)."""
        w = [float(v) for v in base]
        w[self.axis] = 0.0
        return tuple(w)

    def max_offset(self, trim_fins) -> float:
        """The largest roll offset (rad) the free fins hold about ``trim_fins``: OFFSET_SHARE of
        their margin to the limit times their roll moment, against W z_g."""
        free = np.asarray(trim_fins, dtype=float)[self.free]
        margin = max(self.fin_max - float(np.abs(free).max()), 0.0)
        roll_moment = self.speed**2 * float(np.abs(self.B[0, self.free]).sum()) * margin
        return OFFSET_SHARE * roll_moment / self.stiffness

    def reset(self, t: float) -> None:
        """Start at time t (s) with no offset."""
        self.offset, self._filtered, self._t = 0.0, 0.0, float(t)

    def offset_for(self, t: float, demand: float, trim_fins) -> float:
        """The roll reference offset (rad) from the trim's at time t (s) that gives the tied axis
        ``demand`` (N m) in steady state: -(Y_d - Y_trim) / (c W z_g), low-passed over
        FILTER_TIME, clipped to :meth:`max_offset`."""
        Y_trim = self.speed**2 * float(self.B[self.axis] @ np.asarray(trim_fins, dtype=float))
        target = -(demand - Y_trim) / (self.c * self.stiffness)
        h, self._t = max(t - self._t, 0.0), float(t)
        tau = FILTER_TIME[math.copysign(1.0, self.c)]
        a = h / (tau + h) if tau > 0.0 else 1.0
        self._filtered += a * (target - self._filtered)
        limit = self.max_offset(trim_fins)
        self.offset = float(np.clip(self._filtered, -limit, limit))
        return self.offset
