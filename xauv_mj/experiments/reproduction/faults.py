"""The reproduction's section "Sensors and faults": realistic sensors, DVL failure, mid-run faults.

Beyond the paper: the proposed controller, its noise-robust variant
(:mod:`xauv_mj.control.noise_robust`), PID and SMC on the planar MuJoCo plant under the realistic
sensor preset, with the DVL failing and with each mid-run fault type. Each run reports the
steady-state tracking error, the fin activity, and for the fault runs the detection (fin, delay,
stuck-angle error), the transient and false alarms.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from xauv_mj.control.fault_detection import DetectorSettings
from xauv_mj.experiments import executor
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.measures import Measure
from xauv_mj.experiments.reproduction.scenarios import QUICK_TIME_LIMIT
from xauv_mj.sensors.presets import IDEAL, REALISTIC

PLANT = "mujoco"
_TRANSIENT = 30.0  # s after the fault over which the transient's peak error is taken
_PRESETS = {
    "ideal": IDEAL,
    "realistic": REALISTIC,
    # the two halves of the realistic preset, to tell what breaks the laws
    "noise only": dataclasses.replace(REALISTIC, name="noise only", servo_rate_limit=math.inf),
    "servo only": dataclasses.replace(IDEAL, name="servo only", servo_rate_limit=REALISTIC.servo_rate_limit),
}


@dataclasses.dataclass(frozen=True)
class FaultRun:
    """One episode of the section: task, controller ('robust' = the variant), sensors, DVL use."""

    group: str
    task: str
    controller: str
    sensors: str
    use_dvl: bool = True


def fault_runs(quick: bool = False) -> list[FaultRun]:
    """The runs of the section (``quick``: one of each kind, for the --quick reproduction)."""
    if quick:
        return [
            FaultRun("fault-free, realistic", "nominal", "robust", "realistic"),
            FaultRun("DVL failure, ideal sensors", "dvl_failure", "proposed", "ideal"),
            FaultRun("fin_jam, ideal sensors", "fin_jam", "proposed", "ideal"),
        ]
    out = [
        FaultRun("fault-free, realistic", "nominal", c, "realistic")
        for c in ("proposed", "robust", "pid", "smc")
    ]
    for sensors in ("noise only", "servo only"):
        out += [
            FaultRun(f"fault-free, {sensors}", "nominal", c, sensors) for c in ("proposed", "robust", "pid")
        ]
    out += [
        FaultRun("DVL failure, ideal sensors", "dvl_failure", "proposed", "ideal", dvl)
        for dvl in (True, False)
    ]
    out += [
        FaultRun("DVL failure, realistic", "dvl_failure", c, "realistic", dvl)
        for c, dvl in (("robust", True), ("robust", False), ("pid", True))
    ]
    for task, ideal in (("fin_jam", ("proposed", "pid", "smc")), ("fin_runaway", ("proposed", "smc"))):
        out += [FaultRun(f"{task}, ideal sensors", task, c, "ideal") for c in ideal]
        out += [FaultRun(f"{task}, realistic", task, c, "realistic") for c in ("robust", "pid")]
    for task in ("fin_loss", "thrust_loss"):  # not detected: the DOBs absorb them (docs/sensors.md)
        out += [FaultRun(f"{task}, ideal sensors", task, c, "ideal") for c in ("proposed", "pid")]
        out += [FaultRun(f"{task}, realistic", task, c, "realistic") for c in ("robust", "pid")]
    return out


def fault_episode(run: FaultRun, horizon: float) -> Episode:
    """The episode of ``run`` over ``horizon`` (s), the fault (a fault task's) at half of it."""
    options = {} if run.task == "nominal" else {"fault_time": 0.5 * horizon}
    preset = _PRESETS[run.sensors]
    # the detector on every run, fault-free ones too (they count the false alarms)
    policy_options = {"fault_detection": DetectorSettings(servo_rate_limit=preset.servo_rate_limit)}
    if not run.use_dvl:  # otherwise the policy uses the DVL whenever the observation has one
        policy_options["use_dvl"] = False
    return Episode(run.task, PLANT, run.controller, 0, horizon, preset, options, policy_options)


def fault_numbers(outcome) -> dict[str, Any]:
    """The numbers of one run of the section (a divergence is reported, not raised)."""
    if outcome.status != "ok":
        return {"diverged": outcome.message.splitlines()[0]}
    e = outcome.episode
    horizon = outcome.task.scenario.time_limit
    return {"diverged": None, **_metrics(outcome.log, e.task, horizon, 0.5 * horizon)}


def _check_numbers(value: Any) -> None:
    if not isinstance(value, dict) or "diverged" not in value:
        raise ValueError(f"not a fault-section result: {value!r:.200}")
    if value["diverged"] is None and not all(
        isinstance(value.get(k), (int, float)) and math.isfinite(value[k])
        for k in ("mean_error", "max_error")
    ):
        raise ValueError(f"the fault-section result {value!r:.200} has no finite errors")


FAULT_NUMBERS = Measure("fault_section", fault_numbers, _check_numbers, record="log")


def _metrics(log, task: str, horizon: float, fault_time: float) -> dict[str, Any]:
    t, err = log["t"], log["error"]
    faulty = task != "nominal"
    start = min(fault_time + _TRANSIENT, 0.75 * horizon) if faulty else min(50.0, horizon / 2)
    steady = t >= start
    fin_rate = np.degrees(np.abs(np.diff(log["fins"], axis=0)) / np.diff(t)[:, None])[steady[1:]]
    fin = int(log["fault_fin"][-1])
    detected = float(log["fault_detected_at"][-1]) if fin else None
    out: dict[str, Any] = {
        "steady_from": float(start),
        "mean_error": float(err[steady].mean()),
        "max_error": float(err[steady].max()),
        "fin_rate_rms": float(np.sqrt(np.mean(fin_rate**2))),
        "fin_rate_max": float(fin_rate.max()),
        "detected_fin": fin,
        "detection_delay": None,
        "angle_error_deg": None,
        "transient": None,
        "switch_jump_deg": None,
    }
    fin_fault = task in ("fin_jam", "fin_runaway")
    out["false_alarm"] = bool(fin and (not fin_fault or fin != 1 or detected < fault_time))
    if faulty:
        window = (t >= fault_time) & (t < fault_time + _TRANSIENT)
        out["transient"] = float(err[window].max())
    if fin_fault and fin == 1 and not out["false_alarm"]:
        out["detection_delay"] = detected - fault_time
        out["angle_error_deg"] = math.degrees(abs(float(log["fault_angle"][-1]) - float(log["fins"][-1, 0])))
    if task == "dvl_failure":
        k = int(np.searchsorted(t, fault_time - 1e-9))
        jumps = np.degrees(np.abs(np.diff(log["fins_cmd"], axis=0)).max(axis=1))
        out["switch_jump_deg"] = float(jumps[k - 1 : k + 1].max())
        before = (t[1:] >= fault_time - 10.0) & (t[1:] < fault_time - 1e-9)
        out["typical_jump_deg"] = float(np.percentile(jumps[before], 95))
    return out


FULL_HORIZON = 120.0  # s: the fault at 60 s, then 30 s of transient and 30 s of steady state


def fault_section(store, jobs: int = 1, quick: bool = False) -> list[dict[str, Any]]:
    """Every run of the section, measured (kept in the folder ``store``); the faults strike at half
    the horizon (:data:`FULL_HORIZON`, or the quick reproduction's)."""
    horizon = QUICK_TIME_LIMIT if quick else FULL_HORIZON
    runs = fault_runs(quick)
    results = executor.execute(
        [fault_episode(r, horizon) for r in runs], measure=FAULT_NUMBERS, store=store, jobs=jobs
    )
    rows = [{**dataclasses.asdict(r), **res.value} for r, res in zip(runs, results)]
    check_fault_section(rows, quick)
    return rows


def check_fault_section(rows: Any, quick: bool = False) -> None:
    """ValueError unless ``rows`` has one entry per run of the section, each measured or diverged."""
    expected = [dataclasses.asdict(r) for r in fault_runs(quick)]
    if not isinstance(rows, list) or len(rows) != len(expected):
        raise ValueError(f"the fault section has not one row per run: {rows!r:.200}")
    for row, run in zip(rows, expected):
        if not isinstance(row, dict) or any(row.get(k) != v for k, v in run.items()):
            raise ValueError(f"the fault section row {row!r:.200} is not the run {run!r}")
        if row.get("diverged") is None and not all(
            isinstance(row.get(k), (int, float)) and math.isfinite(row[k])
            for k in ("mean_error", "max_error")
        ):
            raise ValueError(f"the fault section row {row!r:.200} has no finite errors")


def _cell(v, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def _switch(row) -> str:
    if row.get("switch_jump_deg") is None:
        return "-"
    return f"{row['switch_jump_deg']:.3f} ({row['typical_jump_deg']:.3f})"


def markdown(rows: list[dict[str, Any]]) -> str:
    """The section as Markdown: one table per group of runs."""
    lines = [
        "## Sensors and faults (beyond the paper)",
        "",
        f"Planar MuJoCo plant; presets of `xauv_mj/sensors/presets.py` (realistic: 30 deg/s servos, "
        f"depth 1 cm, attitude 0.1 deg, DVL {REALISTIC.dvl_noise} m/s at {REALISTIC.dvl_rate:g} Hz, "
        f"acoustic fix {REALISTIC.fix_noise} m at {REALISTIC.fix_rate:g} Hz fused with the DVL and the surge model: "
        "`xauv_mj/sensors/model_aided.py`). "
        "`robust` is the noise-robust variant of the proposed controller (`xauv_mj/control/noise_robust.py`). "
        "The faults strike at half the horizon (60 s); errors are the true position error (m) from 50 s on "
        "(fault runs: from 30 s after the fault), the transient is the peak error in the 30 s after it; fin "
        "rates are of the true fin angles (deg/s); the switch jump is the largest fin-command step at the DVL's "
        "failure, beside the 95th percentile of the steps in the 10 s before; the detector runs on every row "
        "(an alarm on a fault-free run, on the wrong fin or before the fault is a false alarm).",
        "",
    ]
    header = (
        "| controller | DVL | mean error m | max error m | fin rate rms / max deg/s | detected fin | "
        "delay s | angle error deg | transient m | switch jump (typical) deg | false alarm |"
    )
    group = None
    for row in rows:
        if row["group"] != group:
            group = row["group"]
            lines += ["", f"**{group}**", "", header, "|" + "---|" * 11]
        if row["diverged"]:
            lines.append(
                f"| {row['controller']} | {row['use_dvl']} | diverged: {row['diverged'][:60]} |" + " |" * 8
            )
            continue
        lines.append(
            f"| {row['controller']} | {'yes' if row['use_dvl'] else 'no'} | {row['mean_error']:.3f} | "
            f"{row['max_error']:.3f} | {row['fin_rate_rms']:.1f} / {row['fin_rate_max']:.1f} | "
            f"{row['detected_fin'] or '-'} | {_cell(row['detection_delay'], '.2f')} | "
            f"{_cell(row['angle_error_deg'], '.3f')} | {_cell(row['transient'], '.3f')} | "
            f"{_switch(row)} | {'YES' if row['false_alarm'] else 'no'} |"
        )
    return "\n".join(lines) + "\n"
