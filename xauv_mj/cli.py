"""The ``xauv`` command: list the tasks, run one (or the stuck-angle sweep), make the demo.

Exit codes: 0 success; 2 a usage error (an unknown task, controller or plant, a bad option value,
an --out that is not a writable folder); 1 a run that failed (diverged, no renderer, a result file
that cannot be written or read back: the message names the path); 128 + the signal number when
interrupted by SIGINT (130), SIGHUP (129) or SIGTERM (143), after keeping the finished results and
the partial log of the episode in progress; 141 (128 + SIGPIPE) when the reader of the output went
away, as for a Unix tool killed by SIGPIPE (``xauv list | head -1``), and silently.
Subcommands are built by the ``_add_*`` functions listed in ``_SUBCOMMANDS``; a module of
``_PLUGIN_MODULES`` that defines ``add_subcommand(subparsers)`` adds its own (e.g. ``reproduce``).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import importlib
import io
import math
import os
import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from xauv_mj import tasks
from xauv_mj.control import registry
from xauv_mj.errors import DivergenceError
from xauv_mj.experiments import arguments, compare, executor, progress, signals
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.files import atomic_write_text, default_output
from xauv_mj.tasks.scenarios import STEADY_STATE_START

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
EXIT_SIGNAL_BASE = 128  # the shell's convention: a process ended by signal n exits 128 + n
EXIT_BROKEN_PIPE = EXIT_SIGNAL_BASE + 13  # SIGPIPE (13 on Linux and macOS; Windows has no SIGPIPE)
_PLUGIN_MODULES = (
    "xauv_mj.experiments.reproduction",
    "xauv_mj.experiments.viewer",
    "xauv_mj.experiments.compare",
    "xauv_mj.experiments.trim_map",
    "xauv_mj.experiments.montecarlo",
    "xauv_mj.experiments.real_conditions",
)
_DEFAULT_OUT = default_output()


class UsageError(ValueError):
    """Bad input on the command line (exit code 2)."""


# ----------------------------------------------------------------------------------------------
# list


def _add_list(sub) -> None:
    p = sub.add_parser("list", help="list the tasks and the plants they run on")
    p.add_argument(
        "--tag", help="only tasks with this tag (paper, nominal, disturbance, stuck, sweep, random)"
    )
    p.set_defaults(func=_cmd_list)


def _cmd_list(args) -> int:
    names = list(tasks.TASK_NAMES)
    if args.tag is not None:
        if args.tag not in tasks.TAGS:
            raise UsageError(f"unknown tag {args.tag!r}; expected one of {list(tasks.TAGS)}")
        tagged = tasks.mujoco_6dof.SUITE.tagged(args.tag)
        names = [n for n in names if n in tagged]
    width = max(len(n) for n in names)
    print(f"{'task':<{width}}  description")
    for n in names:
        print(f"{n:<{width}}  {tasks.describe(n)}")
    print()
    print("plants:   " + ", ".join(tasks.PLANTS))
    width = max(len(n) for n in registry.NAMES)
    print("policies:")
    for name, entry in registry.POLICIES.items():
        print(f"  {name:<{width}}  {entry.description}")
    print(f"stuck_sweep angles (deg): {', '.join(f'{a:g}' for a in tasks.SWEEP_ANGLES_DEG)}")
    common = sorted(set(tasks.common.COMMON_OPTIONS) - {"random", "time_limit", "sensors", "scenery"})
    print("task options (xauv run TASK --option KEY=VALUE): every task takes " + ", ".join(common))
    return EXIT_OK


# ----------------------------------------------------------------------------------------------
# run


def _add_run(sub) -> None:
    p = sub.add_parser("run", help="run one task and print its steady-state statistics")
    p.add_argument(
        "task", help="task name (see `xauv list`); stuck_sweep without --angle runs the whole sweep"
    )
    arguments.add_episode_arguments(p)
    p.add_argument("--video", action="store_true", help="also render an MP4")
    p.add_argument(
        "--out", type=arguments.folder, default=_DEFAULT_OUT, help=f"output folder (default {_DEFAULT_OUT}/)"
    )
    arguments.add_progress_argument(p)
    arguments.add_video_arguments(p)
    p.set_defaults(func=_cmd_run)


def _fmt_cm(v: float | None) -> str:
    if v is None:
        return "-"  # a vertical-plane plant has no lateral deviation
    return "n/a" if not math.isfinite(v) else f"{100.0 * v:.2f}"


def summary_table(rows: Sequence[dict]) -> str:
    """A fixed-width table of runs: steady-state AVE, MAX, STDEV (cm; 3-D on the 6-DOF plant), the
    lateral deviation's AVE, the final error, wall time, speed."""
    head = (
        "task",
        "plant",
        "policy",
        "AVE cm",
        "MAX cm",
        "STDEV cm",
        "lateral cm",
        "final cm",
        "wall s",
        "x real time",
    )
    body = [
        (
            r["task"],
            r["plant"],
            r["policy"],
            *(_fmt_cm(r[k]) for k in ("AVE", "MAX", "STDEV", "AVE_y", "final")),
            f"{r['wall_time']:.2f}",
            f"{r['real_time_factor']:.0f}",
        )
        for r in rows
    ]
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(head)]
    out = io.StringIO()
    out.write("  ".join(h.ljust(w) for h, w in zip(head, widths)).rstrip() + "\n")
    out.write("  ".join("-" * w for w in widths) + "\n")
    for b in body:
        out.write("  ".join(c.ljust(w) for c, w in zip(b, widths)).rstrip() + "\n")
    return out.getvalue()


def _row(episode: Episode, log) -> dict:
    """The summary_table row of one finished episode's log."""
    s, meta = log.statistics(), log.meta
    label = episode.task
    if "angle_deg" in dict(episode.options):
        label += f" fin {dict(episode.options).get('fin', 1)} {dict(episode.options)['angle_deg']:+g} deg"
    flown = meta["flown"]["policy"]
    policy = episode.policy if flown == episode.policy else f"{episode.policy}: {flown}"
    return {
        "task": label,
        "plant": episode.plant,
        "policy": policy,
        **{k: s.get(k) for k in ("AVE", "MAX", "STDEV", "AVE_y")},
        "final": s["final_error"],
        "reason": meta["flown"]["reason"],
        "wall_time": meta["wall_time"],
        "real_time_factor": meta["real_time_factor"],
    }


def _run_episodes(args) -> list[Episode]:
    """The episodes of ``xauv run``: one, or the stuck-angle sweep when stuck_sweep has no --angle."""
    fields = arguments.episode_fields(args)
    episode = Episode(args.task, **fields)
    if args.task != "stuck_sweep" or args.angle is not None:
        return [episode]
    options = dict(episode.options)
    return [episode.replace(options={**options, "angle_deg": float(a)}) for a in tasks.SWEEP_ANGLES_DEG]


def _sweep_name(episode: Episode) -> str:
    """The sweep's name: its first episode's without the angle."""
    options = {k: v for k, v in episode.options if k != "angle_deg"}
    return episode.replace(options=options).name


def _write_rows(path: Path, rows: Sequence[dict]) -> None:
    """``rows`` (summary_table's) as CSV at ``path``, atomically."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(path, buf.getvalue())


def _say_partial(path) -> None:
    progress.say(f"xauv: the episode in progress is kept in {path}")


def _cmd_run(args) -> int:
    episodes = _run_episodes(args)
    video = arguments.video_options(args) if args.video else None
    store = executor.Store(Path(args.out), compress=True)
    rows, files = [], []

    def keep(result: executor.Result) -> None:
        rows.append(_row(result.episode, result.value))
        files.append(str(result.path))
        files.extend([result.value.meta["video"]] if "video" in result.value.meta else [])
        if len(episodes) > 1:  # the sweep's summary grows as it goes, so an interrupted sweep keeps it
            _write_rows(store.folder / f"{_sweep_name(episodes[0])}_summary.csv", rows)

    try:
        executor.execute(
            episodes, store=store, resume=False, progress=not args.no_progress, video=video, on_result=keep
        )
    except BaseException:
        for e in episodes:
            if store.partial_path(e).exists():
                _say_partial(store.partial_path(e))
        raise
    print(summary_table(rows), end="")
    for r, e in zip(rows, episodes):
        if r["policy"] != e.policy:
            print(f"{r['policy']}: {r['reason']}")
    if any(not math.isfinite(r["AVE"]) for r in rows):
        print(f"(steady-state statistics need t >= {STEADY_STATE_START:g} s; this run was shorter)")
    for f in files:
        print(f"wrote {f}")
    return EXIT_OK


# ----------------------------------------------------------------------------------------------
# demo


def _add_demo(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="the nominal paper scenario (an MP4 and a tracking plot) and case 5 on three plants in one MP4",
    )
    p.add_argument(
        "--out", type=arguments.folder, default=_DEFAULT_OUT, help=f"output folder (default {_DEFAULT_OUT}/)"
    )
    p.add_argument(
        "--plant",
        default="mujoco",
        help=f"plant of the first clip: {' | '.join(tasks.PLANTS)} (default mujoco)",
    )
    p.add_argument(
        "--policy",
        "--controller",
        dest="policy",
        default="auto",
        help=f"{' | '.join(registry.NAMES)} (default auto)",
    )
    p.add_argument(
        "--duration",
        type=arguments.duration,
        default=None,
        help="simulated seconds (default 150; the comparison clip at most 60)",
    )
    p.add_argument("--no-video", action="store_true", help="skip the videos (plot only)")
    arguments.add_progress_argument(p)
    arguments.add_video_arguments(p)
    p.set_defaults(func=_cmd_demo)


def _cmd_demo(args) -> int:
    from xauv_mj.experiments.reproduction.figures import tracking_plot  # matplotlib: only when drawing

    episode = Episode("nominal", args.plant, args.policy, duration=args.duration)
    video = None if args.no_video else arguments.video_options(args)
    t0 = time.perf_counter()
    store = executor.Store(Path(args.out))
    (result,) = executor.execute(
        [episode], store=store, resume=False, progress=not args.no_progress, video=video
    )
    log = result.value
    png = tracking_plot(
        log,
        store.folder / f"{episode.name}_tracking.png",
        f"nominal sinusoid, {args.policy} policy, {args.plant} plant",
    )
    print(summary_table([_row(episode, log)]), end="")
    if "video" in log.meta:
        print(f"video:         {log.meta['video']}")
    print(f"tracking plot: {png}")
    print(f"episode log:   {result.path}")
    if video is not None:
        print(f"comparison:    {_demo_comparison(args, store.folder)}")
    print(f"demo took {time.perf_counter() - t0:.1f} s")
    return EXIT_OK


_DEMO_COMPARISON = ("case5", ("mujoco", "mujoco-6dof", "paper"), 60.0)  # task, plants, simulated s


def _demo_comparison(args, out) -> str:
    """The demo's second clip: case 5 on the planar and 6-DOF plants with the paper ODE as a ghost."""
    task, plants, duration = _DEMO_COMPARISON
    if args.duration is not None:
        duration = min(duration, args.duration)
    options = dataclasses.replace(arguments.video_options(args), camera="follow")
    episodes = [Episode(task, plant, args.policy, duration=duration) for plant in plants]
    result = compare.compare(episodes, out_dir=out, video=options)
    print(compare.report(result), end="")
    return next(f for f in result.files if f.endswith(".mp4"))


# ----------------------------------------------------------------------------------------------

_SUBCOMMANDS = (_add_list, _add_run, _add_demo)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's usage errors: exit 2 with the usage line
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"xauv: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand (plugins included)."""
    parser = _Parser(
        prog="xauv", description="X-rudder AUV on MuJoCo: the Xia et al. (2020) controller and tasks."
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for add in _SUBCOMMANDS:
        add(sub)
    for module in _PLUGIN_MODULES:
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as e:
            if e.name == module:
                continue
            progress.say(f"xauv: warning: the subcommands of {module} are unavailable: {e}")
            continue
        except Exception as e:
            print(
                f"xauv: warning: the subcommands of {module} are unavailable: {type(e).__name__}: {e}",
                file=sys.stderr,
            )
            continue
        add = getattr(mod, "add_subcommand", None)
        if add is not None:
            add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``xauv`` console script; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse's --help (0) and usage errors (2), as a return value
        return int(e.code or 0)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    with signals.stopping():
        try:
            return _run_command(args)
        except KeyboardInterrupt as e:  # a signal as the command returned
            return _interrupted(e)


def _interrupted(e: KeyboardInterrupt) -> int:
    """The exit code of a run stopped by ``e`` (128 + its signal), said on stderr."""
    signum = e.signum if isinstance(e, signals.Stopped) else signal.SIGINT
    progress.say(f"xauv: interrupted ({signal.Signals(signum).name}); finished results are kept")
    return EXIT_SIGNAL_BASE + signum


def _run_command(args) -> int:
    """``args.func(args)`` with every failure turned into a message on stderr and an exit code."""
    try:
        code = int(args.func(args) or EXIT_OK)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return code
    except KeyboardInterrupt as e:
        return _interrupted(e)
    except BrokenPipeError:
        # Nobody reads stdout any more: point it at /dev/null so the interpreter's last flush is quiet.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except DivergenceError as e:
        progress.say(f"xauv: error: the simulation diverged: {e}")
        return EXIT_FAILED
    except ValueError as e:
        progress.say(f"xauv: error: {e}")
        return EXIT_USAGE
    except OSError as e:  # a result file that cannot be written or read: str(e) names the path
        progress.say(f"xauv: error: {e}")
        return EXIT_FAILED
    except Exception as e:
        progress.say(f"xauv: error: {type(e).__name__}: {e}")
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
