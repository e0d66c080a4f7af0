"""The reproduction's 6-DOF fault section: the trim map and the fault-tolerant modes on it.

:func:`six_dof_results` computes, each piece kept by the code version (xauv_mj/experiments/cache.py)
and run on the executor's processes:

* the trim map of :mod:`xauv_mj.experiments.trim_map` (every single stuck fin, the pairs on the
  coarse grid, four speeds): whether a straight-and-level trim exists, its roll, sideslip and fin
  margin, or the constraint that binds;
* closed-loop episodes of the task ``stuck`` on the MuJoCo 6-DOF plant on the paper's sinusoid:
  every single stuck fin at the paper's speed and every pair the map says has a trim that can be
  flown, each flown by ``auto`` (the mode the map gives it: the trim-scheduled controller, or
  inverted flight launched rolled over; xauv_mj/control/six_dof/modes.py); cases 5-7 at faster
  path speeds, with speed bursts and inverted; and the nominal and disturbance cases for
  regression; each reduced to its steady-state mean position error (lateral deviation included)
  and maximum lateral deviation over t >= 50 s.

:mod:`.six_dof_report` turns them into the report's section and figures.
"""

from __future__ import annotations

import math
import pathlib
from collections.abc import Sequence
from typing import Any

from xauv_mj.control.six_dof import modes
from xauv_mj.errors import DivergenceError
from xauv_mj.experiments import executor
from xauv_mj.experiments.cache import cached_json, code_version
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.measures import SUMMARY
from xauv_mj.experiments.trim_map import PAPER_SPEED, SINGLE_ANGLES, SPEEDS, stuck_sets, trim_map

GRID_TIME_LIMIT = 100.0  # s: the grid's episodes; the steady window is 50-100 s
CASE_TIME_LIMIT = 150.0  # s: cases 5-7 over the paper's horizon
# Cases 5-7 where no trim exists at 1 m/s: the same sinusoid flown faster (m/s), the slowest of
# the map's speeds with a trim (case 5: 1.5 m/s has 6.3 deg of margin, 1.25 m/s 1.7 deg) and, for
# case 6, the window 1.9-1.95 m/s below the thrust limit (0.8 deg of margin). Case 7 has none.
FAST_CASES = ((1, 10.0, 1.25), (1, 10.0, 1.5), (1, 20.0, 1.9), (1, 30.0, 1.9))
QUICK_SINGLES = (-30, 0, 30)  # deg, --quick: fin 1 only
# Graceful degradation where no trim exists at 1 m/s (:mod:`xauv_mj.control.six_dof.speed_bursts`):
# the speed bursts (modes.BURSTS), flown on cases 5-7 over 150 s and on case 5 over 600 s beside
# the plain path.
BURSTS = modes.BURSTS
LONG_TIME_LIMIT = 600.0  # s
# Cases 5-7 launched rolled over and flown inverted (:mod:`xauv_mj.control.six_dof.inverted_flight`):
# (stuck angle of fin 1 deg, horizon s). Case 7 over 600 s, whose 50-150 s window is the paper's
# (cases 5 and 6 over 600 s, measured once: no growth between 50-150 s and 450-600 s, docs/six_dof.md).
INVERTED_CASES = ((10.0, CASE_TIME_LIMIT), (20.0, CASE_TIME_LIMIT), (30.0, LONG_TIME_LIMIT))
_MAP_CHUNKS = 4  # per speed


def spec_episode(spec: dict) -> Episode:
    """The 6-DOF episode of a grid spec {stuck {fin: deg}, speed, time_limit, disturbance,
    inverted, level_entry, bursts, auto}: the task ``stuck`` flown by the trim-scheduled
    controller, inverted flight (launched rolled over), the speed bursts, or ``auto`` (which the
    map-decided runs take: the same mode the map gives, xauv_mj/control/six_dof/modes.py)."""
    fins = {int(k): float(v) for k, v in spec["stuck"].items()}
    options = {"fins": fins, "disturbance": int(spec.get("disturbance", 0)), "speed": float(spec["speed"])}
    if spec.get("auto"):
        policy, policy_options = "auto", {}
    elif spec.get("inverted"):
        policy, policy_options = (
            "inverted",
            ({"level_entry": spec["level_entry"]} if spec.get("level_entry") else {}),
        )
    elif spec.get("bursts"):
        dU, period = spec["bursts"]
        policy, policy_options = "speed_bursts", {"delta_speed": float(dU), "period": float(period)}
    else:
        policy, policy_options = "trim_schedule", {}
    return Episode(
        "stuck", "mujoco-6dof", policy, 0, float(spec["time_limit"]), None, options, policy_options
    )


def _metrics(row: dict) -> dict[str, float]:
    """The grid's numbers of a SUMMARY row (m): steady-state mean of the 3-D error, its means over
    the paper's window and the last 150 s (a 600 s run shows growth, or none, between them), the
    largest lateral deviation, the final error and the vertical-plane mean."""
    if row["status"] != "ok":
        raise DivergenceError(f"the 6-DOF grid run {row['name']} {row['status']}: {row['message']}")
    keys = {"mean": "AVE", "mean_to_150": "AVE_150", "mean_last_150": "AVE_last_150", "max_lateral": "MAX_y"}
    keys.update(final="final_error", vertical_mean="AVE_vertical")
    return {k: row[v] for k, v in keys.items()}


def _check_map(value: Any) -> None:
    if not (isinstance(value, list) and value and all("feasible" in row for row in value)):
        raise ValueError("not a trim map")


def _map_chunk(args: tuple[int, tuple[float, list]]) -> tuple[int, list[dict]]:
    """(the chunk's index, the map rows of its stuck sets at its speed)."""
    k, (speed, sets) = args
    return k, trim_map([speed], [{int(k): v for k, v in s.items()} for s in sets])


def compute_map(cache: pathlib.Path, jobs: int, quick: bool) -> list[dict]:
    """The trim map (quick: fin 1 on three angles at the paper's speed), cached by code version,
    computed in chunks on ``jobs`` processes."""
    version = code_version("xauv_mj.experiments.trim_map")
    if quick:
        speeds, sets = [PAPER_SPEED], [{1: float(a)} for a in QUICK_SINGLES]
    else:
        speeds, sets = list(SPEEDS), stuck_sets()
    # Small chunks so that the workers finish the map together: a chunk's solver costs 0.1 s to
    # build, and the paper's speed's chunks (the sinusoid's solves too) are the longest.
    chunks = [
        (k, (u, sets[i::_MAP_CHUNKS]))
        for k, (u, i) in enumerate((u, i) for u in speeds for i in range(_MAP_CHUNKS))
    ]
    key = f"trim_map_{'quick' if quick else 'full'}"

    def compute() -> list[dict]:
        parts = dict(executor.map_unordered(_map_chunk, chunks, jobs=jobs))
        rows = [row for k in sorted(parts) for row in parts[k]]
        for row in rows:  # JSON keys are strings; keep the fin numbers as the map's keys say
            row["stuck"] = {str(k): v for k, v in row["stuck"].items()}
        return rows

    return cached_json(cache / f"{key}.json", key, version, compute, _check_map)


def grid_specs(rows: Sequence[dict], quick: bool) -> list[dict]:
    """The closed-loop episodes: singles at the paper's speed, pairs with a trim, the fast cases,
    and the nominal and case-2 regression runs."""
    return map_specs(rows, quick) + fixed_specs(quick)


def map_specs(rows: Sequence[dict], quick: bool) -> list[dict]:
    """The episodes the map decides, flown by ``auto``: the singles at the paper's speed and the
    pairs with a trim that can be flown. ``inverted`` and ``level_entry`` say which mode auto
    must fly (the map's, :func:`~xauv_mj.control.six_dof.modes.choose_mode`; checked after the run)."""
    T = 60.0 if quick else GRID_TIME_LIMIT
    at_paper = [r for r in rows if r["speed"] == PAPER_SPEED]
    # Every single fin is flown: upright on its trim, or launched rolled over where the map's trim
    # is the inverted one (docs/six_dof.md). Pairs fly upright where they have an upright trim; one
    # whose only trim is inverted is flown inverted where its two free fins can (modes.flies_inverted);
    # the others are misses without a run, each explained in the report (no trim on the path).
    singles = [r for r in at_paper if len(r["stuck"]) == 1]
    pairs = [
        r
        for r in at_paper
        if len(r["stuck"]) == 2
        and r["feasible"]
        and (r.get("branch") != "inverted" or flyable_inverted_pair(r))
    ]
    return [
        {"stuck": r["stuck"], "speed": PAPER_SPEED, "time_limit": T, "auto": True, **_launch(r)}
        for r in singles + pairs
    ]


def fixed_specs(quick: bool) -> list[dict]:
    """The episodes that do not depend on the map: cases 5-7 (faster, with speed bursts, over
    600 s, inverted) and the nominal and case-2 regression runs."""
    T = 60.0 if quick else GRID_TIME_LIMIT
    specs = []
    if not quick:
        specs += [{"stuck": {"1": a}, "speed": u, "time_limit": CASE_TIME_LIMIT} for _, a, u in FAST_CASES]
        specs += [
            {"stuck": {"1": a}, "speed": PAPER_SPEED, "time_limit": CASE_TIME_LIMIT}
            for a in (10.0, 20.0, 30.0)
        ]
        specs += [
            {"stuck": {"1": a}, "speed": PAPER_SPEED, "time_limit": CASE_TIME_LIMIT, "bursts": list(BURSTS)}
            for a in (10.0, 20.0, 30.0)
        ]
        # case 5 over 600 s with the speed bursts (upright without them it grows: 31 m, docs/six_dof.md)
        specs += [
            {
                "stuck": {"1": 10.0},
                "speed": PAPER_SPEED,
                "time_limit": LONG_TIME_LIMIT,
                "bursts": list(BURSTS),
            }
        ]
        specs += [
            {"stuck": {"1": a}, "speed": PAPER_SPEED, "time_limit": T_case, "inverted": True}
            for a, T_case in INVERTED_CASES
        ]
    T_paper = T if quick else CASE_TIME_LIMIT  # the horizon of today's nominal and case-2 runs
    specs += [{"stuck": {}, "speed": PAPER_SPEED, "time_limit": T_paper, "disturbance": d} for d in (0, 2)]
    return specs


def flyable_inverted_pair(row: dict) -> bool:
    """Whether a pair's map row (inverted branch) is flown inverted (:func:`~xauv_mj.control.six_dof.modes.flies_inverted`)."""
    stuck = {int(k): v for k, v in row["stuck"].items()}
    return row.get("branch") == "inverted" and modes.flies_inverted(
        stuck, row.get("sinusoid_feasible", False)
    )


def _launch(row: dict) -> dict:
    """The mode the map gives a row: rolled over where its trim is the inverted one, entered level
    where that trim's least margin along the sinusoid is below modes.LEVEL_ENTRY_MARGIN."""
    if row.get("branch") != "inverted":
        return {}
    if row.get("sinusoid_margin", math.inf) < modes.LEVEL_ENTRY_MARGIN:
        return {"inverted": True, "level_entry": modes.LEVEL_ENTRY_DURATION}
    return {"inverted": True}


def _check_flown(spec: dict, row: dict) -> None:
    """RuntimeError unless ``auto`` flew a map-decided spec in the mode the map gives it."""
    if spec.get("auto"):
        expected = "inverted" if spec.get("inverted") else "trim_schedule"
        level = row.get("flown_options", {}).get("level_entry")
        if row["flown"] != expected or level != spec.get("level_entry"):
            raise RuntimeError(
                f"auto flew {row['flown']!r} (level entry {level!r}) on {row['name']}; the map says "
                f"{expected!r} (level entry {spec.get('level_entry')!r})"
            )


def _cost(spec: dict) -> float:
    """A closed-loop episode's relative cost, to start the longest first: its simulated time, 1.7
    times over for an inverted one (docs/benchmarks.md)."""
    return spec["time_limit"] * (1.7 if spec.get("inverted") or spec.get("auto") else 1.0)


def six_dof_results(out: pathlib.Path, jobs: int = 1, quick: bool = False) -> dict[str, Any]:
    """The map rows and the closed-loop results (each with its spec), kept under ``out``/cache:
    the map in chunks on the executor's pool, then every closed-loop episode, longest first."""
    cache = out / "cache"
    rows = compute_map(cache, jobs, quick)
    specs = map_specs(rows, quick) + fixed_specs(quick)  # grid_specs' order
    order = sorted(range(len(specs)), key=lambda i: -_cost(specs[i]))
    episodes = [spec_episode(specs[i]) for i in order]
    done = executor.execute(episodes, measure=SUMMARY, store=cache / "six_dof", jobs=jobs)
    for i, d in zip(order, done):
        _check_flown(specs[i], d.value)
    metrics = {i: _metrics(d.value) for i, d in zip(order, done)}
    runs = [{**s, **metrics[i]} for i, s in enumerate(specs)]
    # the trims of the fast cases, at speeds the map does not hold
    case_trims = (
        [] if quick else trim_map(sorted({u for _, _, u in FAST_CASES}), [{1: a} for _, a, _ in FAST_CASES])
    )
    for row in case_trims:
        row["stuck"] = {str(k): v for k, v in row["stuck"].items()}
    return {"map": rows, "case_trims": case_trims, "runs": runs, "single_angles": list(SINGLE_ANGLES)}
