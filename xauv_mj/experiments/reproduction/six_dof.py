"""The reproduction's 6-DOF fault section: the trim map and the trim-scheduled controller on it.

:func:`six_dof_results` computes, each piece cached by the code version (:mod:`.cache`) and run in
a process pool:

* the trim map of :mod:`xauv_mj.experiments.trim_map` (every single stuck fin, the pairs on the
  coarse grid, four speeds): whether a straight-and-level trim exists, its roll, sideslip and fin
  margin, or the constraint that binds;
* closed-loop episodes on the MuJoCo 6-DOF plant with the trim-scheduled controller
  (``ControllerPolicy(trim_schedule=True)``, :mod:`xauv_mj.control.six_dof.trim_references`) on the
  paper's sinusoid: every single stuck fin at the paper's speed, every pair the map says has a
  trim, cases 5-7 at faster path speeds and launched rolled over onto their inverted trims
  (:mod:`xauv_mj.control.six_dof.inverted_flight`; so is every single fin whose map trim is the
  inverted one), and the nominal and disturbance cases for regression;
  each reduced to its steady-state mean position error (lateral deviation included) and maximum
  lateral deviation over t >= 50 s.

:mod:`.six_dof_report` turns them into the report's section and figures.
"""

from __future__ import annotations

import concurrent.futures as futures
import math
import pathlib
from collections.abc import Sequence
from typing import Any

import numpy as np

from xauv_mj.control.paper.trajectory import Sinusoid
from xauv_mj.control.policy import ControllerPolicy
from xauv_mj.control.six_dof.inverted_flight import (
    LEVEL_ENTRY_DURATION,
    InvertedFlightPolicy,
    entry_path,
    inverted_launch,
)
from xauv_mj.control.six_dof.roll_steering import steerable
from xauv_mj.control.six_dof.speed_bursts import speed_burst_policy
from xauv_mj.control.six_dof.tied_pitch import TiedPitchPolicy, pitch_tied
from xauv_mj.experiments import runner
from xauv_mj.experiments.reproduction.cache import cached_json, code_version
from xauv_mj.experiments.trim_map import PAPER_SPEED, SINGLE_ANGLES, SPEEDS, stuck_sets, to_radians, trim_map
from xauv_mj.tasks import mujoco_6dof
from xauv_mj.tasks.common import make_environment
from xauv_mj.tasks.scenarios import STEADY_STATE_START, Scenario

GRID_TIME_LIMIT = 100.0  # s: the grid's episodes; the steady window is 50-100 s
CASE_TIME_LIMIT = 150.0  # s: cases 5-7 over the paper's horizon
# Cases 5-7 where no trim exists at 1 m/s: the same sinusoid flown faster (m/s), the slowest of
# the map's speeds with a trim (case 5: 1.5 m/s has 6.3 deg of margin, 1.25 m/s 1.7 deg) and, for
# case 6, the window 1.9-1.95 m/s below the thrust limit (0.8 deg of margin). Case 7 has none.
FAST_CASES = ((1, 10.0, 1.25), (1, 10.0, 1.5), (1, 20.0, 1.9), (1, 30.0, 1.9))
QUICK_SINGLES = (-30, 0, 30)  # deg, --quick: fin 1 only
# Graceful degradation where no trim exists at 1 m/s (:mod:`xauv_mj.control.six_dof.speed_bursts`): the
# swing (m/s, s) of the speed bursts, flown on cases 5-7 over 150 s and on case 5 over 600 s
# beside the plain path. Of the swings tried on case 5 over 150 s (dU, period: mean error)
# 0.25, 15: 4.07 m; 0.25, 20: 1.96 m; 0.25, 30: 2.65 m; 0.4, 10: 6.65 m; 0.4, 15: 3.25 m;
# 0.4, 20: 1.33 m; 0.4, 30: 1.79 m; 0.5, 20: 1.37 m; 0.5, 60: 3.31 m; 0.6, 25: 1.81 m.
BURSTS = (0.4, 20.0)
LONG_TIME_LIMIT = 600.0  # s
# Cases 5-7 launched rolled over and flown inverted (:mod:`xauv_mj.control.six_dof.inverted_flight`):
# (stuck angle of fin 1 deg, horizon s). Case 7 over 600 s, whose 50-150 s window is the paper's
# (cases 5 and 6 over 600 s, measured once: no growth between 50-150 s and 450-600 s, README.md).
INVERTED_CASES = ((10.0, CASE_TIME_LIMIT), (20.0, CASE_TIME_LIMIT), (30.0, LONG_TIME_LIMIT))
# deg: inverted sets whose least fin margin along the sinusoid (the map's, at its 5.7 deg descent at
# t = 0) is below this are entered level (inverted_flight.LevelEntry). With the smooth entry the
# three singles below it (fins 1:+5, 2:-10, 4:-10 deg: 0.8, 3.5, 4.6 deg) fell back upright within
# 4-7 s and the least that held had 5.8 (case 5); entered level they track within 5.1 mm.
LEVEL_ENTRY_MARGIN = 5.0
_MAP_CHUNKS = 4  # per speed


def closed_loop(spec: dict) -> dict[str, float]:
    """One 6-DOF episode of the trim-scheduled controller: {stuck deg, speed, time_limit,
    disturbance} -> steady-state mean of sqrt(e_x^2 + e_z^2 + y^2), max |y|, final error (m)."""
    stuck = tuple(sorted(to_radians({int(k): v for k, v in spec["stuck"].items()}).items()))
    scenario = Scenario(
        "six_dof_grid",
        "6-DOF trim-map grid",
        stuck_fins=stuck,
        disturbance_case=int(spec.get("disturbance", 0)),
        time_limit=float(spec["time_limit"]),
    )
    roll, level = 0.0, spec.get("level_entry")
    if spec.get("inverted"):  # launched rolled over at the inverted trim (inverted_flight)
        z0 = scenario.initial_state[1]
        path = None if level is None else entry_path(Sinusoid(speed=spec["speed"]), z0, level=level)
        scenario, roll = inverted_launch(scenario, spec["speed"], trajectory=path)
    env = make_environment(
        scenario,
        mujoco_6dof.make_physics,
        free=True,
        random=0,
        trajectory=Sinusoid(speed=spec["speed"]),
        initial_roll=roll,
        scenery=False,  # never rendered: the faster model, the same dynamics
    )
    if spec.get("inverted") and pitch_tied(dict(stuck)):  # two free fins, pitch tied to roll
        policy = TiedPitchPolicy.for_environment(env, level_entry=level)
    elif spec.get("inverted"):
        policy = InvertedFlightPolicy.for_environment(env, level_entry=level)
    elif spec.get("bursts"):
        policy = speed_burst_policy(env, *spec["bursts"])
    else:
        policy = ControllerPolicy.for_environment(env, "proposed", trim_schedule=True)
    log = runner.run_tracking(env, policy)  # the errors only: a full log row is ~10 % of a step
    sel = log["t"] >= STEADY_STATE_START - 1e-9
    error = np.sqrt(log["e_x"] ** 2 + log["e_z"] ** 2 + log["e_y"] ** 2)
    t = log["t"]
    return {
        "mean": float(error[sel].mean()),
        # the paper's window and the last 150 s: a 600 s run shows growth, or none, between them
        "mean_to_150": float(error[sel & (t <= CASE_TIME_LIMIT + 1e-9)].mean()),
        "mean_last_150": float(error[t >= t[-1] - CASE_TIME_LIMIT - 1e-9].mean()),
        "max_lateral": float(np.abs(log["e_y"][sel]).max()),
        "final": float(error[-1]),
        "vertical_mean": float(np.hypot(log["e_x"], log["e_z"])[sel].mean()),
    }


def _spec_key(spec: dict) -> str:
    stuck = "_".join(f"f{k}{v:+g}" for k, v in sorted(spec["stuck"].items())) or "none"
    bursts = "".join(f"_b{v:g}" for v in spec.get("bursts", ()))
    inverted = "_inv" if spec.get("inverted") else ""
    inverted += f"_level{spec['level_entry']:g}" if spec.get("level_entry") else ""
    return (
        f"six_dof_{stuck}_U{spec['speed']:g}_T{spec['time_limit']:g}_d{spec.get('disturbance', 0)}"
        f"{bursts}{inverted}"
    )


def _check_metrics(value: Any) -> None:
    if not (isinstance(value, dict) and all(math.isfinite(value[k]) for k in ("mean", "max_lateral"))):
        raise ValueError(f"not a closed-loop result: {value!r}")


def _check_map(value: Any) -> None:
    if not (isinstance(value, list) and value and all("feasible" in row for row in value)):
        raise ValueError("not a trim map")


def _map_chunk(args: tuple[float, list]) -> list[dict]:
    speed, sets = args
    return trim_map([speed], [{int(k): v for k, v in s.items()} for s in sets])


def worker_pool(jobs: int) -> futures.Executor:
    """The section's workers: ``jobs`` processes, or this process's one thread if jobs == 1."""
    if jobs <= 1:
        return futures.ThreadPoolExecutor(max_workers=1)
    return futures.ProcessPoolExecutor(max_workers=jobs)


def compute_map(cache: pathlib.Path, pool: futures.Executor, quick: bool) -> list[dict]:
    """The trim map (quick: fin 1 on three angles at the paper's speed), cached by code version,
    computed in ``pool``."""
    version = code_version()
    if quick:
        speeds, sets = [PAPER_SPEED], [{1: float(a)} for a in QUICK_SINGLES]
    else:
        speeds, sets = list(SPEEDS), stuck_sets()
    # Small chunks so that the workers finish the map together: a chunk's solver costs 0.1 s to
    # build, and the paper's speed's chunks (the sinusoid's solves too) are the longest.
    chunks = [(u, sets[i::_MAP_CHUNKS]) for u in speeds for i in range(_MAP_CHUNKS)]
    key = f"trim_map_{'quick' if quick else 'full'}"

    def compute() -> list[dict]:
        parts = [pool.submit(_map_chunk, chunk) for chunk in chunks]
        rows = [row for part in parts for row in part.result()]
        for row in rows:  # JSON keys are strings; keep the fin numbers as the map's keys say
            row["stuck"] = {str(k): v for k, v in row["stuck"].items()}
        return rows

    return cached_json(cache / f"{key}_{version}.json", key, version, compute, _check_map)


def grid_specs(rows: Sequence[dict], quick: bool) -> list[dict]:
    """The closed-loop episodes: singles at the paper's speed, pairs with a trim, the fast cases,
    and the nominal and case-2 regression runs."""
    return map_specs(rows, quick) + fixed_specs(quick)


def map_specs(rows: Sequence[dict], quick: bool) -> list[dict]:
    """The episodes the map decides: the singles at the paper's speed and the pairs with a trim."""
    T = 60.0 if quick else GRID_TIME_LIMIT
    at_paper = [r for r in rows if r["speed"] == PAPER_SPEED]
    # A single fin whose map trim is inverted is launched rolled over onto it and flown inverted
    # (18 of the 21 such singles hold it, README.md); every other set launches upright (_launch).
    singles = [r for r in at_paper if len(r["stuck"]) == 1]
    # Pairs fly upright where they have an upright trim; one whose only trim is inverted is flown
    # inverted where the roll steering (fins 1, 2 or 3, 4 stuck) or the LQG (fins 1, 4 or 2, 3)
    # holds it and the trim holds along the whole sinusoid (flyable_inverted_pair); the others are
    # misses without a run, each explained in the report (no trim on the path).
    pairs = [
        r
        for r in at_paper
        if len(r["stuck"]) == 2
        and r["feasible"]
        and (r.get("branch") != "inverted" or flyable_inverted_pair(r))
    ]
    return [
        {"stuck": r["stuck"], "speed": PAPER_SPEED, "time_limit": T, **_launch(r)} for r in singles + pairs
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
        # case 5 over 600 s with the speed bursts (upright without them it grows: 31 m, README.md)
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
    """Whether a pair's map row (inverted branch) is flown inverted: the roll steering holds its
    two free fins (:func:`~xauv_mj.control.six_dof.roll_steering.steerable`), or the LQG of
    :mod:`xauv_mj.control.six_dof.tied_pitch` where they tie the pitch to the roll, and it has a trim at
    every phase of the sinusoid, the launch's included (16 of the 18 at 1 m/s, README.md)."""
    stuck = {int(k): v for k, v in row["stuck"].items()}
    flyable = steerable(stuck) or pitch_tied(stuck)
    return row.get("branch") == "inverted" and row.get("sinusoid_feasible", False) and flyable


def _launch(row: dict) -> dict:
    """The spec's launch: rolled over where the map trim is the inverted one (singles, and the
    pairs of :func:`flyable_inverted_pair`), else upright; entered level (LEVEL_ENTRY_DURATION)
    where that trim's least margin along the sinusoid, at its 5.7 deg descent at t = 0, is below
    LEVEL_ENTRY_MARGIN."""
    if row.get("branch") != "inverted":
        return {}
    if row.get("sinusoid_margin", math.inf) < LEVEL_ENTRY_MARGIN:
        return {"inverted": True, "level_entry": LEVEL_ENTRY_DURATION}
    return {"inverted": True}


def _cached_closed_loop(args: tuple[str, dict]) -> dict:
    cache, spec = args
    version = code_version()
    key = _spec_key(spec)
    path = pathlib.Path(cache) / f"{key}_{version}.json"
    return cached_json(path, key, version, lambda: closed_loop(spec), _check_metrics)


def _cost(spec: dict) -> float:
    """A closed-loop episode's relative cost, to start the longest first: its simulated time, 1.7
    times over for an inverted one (2.7 against 1.6 s for 100 s, README.md)."""
    return spec["time_limit"] * (1.7 if spec.get("inverted") else 1.0)


def _submit_runs(pool: futures.Executor, cache: pathlib.Path, specs: Sequence[dict]) -> list[futures.Future]:
    """Futures of the cached closed-loop results of ``specs`` (in their order), the longest started first."""
    order = sorted(range(len(specs)), key=lambda i: -_cost(specs[i]))
    submitted = {i: pool.submit(_cached_closed_loop, (str(cache), specs[i])) for i in order}
    return [submitted[i] for i in range(len(specs))]


def six_dof_results(out: pathlib.Path, jobs: int = 1, quick: bool = False) -> dict[str, Any]:
    """The map rows and the closed-loop results (each with its spec), cached under ``out``/cache.

    One pool for the whole section, kept busy to its end: the episodes the map does not decide go
    first, longest first (the 600 s runs), then the map, then the episodes it decides.
    """
    cache = out / "cache"
    cache.mkdir(parents=True, exist_ok=True)
    with worker_pool(jobs) as pool:
        fixed = fixed_specs(quick)
        pending = _submit_runs(pool, cache, fixed)
        rows = compute_map(cache, pool, quick)
        decided = map_specs(rows, quick)
        pending = _submit_runs(pool, cache, decided) + pending
        metrics = [f.result() for f in pending]
    specs = decided + fixed  # grid_specs' order
    runs = [{**s, **m} for s, m in zip(specs, metrics)]
    # the trims of the fast cases, at speeds the map does not hold
    case_trims = (
        [] if quick else trim_map(sorted({u for _, _, u in FAST_CASES}), [{1: a} for _, a, _ in FAST_CASES])
    )
    for row in case_trims:
        row["stuck"] = {str(k): v for k, v in row["stuck"].items()}
    return {"map": rows, "case_trims": case_trims, "runs": runs, "single_angles": list(SINGLE_ANGLES)}
