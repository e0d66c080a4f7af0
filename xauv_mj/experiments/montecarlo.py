"""Monte Carlo: N seeded episodes of (plant, task, controller), streamed to disk, resumable.

An episode is (plant, task, controller, seed, task_kwargs); everything random in it (the start,
sensor noise, the plant's perturbation, fault times) comes from the task's random state seeded with
``random=seed``, so one episode gives the same row wherever and whenever it runs. Each finished
episode is one JSON file in ``OUT/episodes/`` written atomically (experiments/files.py); a rerun
skips the episodes whose file exists. A diverging episode is a row with status ``diverged`` and its
seed; it never stops the others. The table and summary are :mod:`xauv_mj.experiments.mc_summary`,
the process pool and the Dask backend :mod:`xauv_mj.experiments.mc_backends`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from xauv_mj.control.noise_robust import POLICY_NAMES, policy_arguments
from xauv_mj.control.policy import ControllerPolicy
from xauv_mj.errors import DivergenceError
from xauv_mj.experiments import mc_backends, mc_summary, runner
from xauv_mj.experiments.files import atomic_write_text, ensure_writable_dir
from xauv_mj.experiments.logs import steady_state_statistics

EPISODE_DIR = "episodes"


@dataclasses.dataclass(frozen=True)
class Episode:
    """One Monte Carlo episode; ``task_kwargs`` are JSON values (a uniform current as a list)."""

    plant: str
    task: str
    controller: str
    seed: int
    task_kwargs: tuple[tuple[str, Any], ...] = ()
    time_limit: float | None = None

    @property
    def name(self) -> str:
        """The file stem of this episode (runner.run_name)."""
        return runner.run_name(
            self.task, self.controller, self.plant, dict(self.task_kwargs), self.seed, self.time_limit
        )


def check_count(n) -> int:
    """``n`` as an int if it is a whole number >= 1; ValueError naming it otherwise."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"--n (the number of episodes) must be a whole number >= 1, got {n!r}")
    return int(n)


def plan(
    task: str,
    n: int,
    *,
    plants: Sequence[str] = ("mujoco",),
    controllers: Sequence[str] = ("proposed",),
    first_seed: int = 0,
    task_kwargs: Mapping[str, Any] | None = None,
    time_limit: float | None = None,
) -> list[Episode]:
    """The episodes of seeds first_seed .. first_seed + n - 1 for every plant and controller."""
    n = check_count(n)
    runner.check_seed(first_seed)
    runner.check_seed(first_seed + n - 1)
    for c in controllers:
        policy_arguments(c)  # ValueError naming an unknown controller
    kwargs = tuple(sorted((task_kwargs or {}).items()))
    for plant in plants:  # bad options fail here, naming the value, before any episode runs
        runner.make_environment(task, plant, seed=first_seed, time_limit=time_limit, task_kwargs=dict(kwargs))
    return [
        Episode(plant, task, c, first_seed + k, kwargs, time_limit)
        for plant in plants
        for c in controllers
        for k in range(n)
    ]


def _simulate(episode: Episode) -> tuple[dict[str, np.ndarray], Any, ControllerPolicy]:
    """Run ``episode`` keeping only the tracking errors: (arrays for the statistics, task, policy)."""
    env = runner.make_environment(
        episode.task,
        episode.plant,
        seed=episode.seed,
        time_limit=episode.time_limit,
        task_kwargs={**dict(episode.task_kwargs), "scenery": False},  # never rendered: the faster model
    )
    controller, policy_kwargs = policy_arguments(episode.controller)
    policy = ControllerPolicy.for_environment(env, controller, **policy_kwargs)
    arrays = runner.run_tracking(env, policy)
    e_y = arrays.pop("e_y")
    # 3-D on the 6-DOF plant, as task.position_error
    arrays["error"] = np.array([math.hypot(*e) for e in zip(arrays["e_x"], e_y, arrays["e_z"])])
    return arrays, env.task, policy


def detection_delays(task, policy: ControllerPolicy) -> dict[str, float]:
    """Per fin fault of ``task`` ("fin 1 jam"): when the policy's detector flagged that fin, in s
    after the fault struck; NaN if it never did (missed), negative if it flagged it before (a false
    alarm that happened to name the right fin). Empty without a detector or a fin fault."""
    if policy.detector is None:
        return {}
    found = policy.detector.detection_times
    return {
        f"fin {f.fin} {f.kind}": found.get(f.fin, math.nan) - f.time
        for f in task.faults
        if f.kind != "thrust_loss"  # the fin detector does not look for the thruster
    }


def false_alarms(task, policy: ControllerPolicy) -> list[int]:
    """The fins the policy's detector flagged that no fault of ``task`` touched."""
    if policy.detector is None:
        return []
    faulty = {f.fin for f in task.faults if f.kind != "thrust_loss"}
    return sorted(fin for fin in policy.detector.detection_times if fin not in faulty)


def run_one(episode: Episode) -> dict[str, Any]:
    """The result row of ``episode``; a divergence or an error is a row too, never an exception."""
    row: dict[str, Any] = dataclasses.asdict(episode)
    row["task_kwargs"] = dict(episode.task_kwargs)
    row["name"] = episode.name  # the file of this row (save_row)
    start = time.perf_counter()
    try:
        arrays, task, policy = _simulate(episode)
    except (DivergenceError, FloatingPointError) as e:
        row.update(status="diverged", message=str(e))
    except Exception as e:  # a failure of one episode must not stop the others
        row.update(status="error", message=f"{type(e).__name__}: {e}", traceback=traceback.format_exc())
    else:
        stats = steady_state_statistics(arrays, task.scenario.steady_state_start)
        row.update(status="ok", message="", **{k: stats[k] for k in ("AVE", "MAX", "STDEV", "samples")})
        row["final_error"] = float(arrays["error"][-1])
        draw = getattr(task, "perturbation", None)
        row["largest_perturbation"] = draw.largest if draw is not None else 0.0
        row["detection_delays"] = detection_delays(task, policy)
        row["false_alarms"] = false_alarms(task, policy)
    row["wall_time"] = time.perf_counter() - start
    return row


def episode_path(out: Path, episode: Episode) -> Path:
    return out / EPISODE_DIR / f"{episode.name}.json"


def pending(out: Path, episodes: Iterable[Episode]) -> list[Episode]:
    """The episodes that have no result file in ``out`` yet (resume)."""
    return [e for e in episodes if not episode_path(out, e).exists()]


def save_row(out: Path, row: Mapping[str, Any]) -> Path:
    """Write one episode's row atomically: a file exists only once the episode finished."""
    path = out / EPISODE_DIR / f"{row['name']}.json"
    return atomic_write_text(path, json.dumps(_jsonable(row), sort_keys=True) + "\n")


def load_rows(out: Path, episodes: Iterable[Episode]) -> list[dict[str, Any]]:
    """The stored rows of ``episodes`` in their order (missing ones left out)."""
    rows = []
    for e in episodes:
        path = episode_path(out, e)
        if path.exists():
            rows.append(json.loads(path.read_text()))
    return rows


def _jsonable(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None if math.isnan(v) else str(v)
    if isinstance(v, Mapping):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    if dataclasses.is_dataclass(v) and not isinstance(v, type):  # e.g. a SensorPreset option
        return _jsonable(dataclasses.asdict(v))
    return v


def run(
    episodes: Sequence[Episode],
    out: str | Path,
    *,
    jobs: int = 1,
    backend: str = "local",
    scheduler: str | None = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Run the ``episodes`` not yet in ``out`` on ``backend`` and return every stored row.

    Rows are saved as each episode finishes, so an interrupted run keeps its finished episodes and
    the next run does only the rest. ``on_row`` is called with each new row (progress).
    """
    out = ensure_writable_dir(out)
    ensure_writable_dir(out / EPISODE_DIR)
    todo = pending(out, episodes)
    for row in mc_backends.map_unordered(run_one, todo, jobs=jobs, backend=backend, scheduler=scheduler):
        save_row(out, row)
        if on_row is not None:
            on_row(row)
    return load_rows(out, episodes)


# ----------------------------------------------------------------------------------------------
# The `xauv montecarlo` subcommand (a plugin of xauv_mj/cli.py).


def _names(text: str) -> tuple[str, ...]:
    return tuple(t.strip() for t in text.split(",") if t.strip())


def _current(text: str) -> list[float]:
    try:
        values = [float(t) for t in text.split(",")]
    except ValueError:
        raise ValueError(f"--current must be vx,vy,vz in m/s, got {text!r}") from None
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ValueError(f"--current must be three finite numbers vx,vy,vz in m/s, got {text!r}")
    return values


def options_from_args(args) -> dict[str, Any]:
    """The task_kwargs of the real-conditions options on the command line."""
    kwargs: dict[str, Any] = {}
    if args.current is not None:
        kwargs["current"] = _current(args.current)
    if args.uncertainty is not None:
        kwargs["uncertainty"] = args.uncertainty
    if args.fin_stall:
        kwargs["fin_stall"] = True
    return kwargs


def add_subcommand(subparsers) -> None:
    """``xauv montecarlo TASK --n N [--plant] [--controller] [--jobs J] [--out DIR] [--backend]``."""
    p = subparsers.add_parser("montecarlo", help="N seeded episodes of a task: table, summary, figures")
    p.add_argument("task", help="task name (see `xauv list`)")
    p.add_argument("--n", type=int, required=True, help="episodes (seeds) per plant and controller, >= 1")
    p.add_argument("--plant", default="mujoco", help="plant, or plants separated by commas (default mujoco)")
    p.add_argument(
        "--controller",
        default="proposed",
        help=f"controller(s) of {', '.join(POLICY_NAMES)}, e.g. proposed,pid",
    )
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel episodes (default: CPUs)")
    p.add_argument("--out", default=None, help="result folder (default montecarlo/TASK); rerun to resume")
    p.add_argument(
        "--backend", default="local", help="local (process pool) | dask (pip install '.[cluster]')"
    )
    p.add_argument(
        "--scheduler", default=None, help="dask: address of an existing scheduler (default: local)"
    )
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the task's)")
    p.add_argument("--uncertainty", type=float, default=None, help="plant uncertainty level, e.g. 0.2")
    p.add_argument("--current", default=None, help="uniform current vx,vy,vz (m/s, paper inertial frame)")
    p.add_argument("--fin-stall", action="store_true", help="stall the fins (MuJoCo plants)")
    p.set_defaults(func=_cli)


def _cli(args) -> int:
    from xauv_mj.experiments.mc_figures import write_figures

    episodes = plan(
        args.task,
        args.n,
        plants=_names(args.plant),
        controllers=_names(args.controller),
        first_seed=args.seed,
        task_kwargs=options_from_args(args),
        time_limit=args.duration,
    )
    out = Path(args.out if args.out is not None else Path("montecarlo") / args.task)
    mc_backends.check_jobs(args.jobs)
    done = len(episodes) - len(pending(ensure_writable_dir(out), episodes))
    print(
        f"{len(episodes)} episodes, {done} already in {out}; running {len(episodes) - done} on {args.backend}"
    )
    count = [done]

    def progress(row):
        count[0] += 1
        if row["status"] != "ok":
            print(
                f"  {row['status']}: seed {row['seed']} {row['controller']} {row['plant']}: {row['message']}"
            )
        if count[0] % max(1, len(episodes) // 10) == 0 or count[0] == len(episodes):
            print(f"  {count[0]}/{len(episodes)} done")

    start = time.perf_counter()
    rows = run(episodes, out, jobs=args.jobs, backend=args.backend, scheduler=args.scheduler, on_row=progress)
    wall = time.perf_counter() - start
    paths = mc_summary.write_outputs(out, rows)
    paths.update(write_figures(out, rows))
    print(mc_summary.summary_markdown(mc_summary.summarize(rows)))
    print(f"wall time {wall:.1f} s; wrote " + ", ".join(str(p) for p in paths.values()))
    return 0
