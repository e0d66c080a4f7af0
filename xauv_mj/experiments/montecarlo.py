"""Monte Carlo: N seeded episodes of (plant, task, policy), streamed to disk, resumable.

An episode is an :class:`~xauv_mj.experiments.episode.Episode`; everything random in it (the start,
sensor noise, the plant's perturbation, fault times) comes from its seed, so one episode gives
the same row wherever and whenever it runs. The executor (xauv_mj/experiments/executor.py) runs
them on a process pool or Dask and stores each finished episode's row
(:data:`~xauv_mj.experiments.measures.SUMMARY`) as one file in ``OUT/episodes/``; a rerun reads
back the valid ones and runs the rest. A diverging episode is a row with status ``diverged`` and
its seed; it never stops the others. The table and summary are :mod:`xauv_mj.experiments.mc_summary`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from xauv_mj.experiments import arguments, executor, mc_summary
from xauv_mj.experiments.episode import Episode, check_seed
from xauv_mj.experiments.files import default_output, ensure_writable_dir
from xauv_mj.experiments.measures import SUMMARY

EPISODE_DIR = "episodes"
DEFAULT_OUT = default_output("montecarlo")


def check_count(n, name: str = "--n (the number of episodes)") -> int:
    """``n`` as an int if it is a whole number >= 1; ValueError naming it otherwise."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"{name} must be a whole number >= 1, got {n!r}")
    return int(n)


def _names(kind: str, names) -> tuple[str, ...]:
    """``names`` (a sequence, not a string) as a non-empty tuple; ValueError naming ``kind`` otherwise."""
    if isinstance(names, str):
        raise ValueError(f"{kind} must be a sequence of names, got the string {names!r} (write ({names!r},))")
    names = tuple(names)
    if not names:
        raise ValueError(f"{kind} must name at least one, got an empty list")
    return names


def plan(
    task: str,
    n: int,
    *,
    plants: Sequence[str] = ("mujoco",),
    policies: Sequence[str] = ("auto",),
    first_seed: int = 0,
    options: Mapping[str, Any] | None = None,
    duration: float | None = None,
    sensors: Any = None,
    policy_options: Mapping[str, Any] | None = None,
) -> list[Episode]:
    """The episodes of seeds first_seed .. first_seed + n - 1 for every plant and policy; every
    name and value checked (one environment built per plant) before any episode runs."""
    n = check_count(n)
    check_seed(first_seed)
    check_seed(first_seed + n - 1)
    plants, policies = _names("plants", plants), _names("policies", policies)
    common = dict(
        duration=duration, sensors=sensors, options=options or {}, policy_options=policy_options or {}
    )
    for plant in plants:  # bad options fail here, naming the value, before any episode runs
        Episode(task, plant, policies[0], first_seed, **common).environment()
    return [
        Episode(task, plant, policy, first_seed + k, **common)
        for plant in plants
        for policy in policies
        for k in range(n)
    ]


def run(
    episodes: Sequence[Episode],
    out: str | Path,
    *,
    jobs: int = 1,
    backend: str = "local",
    scheduler: str | None = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
    progress: bool = False,
) -> list[dict[str, Any]]:
    """The rows of ``episodes``: those stored in ``out`` read back, the rest run on ``backend``.

    Rows are stored as each episode finishes, so an interrupted run keeps its finished episodes and
    the next run does only the rest. ``on_row`` is called with each new row; ``progress`` shows
    the episodes done on stderr (a bar on a terminal, a line every 10 s elsewhere).
    """
    folder = ensure_writable_dir(Path(ensure_writable_dir(out)) / EPISODE_DIR)

    def new_row(result: executor.Result) -> None:
        if on_row is not None and not result.cached:
            on_row(result.value)

    results = executor.execute(
        episodes,
        measure=SUMMARY,
        store=folder,
        jobs=jobs,
        backend=backend,
        scheduler=scheduler,
        on_result=new_row,
        progress=progress,
    )
    return [r.value for r in results]


def stored(out: str | Path, episodes: Sequence[Episode]) -> int:
    """How many of ``episodes`` have a valid row in ``out`` already (a bad one is named when the
    run reads it back)."""
    store = executor.Store(Path(out) / EPISODE_DIR, SUMMARY)
    return sum(store.load(e, warn=False) is not None for e in episodes)


# ----------------------------------------------------------------------------------------------
# The `xauv montecarlo` subcommand (a plugin of xauv_mj/cli.py).


def add_subcommand(subparsers) -> None:
    """``xauv montecarlo TASK --n N [episode options] [--jobs J] [--out DIR] [--backend B]``."""
    p = subparsers.add_parser("montecarlo", help="N seeded episodes of a task: table, summary, figures")
    p.add_argument("task", help="task name (see `xauv list`)")
    p.add_argument("--n", type=int, required=True, help="episodes (seeds) per plant and policy, >= 1")
    arguments.add_episode_arguments(p, many=True)
    p.add_argument(
        "--out",
        type=arguments.folder,
        default=None,
        help=f"result folder (default {DEFAULT_OUT}/TASK); rerun to resume",
    )
    arguments.add_backend_arguments(p)
    p.set_defaults(func=_cli)


def _cli(args) -> int:
    from xauv_mj.experiments.mc_figures import write_figures

    executor.check_jobs(args.jobs)
    executor.check_backend(args.backend, args.scheduler)
    e = arguments.episode_fields(args)
    episodes = plan(
        args.task,
        args.n,
        plants=e["plants"],
        policies=e["policies"],
        first_seed=e["seed"],
        options=e["options"],
        duration=e["duration"],
        sensors=e["sensors"],
        policy_options=e["policy_options"],
    )
    out = Path(args.out if args.out is not None else Path(DEFAULT_OUT) / args.task)
    done = stored(out, episodes)
    print(
        f"{len(episodes)} episodes, {done} already in {out}; running {len(episodes) - done} on {args.backend}",
        flush=True,
    )

    def failures(row):
        if row["status"] != "ok":
            first = row["message"].splitlines()[0][:200]
            print(
                f"  {row['status']}: seed {row['seed']} {row['policy']} {row['plant']}: {first}", flush=True
            )

    start = time.perf_counter()
    kwargs = dict(
        jobs=args.jobs,
        backend=args.backend,
        scheduler=args.scheduler,
        on_row=failures,
        progress=not args.no_progress,
    )
    rows = run(episodes, out, **kwargs)
    wall = time.perf_counter() - start
    paths = mc_summary.write_outputs(out, rows)
    paths.update(write_figures(out, rows))
    print(mc_summary.summary_markdown(mc_summary.summarize(rows)))
    print(f"wall time {wall:.1f} s; wrote " + ", ".join(str(p) for p in paths.values()))
    return 0
