"""The inverted trim scheduled on the path angle: references that follow the sinusoid (beyond the paper).

The paper's sinusoid climbs and descends at up to atan(a omega / U) = 5.7 deg, and the trim moves
with the path angle: fins 1:+15 2:-15 deg inverted at 1 m/s roll 1.94 deg (virtual frame) level and
2.52 deg on the 5.7 deg descent. A single free fin more absorbs that difference; with two free
fins (:mod:`xauv_mj.control.six_dof.roll_steering`) roll and yaw are tied and a roll held 0.6 deg off the
path's trim is a yaw moment of 0.3 N m: measured on that pair, held at the level trim's roll, the
steering's offset followed the path angle (+0.76 deg descending, -0.43 climbing) and the lateral
deviation swung +-0.19 m with it. :class:`PathTrims` solves the trim at a few path angles over
the path's range once, and interpolates the roll, crab and fins at the path angle of the
reference at time t.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from xauv_mj.control.six_dof.trim_references import TrimReferences

N_ANGLES = 5  # trims solved over the path's range of angles (linear interpolation between them)
HORIZON = 100.0  # s, the path is sampled over this time (1 s steps) for its range of angles


def path_angle(trajectory, t: float) -> float:
    """The descent angle (rad) of ``trajectory`` at time t (s): atan2(z', x'), z down."""
    _, _, x_dot, z_dot, _, _ = trajectory.derivatives(t)
    return math.atan2(z_dot, x_dot)


def schedule_angles(trajectory) -> np.ndarray:
    """The :data:`N_ANGLES` path angles (rad) a trim schedule is solved at: evenly over the range
    ``trajectory`` sweeps in its first :data:`HORIZON` s (only 0 on a path of constant angle 0)."""
    top = max(abs(path_angle(trajectory, t)) for t in np.arange(0.0, HORIZON + 1e-9, 1.0))
    return np.linspace(-top, top, N_ANGLES) if top > 0.0 else np.zeros(1)


def interpolated(angles: np.ndarray, table: np.ndarray, gamma: float) -> np.ndarray:
    """The rows of ``table`` (one per entry of ``angles``) linearly interpolated at ``gamma``; held
    at the end rows beyond them."""
    return np.array([np.interp(gamma, angles, column) for column in table.T])


class PathTrims:
    """Trim references interpolated on the path angle of ``trajectory``: ``references(gamma)``
    (a :class:`~xauv_mj.control.six_dof.trim_references.TrimReferences`, e.g. the inverted trim's in the
    virtual frame, :func:`xauv_mj.control.six_dof.inverted_flight.inverted_references`) solved once at
    :data:`N_ANGLES` path angles gamma (rad, descending positive) over the path's range."""

    def __init__(self, references: Callable[[float], TrimReferences], trajectory):
        self.trajectory = trajectory
        angles, rows = [], []
        for gamma in schedule_angles(trajectory):
            refs = references(float(gamma))
            if refs.fins is not None:  # an angle without a trim is left out: the nearest one holds
                angles.append(float(gamma))
                rows.append([refs.roll, refs.heading, *refs.fins])
        if not angles:
            raise ValueError(f"no trim along the path: {refs.summary}")
        self.angles, self.table = np.array(angles), np.array(rows)

    def at(self, t: float) -> TrimReferences:
        """The interpolated references at time t (s)."""
        gamma = path_angle(self.trajectory, t)
        roll, heading, *fins = interpolated(self.angles, self.table, gamma).tolist()
        return TrimReferences(
            roll, heading, True, f"trim at path angle {math.degrees(gamma):+.2f} deg", tuple(fins)
        )
