"""Roll and heading references and allocation priorities from the 6-DOF trim (beyond the paper).

With a fin stuck, the vehicle's steady state is generally not level: the trim of
:mod:`xauv_mj.vehicle.trim` lets the hydrostatic roll stiffness W z_g absorb a roll moment and a
crab absorb a yaw moment. The lateral hold of :mod:`xauv_mj.control.six_dof.lateral` holds roll 0 and
heading on the line of sight by default, which spends fin travel fighting the hydrostatics; here
its references come from the trim at the path's speed instead, so that the three free fins settle
at the trim's max-margin angles. The paper's vertical-plane laws are unchanged.

The allocator's effort term is centred on the trim's fins (:class:`TrimCentredAllocator`) so that
it vanishes at the steady state instead of pulling every fin toward zero.

Where no upright trim exists some equation must stay unbalanced, and the references stay level and
on the line of sight (today's hold); an inverted trim is flown by
:mod:`xauv_mj.control.six_dof.inverted_flight`, launched rolled over. The alternative tried, pitch-first weights (w_K, w_M, w_N) =
(0.2, 4, 1), holds depth and pitch (case 5 on the 6-DOF plant, 100 s: 27 cm vertical-plane mean
error against 4.95 m) but leaves the yaw moment unbalanced, and the vehicle turns off the path:
23 m of lateral deviation and a 13 m mean position error, against 4.95 m with the default weights
(docs/six_dof.md). There, :mod:`xauv_mj.control.six_dof.speed_bursts` is the opt-in graceful
degradation. On the near-margin misses with a level trim (fins 2:-5, 3:+5, 4:-5 deg) the fin limit
binds on the sinusoid's climb, where no trim exists; weights (0.2, 1, 1) and (0.2, 4, 1) were both
worse there than the default (docs/six_dof.md).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from xauv_mj.control.paper.allocation import ThreeAxisFinAllocator
from xauv_mj.vehicle.trim import Trim, TrimSolver


@dataclasses.dataclass(frozen=True)
class TrimReferences:
    """What the 6-DOF fault-tolerant controller takes from the trim map."""

    roll: float  # rad, steady roll reference
    heading: float  # rad, heading offset from the line of sight (crab)
    feasible: bool  # whether a trim exists at the speed
    summary: str  # the trim or its binding constraint, one line
    fins: tuple[float, float, float, float] | None = None  # rad, the trim's fins (None: no trim)


def trim_references(
    stuck_fins: Mapping[int, float] | None, speed: float, solver: TrimSolver | None = None
) -> TrimReferences:
    """The references of ``stuck_fins`` {fin: rad} at ``speed`` (m/s): the straight-and-level trim's
    roll, crab and fins where it exists, else level and on the line of sight."""
    result = (TrimSolver() if solver is None else solver).solve(stuck_fins, speed)
    if isinstance(result, Trim):
        return TrimReferences(result.roll, result.heading, True, result.summary(), result.fins)
    return TrimReferences(0.0, 0.0, False, result.summary())


class TrimCentredAllocator(ThreeAxisFinAllocator):
    """:class:`~xauv_mj.control.paper.allocation.ThreeAxisFinAllocator` whose effort term is measured
    from the trim's fins: min xi |W (u^2 B delta - tau_d)|^2 + w |delta - delta_trim|^2.

    The plain effort term w |delta|^2 pulls every free fin toward 0; at a trim with a fin near its
    limit that pull costs moment the integrators must win back, on a vehicle with little margin
    left. Centred on the trim, the effort term vanishes at the steady state. The QP's linear term
    gains -2 w delta_trim; P is unchanged.
    """

    def __init__(self, trim_fins, **kwargs):
        centre = np.array(trim_fins, dtype=float)
        if centre.shape != (4,) or not np.all(np.isfinite(centre)):
            raise ValueError(f"trim_fins must be 4 finite angles (rad), got {trim_fins!r}")
        self.trim_fins = centre  # before the base class fills its first QP
        super().__init__(**kwargs)

    def _fill_linear(self, tau_d: np.ndarray, u: float) -> None:
        super()._fill_linear(tau_d, u)
        self._c -= 2.0 * self.weight_effort * self.trim_fins
