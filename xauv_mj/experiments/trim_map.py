"""The trim map: which stuck-fin sets the 6-DOF vehicle can hold straight and level, and `xauv trim`.

For every single stuck fin (1-4, -30..30 deg in 5 deg steps) and every pair on a coarser grid, at
the paper's speed and at 0.75, 1.25 and 1.5 m/s, :func:`trim_map` asks
:class:`xauv_mj.vehicle.trim.TrimSolver` for the straight-and-level trim: its roll, sideslip and
fin margin, or the constraint that rules it out and by how much. Angles are in degrees here, at
the edge (docs/architecture.md).

A straight-and-level trim is not the whole of the paper's sinusoid: its path climbs and descends
at up to atan(a omega / U) = 5.7 deg and curves at up to a omega^2 = 0.01 rad/s, and the
hydrostatic pitch moment of a climbing attitude costs fin. :func:`sinusoid_entry` solves the trim
of the path's state (speed, path angle, path rate) at :data:`SINUSOID_PHASES` and keeps the least
margin: the map's verdict on the path the controllers fly, beside the straight-and-level one.

Each row's trim is the upright one where it exists, else the inverted one, rolled over
(:func:`map_trim`); the row says which (``branch``), and along the sinusoid the same branch is
solved.
"""

from __future__ import annotations

import itertools
import math
import sys
from collections.abc import Iterable, Mapping, Sequence

from xauv_mj.control.paper.trajectory import Sinusoid, path_speed
from xauv_mj.control.six_dof.modes import map_trim, path_margin
from xauv_mj.errors import check_fin_number, check_stuck_fins
from xauv_mj.experiments.episode import Episode
from xauv_mj.vehicle.params import VehicleParams
from xauv_mj.vehicle.trim import Trim, TrimNotConverged, TrimSolver, check_speed

PAPER_SPEED = 1.0  # m/s, Section 4.2's sinusoid x_d = t
SPEEDS = (PAPER_SPEED, 0.75, 1.25, 1.5)  # m/s
SINGLE_ANGLES = tuple(range(-30, 31, 5))  # deg
PAIR_ANGLES = (-30, -15, 0, 15, 30)  # deg: the coarser grid of the pairs
PAIRS = tuple(itertools.combinations(range(1, 5), 2))
_FIN_MAX_DEG = math.degrees(VehicleParams().fin_max)


def parse_stuck(items: Iterable[str]) -> dict[int, float]:
    """{fin: deg} from "FIN:DEG" strings ("1:10", "2:-5"); ValueError naming a bad one."""
    out: dict[int, float] = {}
    for item in items:
        fin_text, sep, angle_text = str(item).partition(":")
        if not sep:
            raise ValueError(f"a stuck fin is FIN:DEG (e.g. 1:10), got {item!r}")
        try:
            fin, angle = int(fin_text), float(angle_text)
        except ValueError:
            raise ValueError(f"a stuck fin is FIN:DEG with numbers (e.g. 1:10), got {item!r}") from None
        fin = check_fin_number(fin)
        if fin in out:
            raise ValueError(f"fin {fin} is stuck twice in {list(items)!r}")
        # 1e-9 deg: the limit's own rounding (radians to degrees gives 29.999999999999996)
        if not (math.isfinite(angle) and abs(angle) <= _FIN_MAX_DEG + 1e-9):
            raise ValueError(
                f"stuck angle of fin {fin} is {angle_text} deg, beyond the limit +-{_FIN_MAX_DEG:g} deg"
            )
        out[fin] = angle
    return out


def to_radians(stuck_deg: Mapping[int, float]) -> dict[int, float]:
    """{fin: rad} of {fin: deg}, checked as every stuck set is."""
    return check_stuck_fins({k: math.radians(v) for k, v in stuck_deg.items()}, VehicleParams().fin_max)


def entry(solver: TrimSolver, stuck_deg: Mapping[int, float], speed: float) -> dict:
    """One row of the map: the stuck set, the speed and the trim's numbers or its binding constraint."""
    row = {"stuck": dict(stuck_deg), "speed": speed, "feasible": False}
    try:
        result = map_trim(solver, to_radians(stuck_deg), speed)
    except TrimNotConverged as e:  # said so, in the row: neither a trim nor a binding constraint
        row.update(binding="solver did not converge", excess=math.nan, unit="", detail=str(e))
        return row
    row["feasible"] = result.feasible
    if isinstance(result, Trim):
        row.update(
            branch=result.branch,
            roll=math.degrees(result.roll),
            pitch=math.degrees(result.pitch),
            heading=math.degrees(result.heading),
            sideslip=math.degrees(result.beta),
            margin=math.degrees(result.fin_margin),
            fins=[math.degrees(d) for d in result.fins],
            thrust=result.thrust,
        )
    else:
        row.update(binding=result.binding, excess=result.excess, unit=result.unit, detail=result.detail)
    return row


def sinusoid_entry(
    solver: TrimSolver, stuck_deg: Mapping[int, float], trajectory: Sinusoid, branch: str = "upright"
) -> dict:
    """The trim of ``stuck_deg`` on ``branch`` along ``trajectory`` at the phases of
    :data:`~xauv_mj.control.six_dof.modes.SINUSOID_PHASES`: whether one exists at every phase, the
    least fin margin (deg, negative: beyond the limit) and its phase (deg)."""
    worst, phase = path_margin(solver, to_radians(stuck_deg), trajectory, branch)
    return {"sinusoid_feasible": worst >= 0.0, "sinusoid_margin": worst, "sinusoid_phase": phase}


def stuck_sets() -> list[dict[int, float]]:
    """The map's stuck sets {fin: deg}: the singles on SINGLE_ANGLES, the pairs on PAIR_ANGLES."""
    singles = [{fin: float(a)} for fin in range(1, 5) for a in SINGLE_ANGLES]
    pairs = [{i: float(a), j: float(b)} for i, j in PAIRS for a in PAIR_ANGLES for b in PAIR_ANGLES]
    return singles + pairs


def trim_map(
    speeds: Sequence[float] = SPEEDS, sets: Sequence[Mapping[int, float]] | None = None
) -> list[dict]:
    """Every map row (:func:`entry`) of ``sets`` (default :func:`stuck_sets`) at each speed (m/s);
    a row at the paper's speed with a trim adds its verdict along the sinusoid (:func:`sinusoid_entry`)."""
    solver = TrimSolver()
    sets = stuck_sets() if sets is None else sets
    rows = [entry(solver, s, check_speed(u)) for u in speeds for s in sets]
    path = Sinusoid(speed=PAPER_SPEED)
    for row in rows:
        if row["speed"] == PAPER_SPEED and row["feasible"]:
            row.update(sinusoid_entry(solver, row["stuck"], path, row["branch"]))
    return rows


def describe(row: Mapping) -> str:
    """A row as one line: the trim's numbers or the binding constraint."""
    stuck = " ".join(f"{k}:{v:+g}" for k, v in sorted(row["stuck"].items()))
    head = (
        f"stuck {stuck} deg at {row['speed']:g} m/s:" if stuck else f"no stuck fin at {row['speed']:g} m/s:"
    )
    if row["feasible"]:
        fins = ", ".join(f"{d:+.2f}" for d in row["fins"])
        return (
            f"{head} {row['branch']} trim: roll {row['roll']:+.2f} deg, pitch {row['pitch']:+.2f} deg, heading "
            f"{row['heading']:+.2f} deg, sideslip {row['sideslip']:+.2f} deg, fins [{fins}] deg, "
            f"thrust {row['thrust']:.2f} N, fin margin {row['margin']:.2f} deg"
        )
    return f"{head} no trim: {row['binding']} binds by {row['excess']:.3g} {row['unit']} ({row['detail']})"


def add_subcommand(subparsers) -> None:
    """``xauv trim [FIN:DEG ...] [--task TASK] [--speed U] [--sinusoid]``: the trim of a stuck set."""
    p = subparsers.add_parser(
        "trim", help="the 6-DOF straight-and-level trim with stuck fins, or the constraint that rules it out"
    )
    p.add_argument("stuck", nargs="*", metavar="FIN:DEG", help="a stuck fin, e.g. 1:10 (fins 1-4, +-30 deg)")
    p.add_argument("--task", default=None, help="instead of FIN:DEG: the stuck fins of a task (e.g. case5)")
    p.add_argument(
        "--path-speed",
        "--speed",
        dest="speed",
        type=float,
        default=None,
        help="path speed, m/s (default: the task's, 1.0)",
    )
    p.add_argument(
        "--sinusoid",
        action="store_true",
        help="also the least fin margin along the paper's sinusoid flown at --speed (exit 1 if none)",
    )
    p.set_defaults(func=_cli)


def episode_of(stuck_deg: Mapping[int, float], task: str | None, speed: float | None) -> Episode:
    """The 6-DOF episode whose vehicle ``xauv trim`` trims: ``task``'s, or the task ``stuck`` with
    ``stuck_deg`` {fin: deg}; flown at ``speed`` (m/s) where given."""
    if task is not None and stuck_deg:
        raise ValueError(f"give stuck fins or a task, not both (got {dict(stuck_deg)} and {task!r})")
    options = {} if speed is None else {"speed": check_speed(speed)}
    if task is None:
        task, options = "stuck", {**options, "fins": dict(stuck_deg)}
    return Episode(task, "mujoco-6dof", options=options)


def _cli(args) -> int:
    """Print the trim (exit 0) or the binding constraint (exit 1); with --sinusoid also the verdict
    along the sinusoid, which must hold too for exit 0."""
    episode = episode_of(parse_stuck(args.stuck), args.task, args.speed)
    task = episode.environment().task
    stuck = {k: round(math.degrees(v), 9) for k, v in task.scenario.stuck_fin_map.items()}
    speed = path_speed(task.trajectory)
    solver = TrimSolver()
    row = entry(solver, stuck, speed)
    print(describe(row), file=sys.stdout)
    if not args.sinusoid:
        return 0 if row["feasible"] else 1
    branch = row.get("branch", "upright")
    path = sinusoid_entry(solver, stuck, Sinusoid(speed=speed), branch)
    verdict = "a trim at every phase" if path["sinusoid_feasible"] else "no trim at some phase"
    print(
        f"along the sinusoid at {speed:g} m/s ({branch}): {verdict}; least fin margin {path['sinusoid_margin']:.2f} deg "
        f"(negative: beyond the limit) at omega t = {path['sinusoid_phase']:.0f} deg"
    )
    return 0 if row["feasible"] and path["sinusoid_feasible"] else 1
