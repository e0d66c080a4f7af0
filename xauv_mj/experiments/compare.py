"""One task, one controller, several plants: the runs, their statistics side by side, the largest gap, the figures.

``xauv compare TASK [--plants mujoco,paper,mujoco-6dof] [--controller] [--video] [--out DIR]``
runs the task on each plant with :func:`xauv_mj.experiments.runner.run`, prints the steady-state
statistics of each plant in one table and the largest distance between two plants' vehicles with
its time, and draws the plant overlay (error, pitch, thrust, 6-DOF lateral motion) and the paths.
With ``--video`` every plant is shown in one MP4 (:mod:`xauv_mj.experiments.ghosts`).
"""

from __future__ import annotations

import dataclasses
import io
import math
import os
from collections.abc import Mapping, Sequence
from itertools import combinations
from pathlib import Path

import numpy as np

from xauv_mj import tasks
from xauv_mj.control.paper.controllers import CONTROLLERS
from xauv_mj.errors import DivergenceError
from xauv_mj.experiments import ghosts, runner
from xauv_mj.experiments.files import check_folder_name, ensure_writable_dir
from xauv_mj.experiments.logs import EpisodeLog
from xauv_mj.experiments.render import VideoOptions
from xauv_mj.tasks.scenarios import STEADY_STATE_START, check_time_limit

DEFAULT_PLANTS = ("mujoco", "paper", "mujoco-6dof")
DEFAULT_OUT = "renders/compare"


def check_plants(task: str, plants: Sequence[str]) -> tuple[str, ...]:
    """``plants`` as a tuple; ValueError naming an unknown or repeated plant, fewer than two, or a
    plant whose suite does not offer ``task``."""
    plants = tuple(plants)
    for p in plants:
        tasks.check_plant(p)
    repeated = sorted({p for p in plants if plants.count(p) > 1})
    if repeated:
        raise ValueError(f"plant(s) {repeated} listed more than once in {list(plants)}")
    if len(plants) < 2:
        raise ValueError(f"a comparison needs at least two plants, got {list(plants)}")
    for p in plants:
        suite = tasks.plant_module(p).SUITE
        if task not in suite:
            raise ValueError(f"task {task!r} is not offered by plant {p!r}; it offers {list(suite)}")
    return plants


def parse_plants(text: str) -> tuple[str, ...]:
    """The plants of a comma-separated ``--plants`` value (names stripped, empty items dropped)."""
    return tuple(p.strip() for p in text.split(",") if p.strip())


@dataclasses.dataclass(frozen=True)
class Gap:
    """The largest distance between two plants' vehicles over an episode."""

    plants: tuple[str, str]
    distance: float  # m, between the hull origins (centres of buoyancy)
    time: float  # s


def largest_gap(logs: Mapping[str, Mapping[str, np.ndarray]]) -> Gap:
    """The pair of plants whose vehicles are farthest apart at some time, that distance and time.

    Positions are paper-frame (x, y, depth); planar plants have y = 0. Logs of different lengths
    are compared over their common rows.
    """
    if len(logs) < 2:
        raise ValueError(f"a gap needs at least two logs, got {list(logs)}")
    positions = {p: ghosts.world_positions(log) for p, log in logs.items()}
    best = Gap(("", ""), -math.inf, math.nan)
    for a, b in combinations(logs, 2):
        n = min(len(positions[a]), len(positions[b]))
        d = np.linalg.norm(positions[a][:n] - positions[b][:n], axis=1)
        k = int(np.argmax(d))
        if d[k] > best.distance:
            best = Gap((a, b), float(d[k]), float(np.asarray(logs[a]["t"])[k]))
    return best


def statistics_table(results: Mapping[str, runner.EpisodeResult]) -> str:
    """The plants' steady-state AVE, MAX, STDEV and final error (cm) side by side, one column per plant."""
    plants = list(results)
    rows = [
        ("AVE cm", [100.0 * r.statistics["AVE"] for r in results.values()]),
        ("MAX cm", [100.0 * r.statistics["MAX"] for r in results.values()]),
        ("STDEV cm", [100.0 * r.statistics["STDEV"] for r in results.values()]),
        ("final cm", [100.0 * float(r.log["error"][-1]) for r in results.values()]),
        ("wall s", [r.wall_time for r in results.values()]),
    ]
    width = max(12, *(len(p) + 2 for p in plants))
    out = io.StringIO()
    out.write(f"{'':<10}" + "".join(f"{p:>{width}}" for p in plants) + "\n")
    for label, values in rows:
        cells = "".join(f"{v:>{width}.2f}" if math.isfinite(v) else f"{'n/a':>{width}}" for v in values)
        out.write(f"{label:<10}{cells}\n")
    return out.getvalue()


@dataclasses.dataclass
class Comparison:
    """What :func:`compare` ran and wrote."""

    results: dict[str, runner.EpisodeResult]
    gap: Gap
    files: list[str]
    diverged: dict[str, str] = dataclasses.field(default_factory=dict)  # plant -> what ended it early

    @property
    def logs(self) -> dict[str, runner.EpisodeLog]:
        return {p: r.log for p, r in self.results.items()}


def compare(
    task: str,
    plants: Sequence[str] = DEFAULT_PLANTS,
    controller: str = "proposed",
    *,
    out_dir: str | os.PathLike = DEFAULT_OUT,
    seed: int = 0,
    time_limit: float | None = None,
    video: VideoOptions | bool | None = None,
    progress: bool = False,
) -> Comparison:
    """Run ``task`` with ``controller`` on every plant of ``plants``; save logs, figures and (with
    ``video``) the comparison MP4 in ``out_dir``. Bad input raises ValueError naming it."""
    plants = check_plants(task, plants)
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; expected one of {list(CONTROLLERS)}")
    options = video if isinstance(video, VideoOptions) else (VideoOptions(camera="follow") if video else None)
    if options is not None and options.camera not in ghosts.CAMERAS:
        raise ValueError(
            f"unknown comparison camera {options.camera!r}; expected one of {list(ghosts.CAMERAS)}"
        )
    out = ensure_writable_dir(out_dir)
    results, diverged = {}, {}
    for p in plants:
        results[p], error = _run_plant(task, controller, p, seed, time_limit, out, progress)
        if error:
            diverged[p] = error
    logs = {p: r.log for p, r in results.items()}
    stem = "compare_" + runner.run_name(task, controller, "+".join(plants), seed=seed, time_limit=time_limit)
    files = [r.files["log"] for r in results.values()]
    files += _figures(logs, out, stem, f"{task}, {controller} controller")
    if options is not None:
        title = f"{task}, {controller}"
        files.append(str(ghosts.render_comparison(logs, out / f"{stem}.mp4", options, title=title)))
    return Comparison(results, largest_gap(logs), files, diverged)


def _run_plant(task, controller, plant, seed, time_limit, out, progress) -> tuple[runner.EpisodeResult, str]:
    """One plant's run, and '' or the divergence that ended it early: then its log is the rows it
    had (the runner's ``.partial.npz``), so the other plants are compared with it up to that time."""
    partial: list[Path] = []
    try:
        res = runner.run(
            task,
            controller,
            plant,
            seed=seed,
            time_limit=time_limit,
            out_dir=out,
            progress=progress,
            on_partial=partial.append,
        )
        return res, ""
    except DivergenceError as e:
        if not partial:
            raise
        log = EpisodeLog.load(partial[0])
        t_end = float(log["t"][-1])
        res = runner.EpisodeResult(log, log.statistics(), math.nan, math.nan, {"log": str(partial[0])})
        return res, f"diverged at t = {t_end:.2f} s: {e}"


def _figures(logs, out, stem: str, title: str) -> list[str]:
    from xauv_mj.experiments.reproduction.figures import PLANT_COLOURS, plant_overlay, trajectories

    colours = {p: PLANT_COLOURS.get(p, "black") for p in logs}
    return [
        plant_overlay(out / f"{stem}_plants.png", logs, title),
        trajectories(out / f"{stem}_paths.png", logs, colours, title),
    ]


def report(comparison: Comparison) -> str:
    """The text ``xauv compare`` prints: the statistics table and the largest gap."""
    g = comparison.gap
    text = statistics_table(comparison.results)
    if any(not math.isfinite(r.statistics["AVE"]) for r in comparison.results.values()):
        text += f"(steady-state statistics need t >= {STEADY_STATE_START:g} s; this run was shorter)\n"
    for plant, why in comparison.diverged.items():
        text += f"{plant} {why}; the comparison runs to there\n"
    text += f"largest gap: {g.distance:.3f} m between {g.plants[0]} and {g.plants[1]} at t = {g.time:.2f} s\n"
    return text


# ----------------------------------------------------------------------------------------------
# The ``xauv compare`` subcommand (a plugin of xauv_mj.cli).


def add_subcommand(subparsers) -> None:
    """``xauv compare TASK [--plants a,b,...] [--controller] [--video] [--camera] [--out] ...``."""
    p = subparsers.add_parser(
        "compare", help="one task on several plants: statistics, figures, a ghost video"
    )
    p.add_argument("task", help="task name (see `xauv list`)")
    p.add_argument(
        "--plants",
        default=",".join(DEFAULT_PLANTS),
        help=f"comma-separated plants, at least two (default {','.join(DEFAULT_PLANTS)})",
    )
    p.add_argument("--controller", default="proposed", help=f"{' | '.join(CONTROLLERS)} (default proposed)")
    p.add_argument("--video", action="store_true", help="also render one MP4 of every plant")
    p.add_argument("--camera", default="follow", help="follow (default: keeps every vehicle in view) | side")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT}/)")
    p.add_argument("--seed", type=int, default=0, help="task random seed (default 0)")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the task's)")
    p.add_argument("--width", type=int, default=640, help="video width in pixels (default 640)")
    p.add_argument("--height", type=int, default=480, help="video height in pixels (default 480)")
    p.add_argument("--fps", type=float, default=30.0, help="video frames per second (default 30)")
    p.add_argument("--speedup", type=float, default=7.5, help="simulated s per video s (default 7.5)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cli)


def _cli(args) -> int:
    """Run the comparison of ``args``; a bad value raises ValueError (the CLI's exit code 2)."""
    check_folder_name(args.out)
    duration = None if args.duration is None else check_time_limit(args.duration)
    runner.check_seed(args.seed)
    video = None
    if args.video:
        video = VideoOptions(
            width=args.width, height=args.height, fps=args.fps, speedup=args.speedup, camera=args.camera
        )
    result = compare(
        args.task,
        parse_plants(args.plants),
        args.controller,
        out_dir=args.out,
        seed=args.seed,
        time_limit=duration,
        video=video,
        progress=not args.no_progress,
    )
    print(report(result), end="")
    for f in result.files:
        print(f"wrote {f}")
    return 0
