"""The command-line form of an episode description: the options every ``xauv`` subcommand shares.

:func:`add_episode_arguments` adds them to a subcommand's parser; :func:`episode_fields` reads
them back as the fields of :class:`~xauv_mj.experiments.episode.Episode`. A task option is passed
only when its flag is given, so a task that does not take it refuses it by name (``xauv run
nominal --fin 3`` is a usage error), and ``--option KEY=VALUE`` reaches any task option,
``--policy-option KEY=VALUE`` any policy option (:mod:`xauv_mj.control.registry`).
"""

from __future__ import annotations

import argparse
import ast
import math
import os
from typing import Any

from xauv_mj import tasks
from xauv_mj.control import registry
from xauv_mj.experiments.episode import check_seed
from xauv_mj.experiments.files import check_folder_name
from xauv_mj.sensors.presets import PRESETS
from xauv_mj.tasks.scenarios import check_time_limit

# flag (argparse dest) -> task option, for the options that have a flag of their own
_TASK_FLAGS = {
    "fin": "fin",
    "angle": "angle_deg",
    "fault_time": "fault_time",
    "current": "current",
    "uncertainty": "uncertainty",
    "fin_stall": "fin_stall",
    "path_speed": "speed",
    "fins": "fins",
}


def _typed(convert):
    """An argparse type from ``convert`` (ValueError -> argparse's usage error, message kept)."""

    def parse(text: str):
        try:
            return convert(text)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None

    parse.__name__ = convert.__name__
    return parse


def _number(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"expected a finite number, got {text!r}")
    return v


def _seed(text: str) -> int:
    try:
        return check_seed(int(text))
    except ValueError as e:
        raise ValueError(
            f"expected a whole number 0..2**32-1, got {text!r}" if "invalid" in str(e) else str(e)
        ) from None


def _duration(text: str) -> float:
    return check_time_limit(_number(text))


def _fault_time(text: str):
    return text if text == "random" else _number(text)


def _current(text: str) -> tuple[float, float, float]:
    values = [_number(t) for t in text.split(",")]
    if len(values) != 3:
        raise ValueError(f"--current must be vx,vy,vz in m/s, got {text!r}")
    return tuple(values)


def _fins(text: str) -> tuple[tuple[int, float], ...]:
    out = []
    for item in text.split(","):
        fin, sep, angle = item.partition(":")
        if not sep:
            raise ValueError(f"--fins is FIN:DEG[,FIN:DEG] (e.g. 1:10,2:-5), got {text!r}")
        out.append((int(fin), _number(angle)))
    return tuple(out)


def _names(text: str) -> tuple[str, ...]:
    return tuple(t.strip() for t in text.split(","))


def _assignment(text: str) -> tuple[str, Any]:
    """KEY=VALUE with VALUE a Python literal (a number, True, a tuple) or else the text itself."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ValueError(f"expected KEY=VALUE, got {text!r}")
    try:
        parsed = ast.literal_eval(value)
    except (ValueError, SyntaxError):
        parsed = value
    return key.strip(), parsed


def duration(text: str) -> float:
    """A duration in simulated seconds (argparse type): positive, at most the tasks' longest horizon."""
    try:
        return _duration(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def folder(text: str) -> str:
    """An output folder's name (argparse type): not empty."""
    try:
        return check_folder_name(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def add_episode_arguments(p: argparse.ArgumentParser, *, many: bool = False, plant: bool = True) -> None:
    """The episode's options on ``p``; ``many``: comma-separated plants and policies (the Monte
    Carlo); ``plant`` False: the subcommand names its plants itself (``xauv compare --plants``)."""
    s = "(s), comma-separated" if many else ""
    if plant:
        p.add_argument(
            "--plant",
            type=_typed(_names) if many else str,
            default=("mujoco",) if many else "mujoco",
            help=f"plant{s}: {', '.join(tasks.PLANTS)} (default mujoco)",
        )
    p.add_argument(
        "--policy",
        "--controller",
        dest="policy",
        type=_typed(_names) if many else str,
        default=("auto",) if many else "auto",
        help=f"policy{s}: {', '.join(registry.NAMES)} (default auto)",
    )
    p.add_argument(
        "--seed",
        type=_typed(_seed),
        default=0,
        help="the task's random seed 0..2**32-1" + (" of the first episode" if many else "") + " (default 0)",
    )
    p.add_argument(
        "--duration",
        type=_typed(_duration),
        default=None,
        help="simulated seconds (default: the task's, 150 s)",
    )
    p.add_argument(
        "--sensors",
        default=None,
        help=f"sensor preset: {' | '.join(PRESETS)} (default: the task's, ideal but for dvl_failure)",
    )
    _add_task_options(p)


def _add_task_options(p: argparse.ArgumentParser) -> None:
    """The task options that have a flag of their own, and ``--option`` / ``--policy-option``."""
    g = p.add_argument_group("task options (each only for the tasks that take it)")
    g.add_argument("--fin", type=int, default=None, help="stuck_sweep and the fin fault tasks: the fin 1..4")
    g.add_argument("--angle", type=_typed(_number), default=None, help="stuck_sweep: the stuck angle, deg")
    g.add_argument("--fins", type=_typed(_fins), default=None, help="stuck: stuck fins FIN:DEG[,FIN:DEG]")
    g.add_argument(
        "--fault-time",
        type=_typed(_fault_time),
        default=None,
        help="fault tasks: when the fault strikes, s, or 'random'",
    )
    g.add_argument(
        "--current", type=_typed(_current), default=None, help="a uniform current vx,vy,vz (m/s, paper frame)"
    )
    g.add_argument(
        "--uncertainty", type=_typed(_number), default=None, help="plant uncertainty level, e.g. 0.2"
    )
    g.add_argument(
        "--fin-stall", action="store_const", const=True, default=None, help="stall the fins (MuJoCo plants)"
    )
    g.add_argument(
        "--path-speed", type=_typed(_number), default=None, help="the sinusoid's speed, m/s (default 1)"
    )
    g.add_argument(
        "--option",
        type=_typed(_assignment),
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any task option (xauv list shows them)",
    )
    g.add_argument(
        "--policy-option",
        type=_typed(_assignment),
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a policy option, e.g. ilos_gain=1.0",
    )


def add_backend_arguments(p: argparse.ArgumentParser) -> None:
    """Where and how a batch of episodes runs: ``--jobs``, ``--backend``, ``--scheduler`` and
    ``--no-progress``."""
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel episodes (default: CPUs)")
    p.add_argument(
        "--backend", default="local", help="local (process pool) | dask (pip install '.[cluster]')"
    )
    p.add_argument(
        "--scheduler", default=None, help="dask: address of an existing scheduler (default: a local cluster)"
    )
    add_progress_argument(p)


def add_progress_argument(p: argparse.ArgumentParser) -> None:
    """``--no-progress``: no bar on a terminal, no progress lines elsewhere."""
    p.add_argument("--no-progress", action="store_true", help="no progress bar or progress lines")


def _check_flags(args, options) -> None:
    """ValueError naming a task option's flag that the task does not take on its plant(s)."""
    plants = (
        args.plant if isinstance(getattr(args, "plant", None), tuple) else (getattr(args, "plant", "mujoco"),)
    )
    for plant in plants:
        if plant not in tasks.PLANTS or args.task not in tasks.plant_module(plant).SUITE:
            return  # the Episode names the unknown plant or task
        accepted = tasks.options(plant, args.task)
        for dest, option in _TASK_FLAGS.items():
            if option in options and option not in accepted:
                flag = "--" + dest.replace("_", "-")
                takers = [
                    n
                    for n in tasks.TASK_NAMES
                    if n in tasks.plant_module(plant).SUITE and option in tasks.options(plant, n)
                ]
                raise ValueError(f"{flag} applies to the tasks {takers} only, not to {args.task!r}")


def episode_fields(args) -> dict[str, Any]:
    """The Episode fields the arguments give: plant(s), policy(ies), seed, duration, sensors,
    options and policy_options (the task options only where their flags were given)."""
    options = {
        option: getattr(args, dest)
        for dest, option in _TASK_FLAGS.items()
        if getattr(args, dest, None) is not None
    }
    _check_flags(args, options)
    for key, value in args.option:
        if key in options:
            raise ValueError(f"the task option {key!r} is given twice (its flag and --option)")
        options[key] = value
    out = dict(
        seed=args.seed,
        duration=args.duration,
        sensors=args.sensors,
        options=options,
        policy_options=dict(args.policy_option),
    )
    many = isinstance(args.policy, tuple)
    if hasattr(args, "plant"):
        out["plants" if many else "plant"] = args.plant
    out["policies" if many else "policy"] = args.policy
    return out


def _positive(text: str) -> float:
    v = _number(text)
    if not v > 0:
        raise ValueError(f"expected a positive number, got {text!r}")
    return v


def _pixels(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise ValueError(f"expected a whole number of pixels, got {text!r}") from None
    if not 16 <= v <= 4096:
        raise ValueError(f"pixels must be in [16, 4096], got {v}")
    return v


def add_video_arguments(p: argparse.ArgumentParser, camera: str = "follow") -> None:
    """The video's options: frame size, frame rate, speed-up, camera."""
    g = p.add_argument_group("video")
    g.add_argument("--width", type=_typed(_pixels), default=640, help="frame width in pixels (default 640)")
    g.add_argument("--height", type=_typed(_pixels), default=480, help="frame height in pixels (default 480)")
    g.add_argument("--fps", type=_typed(_positive), default=30.0, help="video frames per second (default 30)")
    g.add_argument(
        "--speedup",
        type=_typed(_positive),
        default=7.5,
        help="simulated seconds per video second (default 7.5: 150 s become 20 s)",
    )
    g.add_argument(
        "--camera",
        default=camera,
        help=f"{camera!r} (default) or another camera: follow, side, or an MJCF camera name (track, chase)",
    )


def video_options(args):
    """The VideoOptions of the video arguments."""
    from xauv_mj.experiments.render import VideoOptions

    return VideoOptions(
        width=args.width, height=args.height, fps=args.fps, speedup=args.speedup, camera=args.camera
    )
