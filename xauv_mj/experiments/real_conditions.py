"""The "real conditions" report: proposed, its noise-robust variant, SMC and PID over Monte Carlo
episodes per condition, and the sweeps that find the level at which each breaks.

:data:`~xauv_mj.experiments.conditions.CONDITIONS` is the list of conditions as data
(xauv_mj/experiments/conditions.py): a name, the plant, the task and its options. Add a row to compare under another condition (the sensor and fault tasks of the issue
"Real sensors ..." plug in as rows: every random quantity comes from the episode's seed). Each
condition runs ``n`` seeds of every controller through :mod:`xauv_mj.experiments.montecarlo`
(resumable, one folder per condition) and the report says, with numbers, whether the proposed
controller's advantage survives and what breaks first. ``xauv conditions`` is a sibling of
``xauv reproduce`` so that the reproduction stays within its 5 minutes.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from xauv_mj.errors import DivergenceError
from xauv_mj.experiments import mc_summary, montecarlo, runner
from xauv_mj.experiments.conditions import (
    BREAK_FAILURE_RATE,
    CONDITIONS,
    CONTROLLER_ORDER,
    SWEEP_CONDITIONS,
    SWEEPS,
    Condition,
    Sweep,
)
from xauv_mj.experiments.files import atomic_write_text, ensure_writable_dir
from xauv_mj.vehicle.fin_stall import FinStall


def _plan(c: Condition, n: int, duration: float | None, controllers: Sequence[str] | None) -> list:
    return montecarlo.plan(
        c.task,
        n,
        plants=(c.plant,),
        controllers=c.controllers if controllers is None else controllers,
        task_kwargs=dict(c.options),
        time_limit=duration,
    )


def collect(
    out: str | Path,
    *,
    n: int = 100,
    duration: float | None = None,
    conditions: Sequence[Condition] = CONDITIONS,
    controllers: Sequence[str] | None = None,
) -> dict[str, list[dict[str, Any]]]:
    """The rows already in ``out`` for every condition (none run): a report of a partial run."""
    out = Path(out)
    found = {
        c.name: montecarlo.load_rows(out / c.folder, _plan(c, n, duration, controllers)) for c in conditions
    }
    return {name: rows for name, rows in found.items() if rows}


def run_conditions(
    out: str | Path,
    *,
    n: int = 100,
    jobs: int = 1,
    backend: str = "local",
    duration: float | None = None,
    conditions: Sequence[Condition] = CONDITIONS,
    controllers: Sequence[str] | None = None,
) -> dict[str, list[dict[str, Any]]]:
    """The Monte Carlo rows of every condition (resuming what ``out`` already holds); ``controllers``
    replaces each condition's own (Condition.controllers)."""
    from xauv_mj.experiments.mc_figures import write_figures

    out = ensure_writable_dir(out)
    results = {}
    for c in conditions:
        episodes = _plan(c, n, duration, controllers)
        start = time.perf_counter()
        rows = montecarlo.run(episodes, out / c.folder, jobs=jobs, backend=backend)
        mc_summary.write_outputs(out / c.folder, rows)
        write_figures(out / c.folder, rows)
        print(f"{c.name}: {len(rows)} episodes ({time.perf_counter() - start:.0f} s)")
        results[c.name] = rows
    return results


def _cm(v: float) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{100 * v:.2f}"


def _by_controller(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    return {s["controller"]: s for s in mc_summary.summarize(rows)}


def report_markdown(results: Mapping[str, Sequence[Mapping[str, Any]]], conditions=CONDITIONS) -> str:
    """The report: one table row per condition and controller, the advantage and what breaks first."""
    lines = [
        "# Real conditions: proposed, its noise-robust variant, SMC and PID over Monte Carlo episodes",
        "",
        "Failure: the episode diverged, or its steady-state MAX error exceeds one hull length",
        f"({mc_summary.FAILURE_MAX_ERROR:.2f} m). AVE and MAX in cm over the surviving episodes, t >= 50 s.",
        "Ratio: the baseline's median AVE over the proposed controller's (> 1: the proposed controller",
        "tracks better).",
        "",
        "| condition | plant | controller | episodes | failure rate | AVE median | AVE p95 | MAX median | MAX p95 | ratio |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in conditions:
        if c.name not in results:
            continue
        summary = _by_controller(results[c.name])
        ref = summary.get("proposed", {}).get("AVE_median", math.nan)
        for name in CONTROLLER_ORDER:
            s = summary.get(name)
            if s is None:
                continue
            ratio = s["AVE_median"] / ref if name != "proposed" and ref and math.isfinite(ref) else math.nan
            lines.append(
                f"| {c.name} | {c.plant} | {name} | {s['episodes']} | {100 * s['failure_rate']:.1f} % "
                f"| {_cm(s['AVE_median'])} | {_cm(s['AVE_p95'])} | {_cm(s['MAX_median'])} | {_cm(s['MAX_p95'])} "
                f"| {'-' if not math.isfinite(ratio) else f'{ratio:.2f}'} |"
            )
    lines += ["", "## What breaks first", ""]
    for name in CONTROLLER_ORDER:
        lines.append(f"- {name}: {_first_break(results, conditions, name)}")
    return "\n".join(lines) + "\n" + detection_markdown(results, conditions)


def detection_markdown(results: Mapping[str, Sequence[Mapping[str, Any]]], conditions=CONDITIONS) -> str:
    """The fin fault detector per fault condition and controller: counts, delay quantiles, false alarms."""
    lines = []
    for c in conditions:
        for name, s in _by_controller(results.get(c.name, ())).items():
            for kind, d in s["detection_delays"].items():
                lines.append(
                    f"- {c.name}, {name}: {kind}: {mc_summary.delay_text(d)}; episodes with a false "
                    f"alarm (a healthy fin flagged) {s['false_alarm_episodes']} of {s['episodes']}"
                )
    lines += _false_alarm_lines(results, conditions)
    if not lines:
        return ""
    head = ["", "## Fault detection", "", "Delay: from the fault to the detector's flag (s), over the"]
    head.append("episodes that ran to the end; early: flagged before the fault struck.")
    return "\n".join([*head, "", *lines]) + "\n"


def _false_alarm_lines(results, conditions) -> list[str]:
    """Per fault-free condition with real sensors (the detector runs, nothing to find): the episodes
    in which it flagged a fin, over all controllers, and the simulated hours they cover."""
    lines = []
    for c in conditions:
        rows = [r for r in results.get(c.name, ()) if r["status"] == "ok"]
        if not rows or "sensors" not in dict(c.options) or any(r.get("detection_delays") for r in rows):
            continue
        flagged = sum(bool(r.get("false_alarms")) for r in rows)
        limits = [r.get("time_limit") for r in rows]
        span = f"{sum(limits) / 3600.0:.1f} simulated hours, " if None not in limits else ""
        lines.append(
            f"- {c.name}, fault-free: {flagged} of {len(rows)} episodes with a false alarm "
            f"({span}every controller)"
        )
    return lines


def failed_markdown(results: Mapping[str, Sequence[Mapping[str, Any]]], conditions=CONDITIONS) -> str:
    """Where a controller breaks (fails > BREAK_FAILURE_RATE): its errors over every finished episode.

    The main table's quantiles leave the failed episodes out; where most fail, this says how far
    off the path they are.
    """
    lines = []
    for c in conditions:
        for name, s in _by_controller(results.get(c.name, ())).items():
            if s["failure_rate"] <= BREAK_FAILURE_RATE:
                continue
            done = [r for r in results[c.name] if r["controller"] == name and r["status"] == "ok"]
            ave = float(np.median([r["AVE"] for r in done])) if done else math.nan
            top = float(np.median([r["MAX"] for r in done])) if done else math.nan
            lines.append(
                f"| {c.name} | {name} | {100 * s['failure_rate']:.0f} % | {len(done)} | {_cm(ave)} | {_cm(top)} |"
            )
    head = [
        "## Where a controller breaks: errors over every finished episode",
        "",
        "Failed episodes included (not the diverged ones, which have no error); cm.",
        "",
        "| condition | controller | failure rate | finished episodes | AVE median | MAX median |",
        "|---|---|---|---|---|---|",
    ]
    return "\n".join([*head, *lines]) + "\n" if lines else ""


def net_buoyancy(row: Mapping[str, Any]) -> float:
    """B - W (N) of the plant the episode of ``row`` drew: its environment reset again, no step run."""
    env = runner.make_environment(
        row["task"],
        row["plant"],
        seed=row["seed"],
        time_limit=row["time_limit"],
        task_kwargs=row["task_kwargs"],
    )
    env.reset()
    draw = env.task.perturbation
    p = env.task.params if draw is None else draw.vehicle(env.task.params)
    return p.B - p.W


def buoyancy_markdown(results: Mapping[str, Sequence[Mapping[str, Any]]], conditions=CONDITIONS) -> str:
    """For the uncertain conditions: the net buoyancy B - W of the failed and surviving episodes."""
    lines = ["## Failures against the drawn net buoyancy", ""]
    lines.append(
        "| condition | controller | failed | survivors' largest B - W (N) | failures' smallest B - W (N) |"
    )
    lines.append("|---|---|---|---|---|")
    for c in conditions:
        if not dict(c.options).get("uncertainty") or c.name not in results:
            continue
        for name in CONTROLLER_ORDER:
            rows = [r for r in results[c.name] if r["controller"] == name]
            if not rows:
                continue
            nets = [(net_buoyancy(r), mc_summary.failed(r)) for r in rows]
            ok = [b for b, f in nets if not f]
            bad = [b for b, f in nets if f]
            lines.append(
                f"| {c.name} | {name} | {len(bad)} of {len(rows)} | {max(ok, default=math.nan):.2f} "
                f"| {min(bad, default=math.nan):.2f} |"
            )
    return "\n".join(lines) + "\n"


def _first_break(results, conditions, controller: str) -> str:
    """The first condition (in table order) where ``controller`` fails more than BREAK_FAILURE_RATE."""
    for c in conditions:
        s = _by_controller(results.get(c.name, ())).get(controller)
        if s is not None and s["failure_rate"] > BREAK_FAILURE_RATE:
            return (
                f"{c.name} ({100 * s['failure_rate']:.0f} % of {s['episodes']} episodes fail; "
                f"seeds {s['failed_seeds'][:5]})"
            )
    return f"nothing in the table fails more than {100 * BREAK_FAILURE_RATE:.0f} % of its episodes"


def breaking_level(sweep: Sweep, results: Mapping[str, Sequence[Mapping[str, Any]]], controller: str):
    """The first level of ``sweep`` at which ``controller`` fails more than BREAK_FAILURE_RATE of
    its episodes (None: no level run breaks it), and that failure rate."""
    for level, c in zip(sweep.levels, sweep.conditions):
        s = _by_controller(results.get(c.name, ())).get(controller)
        if s is not None and s["failure_rate"] > BREAK_FAILURE_RATE:
            return level, s["failure_rate"]
    return None, 0.0


def _cell(s: Mapping[str, Any] | None) -> str:
    """'failure rate, median AVE' of one controller's summary at one level."""
    if s is None:
        return "-"
    ave = "-" if not math.isfinite(s["AVE_median"]) else f"{100 * s['AVE_median']:.1f} cm"
    return f"{100 * s['failure_rate']:.0f} %, {ave}"


def sweeps_markdown(
    results: Mapping[str, Sequence[Mapping[str, Any]]], sweeps: Sequence[Sweep] = SWEEPS
) -> str:
    """One table per sweep (failure rate and median AVE of the survivors per level and controller)
    and the level at which each controller breaks."""
    lines = ["## At what level it breaks: sweeps", ""]
    lines.append("Each cell: failure rate, median AVE of the surviving episodes (t >= 50 s).")
    for sweep in sweeps:
        present = [
            n
            for n in CONTROLLER_ORDER
            if any(r["controller"] == n for c in sweep.conditions for r in results.get(c.name, ()))
        ]
        if not present:
            continue
        lines += ["", f"### {sweep.name}", "", f"| {sweep.unit} | " + " | ".join(present) + " |"]
        lines.append("|---" * (len(present) + 1) + "|")
        for level, c in zip(sweep.levels, sweep.conditions):
            summary = _by_controller(results.get(c.name, ()))
            cells = [_cell(summary.get(n)) for n in present]
            lines.append(f"| {level:g} | " + " | ".join(cells) + " |")
        lines.append("")
        for name in present:
            level, rate = breaking_level(sweep, results, name)
            verdict = (
                f"breaks at {level:g} {sweep.unit} ({100 * rate:.0f} % fail)"
                if level is not None
                else f"holds at every level run (failure rate <= {100 * BREAK_FAILURE_RATE:.0f} %)"
            )
            lines.append(f"- {name}: {verdict}")
    return "\n".join(lines) + "\n"


STALL_TASKS = ("nominal", "case2", "case3", "case7", "case8")  # the paper's runs that push the fins hardest


def stall_study(
    controller: str = "proposed", plant: str = "mujoco", duration: float | None = None
) -> list[dict[str, Any]]:
    """The paper's scenarios with eq. (4)'s linear lift and with stalled fins: one row each.

    Each row has the steady-state AVE and MAX of both (NaN if diverged), the largest commanded fin
    angle and the share of control steps with a measured fin angle beyond the stall angle.
    """
    stall_angle = FinStall().stall_angle
    rows = []
    for task in STALL_TASKS:
        row: dict[str, Any] = dict(task=task, controller=controller, plant=plant)
        for label, options in (("linear", {}), ("stall", {"fin_stall": True})):
            try:
                result = runner.run(task, controller, plant, time_limit=duration, task_kwargs=options)
            except DivergenceError as e:
                row.update({f"{label}_AVE": math.nan, f"{label}_MAX": math.nan, f"{label}_note": str(e)})
                continue
            log = result.log
            row[f"{label}_AVE"] = result.statistics["AVE"]
            row[f"{label}_MAX"] = result.statistics["MAX"]
            row[f"{label}_max_command_deg"] = float(np.degrees(np.nanmax(np.abs(log["fins_cmd"]))))
            row[f"{label}_beyond_stall"] = float(np.mean(np.any(np.abs(log["fins"]) > stall_angle, axis=1)))
        rows.append(row)
    return rows


def stall_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The stall study as a Markdown table (errors in cm)."""
    lines = [
        "## The paper's controller with stalling fins",
        "",
        "Fins stall at 13.6 deg (docs/fin_stall.md); the controller still commands up to 30 deg and models",
        "linear lift. One 150 s episode per row; AVE and MAX over t >= 50 s, in cm.",
        "",
        "| task | AVE linear | AVE stall | MAX linear | MAX stall | largest command (deg) | steps beyond stall |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['task']} | {_cm(r['linear_AVE'])} | {_cm(r['stall_AVE'])} | {_cm(r['linear_MAX'])} "
            f"| {_cm(r['stall_MAX'])} | {r.get('stall_max_command_deg', math.nan):.1f} "
            f"| {100 * r.get('stall_beyond_stall', math.nan):.1f} % |"
        )
    return "\n".join(lines) + "\n"


def add_subcommand(subparsers) -> None:
    """``xauv conditions [--n N] [--n-sweep M] [--jobs J] [--out DIR] [--duration S] [--backend]``."""
    p = subparsers.add_parser("conditions", help="the real-conditions report: Monte Carlo per condition")
    p.add_argument("--n", type=int, default=100, help="episodes per condition and controller (default 100)")
    p.add_argument(
        "--n-sweep",
        type=int,
        default=10,
        help="episodes per sweep level and controller (default 10; 0: no sweeps)",
    )
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel episodes (default: CPUs)")
    p.add_argument("--out", default="real_conditions", help="result folder (rerun to resume)")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the task's 150)")
    p.add_argument("--backend", default="local", help="local | dask")
    p.add_argument(
        "--report-only", action="store_true", help="report the episodes already in --out, run none"
    )
    p.set_defaults(func=_cli)


def _results(args, conditions: Sequence[Condition], n: int) -> dict[str, list[dict[str, Any]]]:
    """The rows of ``conditions``: run (resuming) or, with --report-only, those already stored."""
    if args.report_only:
        return collect(args.out, n=n, duration=args.duration, conditions=conditions)
    return run_conditions(
        args.out, n=n, jobs=args.jobs, backend=args.backend, duration=args.duration, conditions=conditions
    )


def _cli(args) -> int:
    montecarlo.check_count(args.n)
    if args.n_sweep != 0:
        montecarlo.check_count(args.n_sweep)
    results = _results(args, CONDITIONS, args.n)
    parts = [report_markdown(results), failed_markdown(results), buoyancy_markdown(results)]
    if args.n_sweep:
        parts.append(sweeps_markdown({**results, **_results(args, SWEEP_CONDITIONS, args.n_sweep)}))
    text = "\n".join(p for p in parts if p) + "\n" + stall_markdown(stall_study())
    path = atomic_write_text(Path(args.out) / "REPORT.md", text)
    print(text)
    print(f"wrote {path}")
    return 0
