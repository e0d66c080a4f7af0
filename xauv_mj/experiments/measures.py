"""What the reports keep of an episode: a :class:`Measure` turns an Outcome into JSON values.

:data:`SUMMARY` is the one row every tracking report reads (the Monte Carlo, the conditions
report, the 6-DOF grid): how the episode ended, the paper's steady-state statistics of the
position error (3-D on the 6-DOF plant), its lateral and vertical-plane parts, the means over
the paper's window and over the last 150 s (growth over a long run), what the fault detector
found and the plant perturbation drawn. A report with other needs brings its own Measure; the
cache versions its results by the Measure's module (xauv_mj/experiments/cache.py).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from xauv_mj.control import registry
from xauv_mj.experiments.logs import steady_state_statistics

STATUSES = ("ok", "diverged", "error")
PAPER_HORIZON = 150.0  # s, the span of the paper's figures: the window of AVE_150 and AVE_last_150


@dataclasses.dataclass(frozen=True)
class Measure:
    """A named reduction of an Outcome to JSON values (``compute``), the check its stored values
    must pass (``check``: ValueError otherwise), and what it needs kept: "tracking" or "log"."""

    name: str
    compute: Callable[[Any], Any]
    check: Callable[[Any], None]
    record: str = "tracking"


def detection_delays(task, policy) -> dict[str, float]:
    """Per fin fault of ``task`` ("fin 1 jam"): when the policy's detector flagged that fin, in s
    after the fault struck; NaN if it never did (missed), negative if it flagged it before (a false
    alarm that happened to name the right fin). Empty without a detector or a fin fault."""
    detector = registry.detector(policy)
    if detector is None:
        return {}
    found = detector.detection_times
    return {
        f"fin {f.fin} {f.kind}": found.get(f.fin, math.nan) - f.time
        for f in task.faults
        if f.kind != "thrust_loss"  # the fin detector does not look for the thruster
    }


def false_alarms(task, policy) -> list[int]:
    """The fins the policy's detector flagged that no fault of ``task`` touched."""
    detector = registry.detector(policy)
    if detector is None:
        return []
    faulty = {f.fin for f in task.faults if f.kind != "thrust_loss"}
    return sorted(fin for fin in detector.detection_times if fin not in faulty)


def _window_mean(error: np.ndarray, selected: np.ndarray) -> float:
    return float(error[selected].mean()) if selected.any() else math.nan


def tracking_numbers(arrays: Mapping[str, np.ndarray], steady_start: float) -> dict[str, float]:
    """The statistics of the tracking errors ``arrays`` (t, e_x, e_y, e_z, error): AVE, MAX, STDEV,
    samples, AVE_x/_y/_z, the lateral MAX_y, the vertical-plane AVE_vertical, the final error, and
    the means over [steady_start, 150 s] (AVE_150) and over the last 150 s (AVE_last_150)."""
    stats = steady_state_statistics(arrays, steady_start)
    t, error = arrays["t"], arrays["error"]
    steady = t >= steady_start - 1e-9
    out = {
        k: stats[k]
        for k in ("AVE", "MAX", "STDEV", "samples", "AVE_x", "AVE_y", "AVE_z", "MAX_y", "final_error")
    }
    vertical = np.hypot(arrays["e_x"], arrays["e_z"])
    out["AVE_vertical"] = _window_mean(vertical, steady)
    out["AVE_150"] = _window_mean(error, steady & (t <= PAPER_HORIZON + 1e-9))
    out["AVE_last_150"] = _window_mean(error, t >= t[-1] - PAPER_HORIZON - 1e-9)
    return out


def _plain(options) -> dict[str, Any]:
    """A policy's options as JSON values (a frozen option as its text)."""
    return {
        k: v if v is None or isinstance(v, (bool, int, float, str)) else repr(v) for k, v in options.items()
    }


def summary(outcome) -> dict[str, Any]:
    """The SUMMARY row of ``outcome`` (see the module); a diverged or failed episode is a row too."""
    e = outcome.episode
    row: dict[str, Any] = {
        "name": e.name,
        "episode": e.to_dict(),
        "plant": e.plant,
        "task": e.task,
        "policy": e.policy,
        "seed": e.seed,
        "options": dict(e.to_dict()["options"]),
        "flown": outcome.plan["policy"],
        "flown_options": _plain(outcome.plan["options"]),
        "status": outcome.status,
        "message": outcome.message,
        "time_limit": outcome.task.scenario.time_limit,
        "wall_time": outcome.wall_time,
    }
    if outcome.status != "ok":
        return row
    row.update(tracking_numbers(outcome.tracking, outcome.task.scenario.steady_state_start))
    draw = getattr(outcome.task, "perturbation", None)
    row["largest_perturbation"] = draw.largest if draw is not None else 0.0
    row["detection_delays"] = detection_delays(outcome.task, outcome.policy)
    row["false_alarms"] = false_alarms(outcome.task, outcome.policy)
    return row


_NUMBERS = ("AVE", "MAX", "STDEV", "samples", "final_error", "largest_perturbation", "wall_time")


def check_summary(row: Any) -> None:
    """ValueError naming what is wrong unless ``row`` is a SUMMARY row: the episode's fields, a
    status, and where it is "ok" the statistics as numbers (NaN only where the window is empty)."""
    if not isinstance(row, dict):
        raise ValueError(f"a summary row is a mapping, got {type(row).__name__}")
    for key in ("name", "episode", "plant", "task", "policy", "status", "time_limit"):
        if key not in row:
            raise ValueError(f"a summary row has no {key!r}")
    if row["status"] not in STATUSES:
        raise ValueError(f"status {row['status']!r} is not one of {list(STATUSES)}")
    if row["status"] != "ok":
        return
    for key in _NUMBERS:
        value = row.get(key)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{key} must be a number, got {value!r}")
    if row["samples"] > 0 and not all(math.isfinite(row[k]) for k in ("AVE", "MAX", "STDEV")):
        raise ValueError(
            f"AVE, MAX and STDEV must be finite, got {row['AVE']!r}, {row['MAX']!r}, {row['STDEV']!r}"
        )
    if not isinstance(row.get("detection_delays"), dict) or not isinstance(row.get("false_alarms"), list):
        raise ValueError("detection_delays must be a mapping and false_alarms a list")


SUMMARY = Measure("summary", summary, check_summary)
