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
import contextlib
import dataclasses
import importlib
import io
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator, Sequence

from xauv_mj import tasks
from xauv_mj.control.paper.controllers import CONTROLLERS
from xauv_mj.errors import DivergenceError
from xauv_mj.experiments import compare, runner
from xauv_mj.experiments.files import check_folder_name, ensure_writable_dir
from xauv_mj.experiments.render import VideoOptions
from xauv_mj.sensors.presets import PRESETS
from xauv_mj.tasks.scenarios import STEADY_STATE_START, check_time_limit

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
EXIT_SIGNAL_BASE = 128  # the shell's convention: a process ended by signal n exits 128 + n
EXIT_BROKEN_PIPE = EXIT_SIGNAL_BASE + 13  # SIGPIPE (13 on Linux and macOS; Windows has no SIGPIPE)
# Signals that end a run like Ctrl-C: a batch scheduler or `timeout` sends SIGTERM, a closed terminal SIGHUP.
_STOP_SIGNALS = tuple(getattr(signal, n) for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n))
_PLUGIN_MODULES = (
    "xauv_mj.experiments.reproduction",
    "xauv_mj.experiments.viewer",
    "xauv_mj.experiments.compare",
    "xauv_mj.experiments.trim_map",
    "xauv_mj.experiments.montecarlo",
    "xauv_mj.experiments.real_conditions",
)
_DEFAULT_OUT = "renders"


class UsageError(ValueError):
    """Bad input on the command line (exit code 2)."""


class Stopped(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised in the main thread like SIGINT's KeyboardInterrupt."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextlib.contextmanager
def _stop_signals_interrupt() -> Iterator[None]:
    """For the block, SIGTERM and SIGHUP raise :class:`Stopped`; the previous handlers come back after.

    Only the main thread can set handlers (``signal.signal``); elsewhere the block runs unchanged.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        raise Stopped(signum)

    previous = {s: signal.signal(s, stop) for s in _STOP_SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _seed(text: str) -> int:
    """The --seed value: a whole number NumPy accepts as a seed."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    try:
        runner.check_seed(v)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return v


def _duration(text: str) -> float:
    """The --duration value (s): a positive horizon no longer than the scenarios allow."""
    v = _positive_float(text)
    try:
        return check_time_limit(v)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _folder(text: str) -> str:
    """The --out value: a folder name (not created here)."""
    try:
        return check_folder_name(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a positive finite number, got {text!r}")
    return v


def _finite_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return v


def _pixels(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number of pixels, got {text!r}") from None
    if not 16 <= v <= 4096:
        raise argparse.ArgumentTypeError(f"pixels must be in [16, 4096], got {v}")
    return v


def _add_controller_and_plant(p: argparse.ArgumentParser) -> None:
    p.add_argument("--controller", default="proposed", help=f"{' | '.join(CONTROLLERS)} (default proposed)")
    p.add_argument("--plant", default="mujoco", help=f"{' | '.join(tasks.PLANTS)} (default mujoco)")


def _add_video_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("video")
    g.add_argument("--width", type=_pixels, default=640, help="frame width in pixels (default 640)")
    g.add_argument("--height", type=_pixels, default=480, help="frame height in pixels (default 480)")
    g.add_argument("--fps", type=_positive_float, default=30.0, help="video frames per second (default 30)")
    g.add_argument(
        "--speedup",
        type=_positive_float,
        default=7.5,
        help="simulated seconds per video second (default 7.5: 150 s become 20 s)",
    )
    g.add_argument(
        "--camera",
        default="follow",
        help="'follow' (default: beside the hull) or an MJCF camera name (track, chase)",
    )


def _video_options(args) -> VideoOptions:
    return VideoOptions(
        width=args.width, height=args.height, fps=args.fps, speedup=args.speedup, camera=args.camera
    )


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
        tagged = tasks.mujoco.SUITE.tagged(args.tag)
        names = [n for n in names if n in tagged]
    width = max(len(n) for n in names)
    print(f"{'task':<{width}}  description")
    for n in names:
        print(f"{n:<{width}}  {tasks.describe(n)}")
    print()
    print("plants:      " + ", ".join(tasks.PLANTS))
    print("controllers: " + ", ".join(CONTROLLERS))
    print(f"stuck_sweep angles (deg): {', '.join(f'{a:g}' for a in tasks.SWEEP_ANGLES_DEG)}")
    return EXIT_OK


# ----------------------------------------------------------------------------------------------
# run


def _add_run(sub) -> None:
    p = sub.add_parser("run", help="run one task and print its steady-state statistics")
    p.add_argument("task", help="task name (see `xauv list`)")
    _add_controller_and_plant(p)
    p.add_argument("--video", action="store_true", help="also render an MP4")
    p.add_argument(
        "--out", type=_folder, default=_DEFAULT_OUT, help=f"output folder (default {_DEFAULT_OUT}/)"
    )
    p.add_argument("--seed", type=_seed, default=0, help="task random seed 0..2**32-1 (default 0)")
    p.add_argument(
        "--duration",
        type=_duration,
        default=None,
        help="simulated seconds (default: the scenario's 150 s)",
    )
    p.add_argument(
        "--angle",
        type=_finite_float,
        default=None,
        help="stuck_sweep only: stuck angle in deg; without it the whole sweep runs",
    )
    p.add_argument("--fin", type=int, default=1, help="stuck_sweep only: the stuck fin 1..4 (default 1)")
    p.add_argument(
        "--trim-schedule",
        action="store_true",
        help="mujoco-6dof only: roll and crab references and allocator centre from the stuck fins' trim",
    )
    p.add_argument(
        "--sensors",
        default="ideal",
        help=f"sensor preset: {' | '.join(PRESETS)} (default ideal, exact read-outs)",
    )
    p.add_argument(
        "--fault-time",
        type=_finite_float,
        default=None,
        help="fault tasks only: when the fault strikes, s (default 60)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_video_options(p)
    p.set_defaults(func=_cmd_run)


def _check_choice(kind: str, value: str, choices: Sequence[str]) -> None:
    if value not in choices:
        raise UsageError(f"unknown {kind} {value!r}; expected one of {list(choices)}")


def _fmt_cm(v: float) -> str:
    return "n/a" if not math.isfinite(v) else f"{100.0 * v:.2f}"


def summary_table(rows: Sequence[dict]) -> str:
    """A fixed-width table of runs: steady-state AVE, MAX, STDEV (cm), final error, wall time, speed."""
    head = (
        "task",
        "plant",
        "controller",
        "AVE cm",
        "MAX cm",
        "STDEV cm",
        "final cm",
        "wall s",
        "x real time",
    )
    body = []
    for r in rows:
        body.append(
            (
                r["task"],
                r["plant"],
                r["controller"],
                _fmt_cm(r["AVE"]),
                _fmt_cm(r["MAX"]),
                _fmt_cm(r["STDEV"]),
                _fmt_cm(r["final"]),
                f"{r['wall_time']:.2f}",
                f"{r['real_time_factor']:.0f}",
            )
        )
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(head)]
    out = io.StringIO()
    out.write("  ".join(h.ljust(w) for h, w in zip(head, widths)).rstrip() + "\n")
    out.write("  ".join("-" * w for w in widths) + "\n")
    for b in body:
        out.write("  ".join(c.ljust(w) for c, w in zip(b, widths)).rstrip() + "\n")
    return out.getvalue()


def _row(label: str, res) -> dict:
    s = res.statistics
    return {
        "task": label,
        "plant": res.meta["plant"],
        "controller": res.meta["controller"],
        "AVE": s["AVE"],
        "MAX": s["MAX"],
        "STDEV": s["STDEV"],
        "final": float(res.log["error"][-1]),
        "wall_time": res.wall_time,
        "real_time_factor": res.real_time_factor,
    }


def _check_run_args(args) -> None:
    _check_choice("controller", args.controller, CONTROLLERS)
    _check_choice("plant", args.plant, tasks.PLANTS)
    _check_choice("task", args.task, tasks.TASK_NAMES)
    if args.task != "stuck_sweep" and args.angle is not None:
        raise UsageError(f"--angle applies to the stuck_sweep task only, not {args.task!r}")
    if args.fin not in (1, 2, 3, 4):
        raise UsageError(f"--fin must be 1..4, got {args.fin}")
    if args.angle is not None and not -30.0 <= args.angle <= 30.0:
        raise UsageError(f"--angle must be within [-30, 30] deg, got {args.angle:g}")
    _check_choice("sensor preset", args.sensors, tuple(PRESETS))
    if args.fault_time is not None and args.task not in tasks.mujoco.SUITE.tagged("fault"):
        raise UsageError(f"--fault-time applies to the fault tasks only, not {args.task!r}")


def _extra_task_kwargs(args) -> tuple[tuple[str, object], ...]:
    """The --sensors and --fault-time task keywords, left out at their defaults (names stay as before)."""
    out: list[tuple[str, object]] = []
    if args.sensors != "ideal":
        out.append(("sensors", args.sensors))
    if args.fault_time is not None:
        out.append(("fault_time", args.fault_time))
    return tuple(out)


def _say_partial(path) -> None:
    print(f"xauv: the episode in progress is kept in {path}", file=sys.stderr)


def _label(job: runner.Job) -> str:
    kwargs = dict(job.task_kwargs)
    label = (
        job.task
        if "angle_deg" not in kwargs
        else f"{job.task} fin {kwargs['fin']} {kwargs['angle_deg']:+g} deg"
    )
    return label + (" (trim schedule)" if dict(job.policy_kwargs).get("trim_schedule") else "")


def _cmd_run(args) -> int:
    _check_run_args(args)
    out = ensure_writable_dir(args.out)
    summary_name = None
    if args.task == "stuck_sweep":
        angles = None if args.angle is None else [args.angle]
        jobs = runner.sweep_jobs(args.controller, args.plant, angles, args.fin, args.duration, args.seed)
        jobs = [dataclasses.replace(j, task_kwargs=j.task_kwargs + _extra_task_kwargs(args)) for j in jobs]
        if args.angle is None:  # the sweep's summary grows as it goes, so an interrupted sweep keeps it
            sweep = runner.run_name(
                "stuck_sweep", args.controller, args.plant, {"fin": args.fin}, args.seed, args.duration
            )
            summary_name = f"{sweep}_summary.csv"
    else:
        extra = _extra_task_kwargs(args)
        jobs = [runner.Job(args.task, args.controller, args.plant, extra, args.seed, args.duration)]
    if args.trim_schedule:
        jobs = [dataclasses.replace(job, policy_kwargs=(("trim_schedule", True),)) for job in jobs]
    rows, files = [], []

    def keep(job: runner.Job, res: runner.EpisodeResult) -> None:
        rows.append(_row(_label(job), res))
        files.extend(res.files.values())

    runner.run_batch(
        jobs,
        out,
        progress=not args.no_progress,
        skip_done=False,
        video=_video_options(args) if args.video else None,
        summary_name=summary_name,
        on_result=keep,
        on_partial=_say_partial,
    )
    print(summary_table(rows), end="")
    if any(not math.isfinite(r["AVE"]) for r in rows):
        print(f"(steady-state statistics need t >= {STEADY_STATE_START:g} s; this run was shorter)")
    for f in files:
        print(f"wrote {f}")
    if summary_name is not None:
        print(f"wrote {out / summary_name}")
    return EXIT_OK


# ----------------------------------------------------------------------------------------------
# demo


def _add_demo(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="the nominal paper scenario (an MP4 and a tracking plot) and case 5 on three plants in one MP4",
    )
    p.add_argument(
        "--out", type=_folder, default=_DEFAULT_OUT, help=f"output folder (default {_DEFAULT_OUT}/)"
    )
    _add_controller_and_plant(p)
    p.add_argument(
        "--duration",
        type=_duration,
        default=None,
        help="simulated seconds (default 150; the comparison clip at most 60)",
    )
    p.add_argument("--no-video", action="store_true", help="skip the videos (plot only)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_video_options(p)
    p.set_defaults(func=_cmd_demo)


def _cmd_demo(args) -> int:
    from xauv_mj.experiments.reproduction.figures import tracking_plot  # matplotlib: only when drawing

    _check_choice("controller", args.controller, CONTROLLERS)
    _check_choice("plant", args.plant, tasks.PLANTS)
    out = ensure_writable_dir(args.out)
    video = None if args.no_video else _video_options(args)
    t0 = time.perf_counter()
    name = "demo_" + runner.run_name("nominal", args.controller, args.plant, time_limit=args.duration)
    res = runner.run(
        "nominal",
        args.controller,
        args.plant,
        time_limit=args.duration,
        out_dir=out,
        video=video,
        progress=not args.no_progress,
        name=name,
        on_partial=_say_partial,
    )
    png = tracking_plot(
        res.log,
        out / f"{name}_tracking.png",
        f"nominal sinusoid, {args.controller} controller, {args.plant} plant",
    )
    print(summary_table([_row("nominal", res)]), end="")
    if "video" in res.files:
        print(f"video:         {res.files['video']}")
    print(f"tracking plot: {png}")
    print(f"episode log:   {res.files['log']}")
    if video is not None:
        clip = _demo_comparison(args, out)
        print(f"comparison:    {clip}")
    print(f"demo took {time.perf_counter() - t0:.1f} s")
    return EXIT_OK


_DEMO_COMPARISON = ("case5", ("mujoco", "mujoco-6dof", "paper"), 60.0)  # task, plants, simulated s


def _demo_comparison(args, out) -> str:
    """The demo's second clip: case 5 on the planar and 6-DOF plants with the paper ODE as a ghost."""
    task, plants, duration = _DEMO_COMPARISON
    if args.duration is not None:
        duration = min(duration, args.duration)
    options = dataclasses.replace(_video_options(args), camera="follow")
    result = compare.compare(task, plants, args.controller, out_dir=out, time_limit=duration, video=options)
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
            print(f"xauv: warning: the subcommands of {module} are unavailable: {e}", file=sys.stderr)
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
    with _stop_signals_interrupt():
        return _run_command(args)


def _run_command(args) -> int:
    """``args.func(args)`` with every failure turned into a message on stderr and an exit code."""
    try:
        code = int(args.func(args) or EXIT_OK)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return code
    except KeyboardInterrupt as e:
        signum = e.signum if isinstance(e, Stopped) else signal.SIGINT
        print(
            f"xauv: interrupted ({signal.Signals(signum).name}); finished results are kept", file=sys.stderr
        )
        return EXIT_SIGNAL_BASE + signum
    except BrokenPipeError:
        # Nobody reads stdout any more: point it at /dev/null so the interpreter's last flush is quiet.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except DivergenceError as e:
        print(f"xauv: error: the simulation diverged: {e}", file=sys.stderr)
        return EXIT_FAILED
    except ValueError as e:
        print(f"xauv: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as e:  # a result file that cannot be written or read: str(e) names the path
        print(f"xauv: error: {e}", file=sys.stderr)
        return EXIT_FAILED
    except Exception as e:
        print(f"xauv: error: {type(e).__name__}: {e}", file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
