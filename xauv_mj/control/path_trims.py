"""The inverted trim scheduled on the path angle: references that follow the sinusoid (beyond the paper).

The paper's sinusoid climbs and descends at up to atan(a omega / U) = 5.7 deg, and the trim moves
with the path angle: fins 1:+15 2:-15 deg inverted at 1 m/s roll 1.94 deg (virtual frame) level and
2.52 deg on the 5.7 deg descent. A single free fin more absorbs that difference; with two free
fins (:mod:`xauv_mj.control.roll_steering`) roll and yaw are tied and a roll held 0.6 deg off the
path's trim is a yaw moment of 0.3 N m: measured on that pair, held at the level trim's roll, the
steering's offset followed the path angle (+0.76 deg descending, -0.43 climbing) and the lateral
deviation swung +-0.19 m with it. :class:`PathTrims` solves the inverted trim at a few path angles
over the path's range once, and interpolates the roll, crab and fins at the path angle of the
reference at time t.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from xauv_mj.control.trim_references import TrimReferences
from xauv_mj.vehicle import inverted_frame
from xauv_mj.vehicle.trim import Trim, TrimSolver

N_ANGLES = 5  # trims solved over the path's range of angles (linear interpolation between them)
HORIZON = 100.0  # s, the path is sampled over this time (1 s steps) for its range of angles


def path_angle(trajectory, t: float) -> float:
    """The descent angle (rad) of ``trajectory`` at time t (s): atan2(z', x'), z down."""
    _, _, x_dot, z_dot, _, _ = trajectory.derivatives(t)
    return math.atan2(z_dot, x_dot)


class PathTrims:
    """The virtual frame's inverted-trim references of ``stuck_fins`` {fin: rad} (real frame) at
    ``speed`` (m/s), interpolated on the path angle of ``trajectory``."""

    def __init__(
        self, stuck_fins: Mapping[int, float], speed: float, trajectory, solver: TrimSolver | None = None
    ):
        solver = TrimSolver() if solver is None else solver
        self.trajectory = trajectory
        top = max(abs(path_angle(trajectory, t)) for t in np.arange(0.0, HORIZON + 1e-9, 1.0))
        angles, rows = [], []
        for gamma in np.linspace(-top, top, N_ANGLES) if top > 0.0 else [0.0]:
            result = solver.solve(stuck_fins, speed, path_angle=float(gamma), branch="inverted")
            if isinstance(result, Trim):  # an angle without a trim is left out: the nearest one holds
                roll, _, heading = inverted_frame.attitude(result.roll, result.pitch, result.heading)
                angles.append(float(gamma))
                rows.append([roll, heading, *inverted_frame.fins(result.fins)])
        if not angles:
            raise ValueError(f"no inverted trim of {dict(stuck_fins)!r} at {speed!r} m/s along the path")
        self.angles, self.table = np.array(angles), np.array(rows)

    def at(self, t: float) -> TrimReferences:
        """The interpolated references at time t (s)."""
        gamma = path_angle(self.trajectory, t)
        roll, heading, *fins = (float(np.interp(gamma, self.angles, col)) for col in self.table.T)
        return TrimReferences(
            roll, heading, True, f"inverted trim at path angle {math.degrees(gamma):+.2f} deg", tuple(fins)
        )
