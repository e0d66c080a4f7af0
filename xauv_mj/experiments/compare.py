"""One task, one controller, several plants: the runs, their statistics side by side, the largest gap, the figures.

``xauv compare TASK [--plants mujoco,paper,mujoco-6dof] [--policy] [--video] [--out DIR]``
runs the task's episode on each plant through the executor, prints the steady-state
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

from xauv_mj.errors import DivergenceError
from xauv_mj.experiments import arguments, executor, ghosts
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.files import default_output
from xauv_mj.experiments.logs import EpisodeLog
from xauv_mj.experiments.palette import plant_colour
from xauv_mj.experiments.render import VideoOptions
from xauv_mj.tasks.scenarios import STEADY_STATE_START

DEFAULT_PLANTS = ("mujoco", "paper", "mujoco-6dof")
DEFAULT_OUT = default_output("compare")


def check_episodes(episodes: Sequence[Episode]) -> tuple[Episode, ...]:
    """``episodes`` as a tuple; ValueError unless they are at least two, on different plants, and
    the same episode otherwise (task, policy, seed, duration, options)."""
    episodes = tuple(episodes)
    if len(episodes) < 2:
        raise ValueError(f"a comparison needs at least two plants, got {[e.plant for e in episodes]}")
    plants = [e.plant for e in episodes]
    repeated = sorted({p for p in plants if plants.count(p) > 1})
    if repeated:
        raise ValueError(f"plant(s) {repeated} listed more than once in {plants}")
    first = episodes[0]
    for e in episodes[1:]:
        if e.replace(plant=first.plant) != first:
            raise ValueError(f"the compared episodes must differ only in their plant: {first!r} and {e!r}")
    return episodes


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


def statistics_table(logs: Mapping[str, EpisodeLog]) -> str:
    """The plants' steady-state AVE, MAX, STDEV (3-D on the 6-DOF plant), lateral AVE and final
    error (cm) side by side, one column per plant, and each run's wall time."""
    plants = list(logs)
    stats = {p: log.statistics() for p, log in logs.items()}
    rows = [
        *((f"{k} cm", [100.0 * stats[p].get(k, 0.0) for p in plants]) for k in ("AVE", "MAX", "STDEV")),
        ("lateral cm", [100.0 * stats[p].get("AVE_y", 0.0) for p in plants]),
        ("final cm", [100.0 * float(logs[p]["error"][-1]) for p in plants]),
        ("wall s", [logs[p].meta.get("wall_time", math.nan) for p in plants]),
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

    logs: dict[str, EpisodeLog]
    gap: Gap
    files: list[str]
    diverged: dict[str, str] = dataclasses.field(default_factory=dict)  # plant -> what ended it early
    flown: dict[str, str] = dataclasses.field(default_factory=dict)  # plant -> the policy that flew


def compare(
    episodes: Sequence[Episode],
    *,
    out_dir: str | os.PathLike = DEFAULT_OUT,
    video: VideoOptions | bool | None = None,
    progress: bool = False,
) -> Comparison:
    """Run ``episodes`` (one task on several plants, :func:`check_episodes`); save logs, figures
    and (with ``video``) the comparison MP4 in ``out_dir``. Bad input raises ValueError naming it."""
    episodes = check_episodes(episodes)
    options = video if isinstance(video, VideoOptions) else (VideoOptions(camera="follow") if video else None)
    if options is not None and options.camera not in ghosts.CAMERAS:
        raise ValueError(
            f"unknown comparison camera {options.camera!r}; expected one of {list(ghosts.CAMERAS)}"
        )
    store = executor.Store(Path(out_dir))
    logs, diverged, files = {}, {}, []
    for e in episodes:
        logs[e.plant], error = _run_plant(e, store, progress)
        files.append(str(store.partial_path(e) if error else store.path(e)))
        if error:
            diverged[e.plant] = error
    first = episodes[0]
    stem = "compare_" + first.name[: -len(first.plant)] + "+".join(logs)
    title = f"{first.task}, {first.policy} policy"
    files += _figures(logs, store.folder, stem, title)
    if options is not None:
        files.append(str(ghosts.render_comparison(logs, store.folder / f"{stem}.mp4", options, title=title)))
    flown = {p: log.meta["flown"]["policy"] for p, log in logs.items()}
    return Comparison(logs, largest_gap(logs), files, diverged, flown)


def _run_plant(episode: Episode, store, progress: bool) -> tuple[EpisodeLog, str]:
    """One plant's log, and '' or the divergence that ended it early: then its log is the rows it
    had (the executor's ``.partial.npz``), so the other plants are compared with it up to that time."""
    try:
        (result,) = executor.execute([episode], store=store, resume=False, progress=progress)
        return result.value, ""
    except DivergenceError as e:
        path = store.partial_path(episode)
        if not path.exists():
            raise
        log = EpisodeLog.load(path)
        return log, f"diverged at t = {float(log['t'][-1]):.2f} s: {e}"


def _figures(logs, out, stem: str, title: str) -> list[str]:
    from xauv_mj.experiments.reproduction.figures import plant_overlay, trajectories

    colours = {p: plant_colour(p, i)[0] for i, p in enumerate(logs)}  # as in the video
    return [
        plant_overlay(out / f"{stem}_plants.png", logs, title),
        trajectories(out / f"{stem}_paths.png", logs, colours, title),
    ]


def report(comparison: Comparison) -> str:
    """The text ``xauv compare`` prints: the statistics table, the policies flown, the largest gap."""
    g = comparison.gap
    text = statistics_table(comparison.logs)
    text += "flown: " + ", ".join(f"{p} {f}" for p, f in comparison.flown.items()) + "\n"
    if any(not math.isfinite(log.statistics()["AVE"]) for log in comparison.logs.values()):
        text += f"(steady-state statistics need t >= {STEADY_STATE_START:g} s; this run was shorter)\n"
    for plant, why in comparison.diverged.items():
        text += f"{plant} {why}; the comparison runs to there\n"
    text += f"largest gap: {g.distance:.3f} m between {g.plants[0]} and {g.plants[1]} at t = {g.time:.2f} s\n"
    return text


# ----------------------------------------------------------------------------------------------
# The ``xauv compare`` subcommand (a plugin of xauv_mj.cli).


def add_subcommand(subparsers) -> None:
    """``xauv compare TASK [--plants a,b,...] [episode options] [--video] [--camera] [--out] ...``."""
    p = subparsers.add_parser(
        "compare", help="one task on several plants: statistics, figures, a ghost video"
    )
    p.add_argument("task", help="task name (see `xauv list`)")
    p.add_argument(
        "--plants",
        default=",".join(DEFAULT_PLANTS),
        help=f"comma-separated plants, at least two (default {','.join(DEFAULT_PLANTS)})",
    )
    arguments.add_episode_arguments(p, plant=False)
    p.add_argument("--video", action="store_true", help="also render one MP4 of every plant")
    p.add_argument(
        "--out", type=arguments.folder, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT}/)"
    )
    arguments.add_progress_argument(p)
    arguments.add_video_arguments(p, camera="follow")
    p.set_defaults(func=_cli)


def _cli(args) -> int:
    """Run the comparison of ``args``; a bad value raises ValueError (the CLI's exit code 2)."""
    fields = arguments.episode_fields(args)
    episodes = [Episode(args.task, plant, **fields) for plant in parse_plants(args.plants)]
    video = arguments.video_options(args) if args.video else None
    result = compare(episodes, out_dir=args.out, video=video, progress=not args.no_progress)
    print(report(result), end="")
    for f in result.files:
        print(f"wrote {f}")
    return 0
