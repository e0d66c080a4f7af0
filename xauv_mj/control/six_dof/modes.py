"""Which 6-DOF flight mode a set of fins stuck at launch can fly, read off the trim map (beyond the paper).

The map's trim of a stuck set (:func:`map_trim`) is the upright one where it exists, else the
inverted one (:mod:`xauv_mj.vehicle.trim`). Along the paper's sinusoid the trim moves with the path
angle, so the map also solves it at :data:`SINUSOID_PHASES` and keeps the least fin margin
(:func:`path_margin`). :func:`choose_mode` turns that into a mode (docs/six_dof.md):

- an upright trim: the trim-scheduled controller (:mod:`xauv_mj.control.six_dof.trim_references`);
- only an inverted one: inverted flight (:mod:`xauv_mj.control.six_dof.inverted_flight`; two free
  fins that tie the pitch to the roll fly the LQG of :mod:`xauv_mj.control.six_dof.tied_pitch`),
  launched rolled over, entered level where the margin along the path is below
  :data:`LEVEL_ENTRY_MARGIN`. A pair flies it only where its two free fins can (the roll steers the
  yaw, or the LQG holds the pitch) and a trim exists at every phase of the path;
- neither, or an inverted trim the vehicle cannot launch into: degraded, the speed bursts of
  :mod:`xauv_mj.control.six_dof.speed_bursts` where a trim exists at the bursts' top speed, else the
  trim-scheduled controller (the plain hold where no trim exists).

Margins are in degrees, as the map reports them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

from xauv_mj.control.six_dof.roll_steering import steerable, tie
from xauv_mj.vehicle.trim import Infeasible, Trim, TrimNotConverged, TrimSolver, best_of

# deg of omega t: the path's extremes of angle (0: descending fastest, 180: climbing fastest) and
# of curvature (90, 270). Over the four misses of the first grid the least margin of twelve
# phases (every 30 deg) was at 180 deg in each, and these four phases hold it (docs/six_dof.md).
SINUSOID_PHASES = (0.0, 90.0, 180.0, 270.0)
# deg: inverted sets whose least fin margin along the sinusoid is below this are entered level.
# With the smooth entry the three singles below it (fins 1:+5, 2:-10, 4:-10 deg: 0.8, 3.5, 4.6
# deg) fell back upright within 4-7 s and the least that held had 5.8 (case 5); entered level
# they track within 5.1 mm (docs/six_dof.md).
LEVEL_ENTRY_MARGIN = 5.0
LEVEL_ENTRY_DURATION = 60.0  # s, inverted_flight.LEVEL_ENTRY_DURATION: the level entry's length
# (m/s, s): the speed bursts' swing and period. Of the swings tried on case 5 over 150 s (dU,
# period: mean error) 0.25, 15: 4.07 m; 0.25, 20: 1.96 m; 0.4, 10: 6.65 m; 0.4, 20: 1.33 m;
# 0.5, 20: 1.37 m; 0.6, 25: 1.81 m (docs/six_dof.md).
BURSTS = (0.4, 20.0)


def map_trim(solver: TrimSolver, stuck: Mapping[int, float], speed: float) -> Trim | Infeasible:
    """The map's trim of ``stuck`` {fin: rad} at ``speed`` (m/s): the upright one where it exists,
    else the inverted one (:func:`xauv_mj.vehicle.trim.best_of`: where neither, both binding
    constraints). Upright first, not by margin: inverted the vehicle is roll-unstable and needs a
    launch rolled over; whether a trim exists is the same either way."""
    upright = solver.solve(stuck, speed)
    if isinstance(upright, Trim):
        return upright
    try:
        inverted = solver.solve(stuck, speed, branch="inverted")
    except TrimNotConverged as e:  # said so: the upright verdict stands, the inverted one is open
        return dataclasses.replace(upright, detail=f"{upright.detail}; inverted: not converged ({e})")
    return best_of(upright, inverted)


def margin_deg(result: Trim | Infeasible | None) -> float:
    """Fin margin (deg) of a trim, -excess (deg) of a binding fin limit, NaN for another binding or none."""
    if isinstance(result, Trim):
        return math.degrees(result.fin_margin)
    if isinstance(result, Infeasible) and result.binding == "fin limit":
        return -result.excess
    return math.nan


def path_margin(
    solver: TrimSolver, stuck: Mapping[int, float], trajectory, branch: str
) -> tuple[float, float]:
    """(the least fin margin, deg, negative beyond the limit and NaN where a phase has no answer,
    and its phase, deg of omega t) of the trims of ``stuck`` {fin: rad} on ``branch`` along the
    sinusoid ``trajectory`` at :data:`SINUSOID_PHASES`."""
    margins = []
    for phase in SINUSOID_PHASES:
        point = trajectory.evaluate(math.radians(phase) / trajectory.omega)
        try:  # the path angle v_d is positive climbing; the solver's is positive descending
            result = solver.solve(stuck, point.U_d, point.v_d_dot, -point.v_d, branch=branch)
        except TrimNotConverged:
            result = None
        margins.append((margin_deg(result), phase))
    return min(margins, key=lambda m: (not math.isnan(m[0]), m[0]))


def flies_inverted(stuck: Mapping[int, float], feasible_along_path: bool) -> bool:
    """Whether a stuck set whose map trim is inverted is flown inverted: one stuck fin always; two
    only where the roll steers the yaw (:func:`~xauv_mj.control.six_dof.roll_steering.steerable`) or
    the LQG holds the pitch (pitch tied to the roll) and a trim exists at every phase of the path."""
    if len(stuck) == 1:
        return True
    tied = tie(stuck)
    return (
        len(stuck) == 2
        and feasible_along_path
        and (steerable(stuck) or (tied is not None and tied[0] == "M"))
    )


@dataclasses.dataclass(frozen=True)
class FlightMode:
    """A mode of the 6-DOF vehicle with stuck fins: a policy name of the registry, its options,
    whether it launches rolled over, and why the map chose it (one line)."""

    policy: str
    options: Mapping[str, Any]
    inverted: bool
    reason: str


def choose_mode(
    stuck: Mapping[int, float], trajectory, *, can_invert: bool = True, solver=None
) -> FlightMode:
    """The flight mode of ``stuck`` {fin: rad} on the sinusoid ``trajectory`` (see the module);
    ``can_invert`` False: the vehicle cannot be launched rolled over (it starts upright)."""
    solver = TrimSolver() if solver is None else solver
    speed = float(trajectory.evaluate(0.0).x_d_dot)
    result = map_trim(solver, stuck, speed)
    if isinstance(result, Trim) and result.branch == "upright":
        return FlightMode("trim_schedule", {}, False, f"upright trim at {speed:g} m/s")
    if isinstance(result, Trim):
        margin, _ = path_margin(solver, stuck, trajectory, "inverted")
        if can_invert and flies_inverted(stuck, margin >= 0.0):
            options = {"level_entry": LEVEL_ENTRY_DURATION} if margin < LEVEL_ENTRY_MARGIN else {}
            return FlightMode(
                "inverted",
                options,
                True,
                f"only an inverted trim at {speed:g} m/s ({margin:.1f} deg of margin along the path)",
            )
    return _degraded(solver, stuck, speed, result)


def _degraded(solver: TrimSolver, stuck, speed: float, result) -> FlightMode:
    """Speed bursts where an upright trim exists at their top speed, else the trim-scheduled hold."""
    why = (
        result.summary()
        if isinstance(result, Infeasible)
        else "the inverted trim cannot be flown from this launch"
    )
    top = speed + BURSTS[0]
    if isinstance(solver.solve(stuck, top), Trim):
        return FlightMode("speed_bursts", {}, False, f"degraded: {why}; an upright trim at {top:g} m/s")
    return FlightMode("trim_schedule", {}, False, f"degraded: {why}")
