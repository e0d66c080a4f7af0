"""The Monte Carlo table and summary: quantiles of AVE and MAX, failure rate, detection delays.

A *failure* is an episode that diverged (or raised), or whose steady-state MAX error (t >= 50 s)
exceeds one hull length, 1.33 m (:data:`FAILURE_MAX_ERROR`): the vehicle has lost the path.
Quantiles are over the episodes that did not fail, so a failure is counted once, in the rate.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from xauv_mj.experiments.files import atomic_write_text
from xauv_mj.vehicle.params import HullGeometry

FAILURE_MAX_ERROR = HullGeometry().length  # m
TABLE_COLUMNS = (
    "plant",
    "task",
    "policy",
    "flown",
    "seed",
    "status",
    "failed",
    "AVE",
    "MAX",
    "STDEV",
    "final_error",
    "largest_perturbation",
    "detection_delays",
    "false_alarms",
    "wall_time",
    "options",
    "message",
)
QUANTILES = (("median", 50.0), ("p95", 95.0), ("p99", 99.0))


def failed(row: Mapping[str, Any]) -> bool:
    """True if the episode of ``row`` diverged, raised, or lost the path (MAX > FAILURE_MAX_ERROR)."""
    if row["status"] != "ok":
        return True
    value = row.get("MAX")
    return value is None or not math.isfinite(value) or value > FAILURE_MAX_ERROR


def group_key(row: Mapping[str, Any]) -> tuple[str, str, str]:
    """(plant, task, policy) of a row: the episodes a summary row pools."""
    return row["plant"], row["task"], row["policy"]


def _quantiles(values: Sequence[float]) -> dict[str, float]:
    if not values:
        return {name: math.nan for name, _ in QUANTILES}
    return {name: float(np.percentile(values, q)) for name, q in QUANTILES}


def detection_summary(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, float]]:
    """Per fault ("fin 1 jam"): delay quantiles (s) over the detections at or after the fault, and
    the counts detected, missed (no detection: stored as NaN or null) and early (flagged before the
    fault struck). Over every episode, failed or not: a missed fault often is the failure."""
    delays: dict[str, list[float | None]] = {}
    for r in rows:
        if r.get("status") == "ok":
            for kind, value in (r.get("detection_delays") or {}).items():
                delays.setdefault(kind, []).append(value)
    out = {}
    for kind, values in delays.items():
        found = [v for v in values if v is not None and math.isfinite(v)]
        late = [v for v in found if v >= 0.0]
        entry: dict[str, float] = dict(_quantiles(late))
        entry.update(detected=len(late), missed=len(values) - len(found), early=len(found) - len(late))
        out[kind] = entry
    return out


def summarize(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One summary row per (plant, task, policy), in the order the groups first appear."""
    groups: dict[tuple[str, str, str], list[Mapping[str, Any]]] = {}
    for row in rows:
        groups.setdefault(group_key(row), []).append(row)
    out = []
    for (plant, task, policy), members in groups.items():
        good = [r for r in members if not failed(r)]
        bad = [r for r in members if failed(r)]
        entry: dict[str, Any] = dict(plant=plant, task=task, policy=policy, episodes=len(members))
        entry["failures"] = len(bad)
        entry["failure_rate"] = len(bad) / len(members)
        entry["failed_seeds"] = sorted(r["seed"] for r in bad)
        entry["diverged_seeds"] = sorted(r["seed"] for r in members if r["status"] == "diverged")
        for metric in ("AVE", "MAX"):
            for name, value in _quantiles([r[metric] for r in good]).items():
                entry[f"{metric}_{name}"] = value
        entry["detection_delays"] = detection_summary(members)
        entry["false_alarm_episodes"] = sum(1 for r in members if r.get("false_alarms"))
        out.append(entry)
    return out


def table_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    """The per-episode table as CSV text (one row per episode, TABLE_COLUMNS)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(TABLE_COLUMNS)
    for row in rows:
        values = dict(row, failed=failed(row))
        cells = []
        for col in TABLE_COLUMNS:
            v = values.get(col, "")
            cells.append(json.dumps(v, sort_keys=True) if isinstance(v, (dict, list)) else v)
        writer.writerow(cells)
    return buf.getvalue()


def _cm(v: float) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{100.0 * v:.2f}"


def summary_markdown(summary: Sequence[Mapping[str, Any]]) -> str:
    """The summary as a Markdown table (errors in cm)."""
    lines = [
        f"Failure: diverged, raised, or steady-state MAX error > {FAILURE_MAX_ERROR:.2f} m (one hull length).",
        "AVE and MAX quantiles (cm) over the episodes that did not fail.",
        "",
        "| plant | task | policy | episodes | failure rate | AVE median | AVE p95 | AVE p99 "
        "| MAX median | MAX p95 | MAX p99 | failed seeds |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        seeds = ", ".join(str(x) for x in s["failed_seeds"][:10]) + (
            " ..." if len(s["failed_seeds"]) > 10 else ""
        )
        lines.append(
            f"| {s['plant']} | {s['task']} | {s['policy']} | {s['episodes']} | {100 * s['failure_rate']:.1f} % | "
            + " | ".join(_cm(s[f"{m}_{q}"]) for m in ("AVE", "MAX") for q, _ in QUANTILES)
            + f" | {seeds or '-'} |"
        )
    for s in summary:
        for kind, d in s["detection_delays"].items():
            lines.append(f"\nDetection of {kind} ({s['policy']}, {s['plant']}): " + delay_text(d))
    return "\n".join(lines) + "\n"


def delay_text(d: Mapping[str, float]) -> str:
    """One detection_summary entry as text: the counts, then the delay quantiles in s."""
    counts = f"{d['detected']} detected, {d['missed']} missed, {d['early']} early"
    return counts + "".join(f", {q} {d[q]:.2f} s" for q, _ in QUANTILES if math.isfinite(d[q]))


def write_outputs(out: Path, rows: Sequence[Mapping[str, Any]]) -> dict[str, Path]:
    """results.csv, summary.json and summary.md in ``out`` (atomic writes)."""
    summary = summarize(rows)
    return {
        "table": atomic_write_text(out / "results.csv", table_csv(rows)),
        "summary": atomic_write_text(
            out / "summary.json", json.dumps(summary, indent=1, sort_keys=True) + "\n"
        ),
        "summary_md": atomic_write_text(out / "summary.md", summary_markdown(summary)),
    }
