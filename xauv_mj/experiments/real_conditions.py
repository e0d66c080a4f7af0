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
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from xauv_mj.experiments import arguments, executor, mc_summary, montecarlo
from xauv_mj.experiments.cache import code_version
from xauv_mj.experiments.conditions import (
    BREAK_FAILURE_RATE,
    CONDITIONS,
    POLICY_ORDER,
    SWEEP_CONDITIONS,
    SWEEPS,
    Condition,
    Sweep,
)
from xauv_mj.experiments.episode import Episode, from_dict
from xauv_mj.experiments.files import atomic_write_text, default_output, ensure_writable_dir
from xauv_mj.experiments.measures import SUMMARY, Measure
from xauv_mj.vehicle.fin_stall import FinStall

DEFAULT_OUT = default_output("conditions")
FIGURES = "figures"  # the report's figures, <condition folder>_error_cdf.png and the like


def _plan(c: Condition, n: int, duration: float | None, policies: Sequence[str] | None) -> list[Episode]:
    options = dict(c.options)
    return montecarlo.plan(
        c.task,
        n,
        plants=(c.plant,),
        policies=c.policies if policies is None else policies,
        options=options,
        sensors=options.pop("sensors", None),
        duration=duration,
    )


def collect(
    out: str | Path,
    *,
    n: int = 100,
    duration: float | None = None,
    conditions: Sequence[Condition] = CONDITIONS,
    policies: Sequence[str] | None = None,
) -> dict[str, list[dict[str, Any]]]:
    """The valid rows already in ``out`` for every condition (none run): a report of a partial run."""
    out = Path(out)
    found = {}
    for c in conditions:
        folder = out / c.folder / montecarlo.EPISODE_DIR
        if folder.is_dir():
            store = executor.Store(folder, SUMMARY)
            rows = [store.load(e) for e in _plan(c, n, duration, policies)]
            found[c.name] = [r for r in rows if r is not None]
    return {name: rows for name, rows in found.items() if rows}


def run_conditions(
    out: str | Path,
    *,
    n: int = 100,
    jobs: int = 1,
    backend: str = "local",
    scheduler: str | None = None,
    duration: float | None = None,
    conditions: Sequence[Condition] = CONDITIONS,
    policies: Sequence[str] | None = None,
    progress: bool = False,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> dict[str, list[dict[str, Any]]]:
    """The Monte Carlo rows of every condition (resuming what ``out`` already holds); ``policies``
    replaces each condition's own (Condition.policies); ``progress`` and ``on_row`` (each row
    run, not read back) as in montecarlo.run."""
    from xauv_mj.experiments.mc_figures import write_figures

    out = ensure_writable_dir(out)
    results = {}
    for c in conditions:
        episodes = _plan(c, n, duration, policies)
        start = time.perf_counter()
        rows = montecarlo.run(
            episodes,
            out / c.folder,
            jobs=jobs,
            backend=backend,
            scheduler=scheduler,
            progress=progress,
            on_row=on_row,
        )
        mc_summary.write_outputs(out / c.folder, rows)
        write_figures(out / FIGURES, rows, prefix=f"{c.folder}_")
        print(f"{c.name}: {len(rows)} episodes ({time.perf_counter() - start:.0f} s)", flush=True)
        results[c.name] = rows
    return results


def _cm(v: float) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{100 * v:.2f}"


def _by_policy(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    return {s["policy"]: s for s in mc_summary.summarize(rows)}


def report_markdown(results: Mapping[str, Sequence[Mapping[str, Any]]], conditions=CONDITIONS) -> str:
    """The report: one table row per condition and controller, the advantage and what breaks first."""
    lines = [
        "Failure: the episode diverged, or its steady-state MAX error exceeds one hull length",
        f"({mc_summary.FAILURE_MAX_ERROR:.2f} m). AVE and MAX in cm over the surviving episodes, t >= 50 s.",
        "Ratio: the baseline's median AVE over the proposed controller's (> 1: the proposed controller",
        "tracks better).",
        "",
        "| condition | plant | policy | episodes | failure rate | AVE median | AVE p95 | MAX median | MAX p95 | ratio |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in conditions:
        if c.name not in results:
            continue
        summary = _by_policy(results[c.name])
        ref = summary.get("proposed", {}).get("AVE_median", math.nan)
        for name in POLICY_ORDER:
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
    for name in POLICY_ORDER:
        lines.append(f"- {name}: {_first_break(results, conditions, name)}")
    return "\n".join(lines) + "\n" + detection_markdown(results, conditions)


def detection_markdown(results: Mapping[str, Sequence[Mapping[str, Any]]], conditions=CONDITIONS) -> str:
    """The fin fault detector per fault condition and controller: counts, delay quantiles, false alarms."""
    lines = []
    for c in conditions:
        for name, s in _by_policy(results.get(c.name, ())).items():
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
        for name, s in _by_policy(results.get(c.name, ())).items():
            if s["failure_rate"] <= BREAK_FAILURE_RATE:
                continue
            done = [r for r in results[c.name] if r["policy"] == name and r["status"] == "ok"]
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
    env = from_dict(row["episode"]).environment()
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
        for name in POLICY_ORDER:
            rows = [r for r in results[c.name] if r["policy"] == name]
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
        s = _by_policy(results.get(c.name, ())).get(controller)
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
        s = _by_policy(results.get(c.name, ())).get(controller)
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
            for n in POLICY_ORDER
            if any(r["policy"] == n for c in sweep.conditions for r in results.get(c.name, ()))
        ]
        if not present:
            continue
        lines += ["", f"### {sweep.name}", "", f"| {sweep.unit} | " + " | ".join(present) + " |"]
        lines.append("|---" * (len(present) + 1) + "|")
        for level, c in zip(sweep.levels, sweep.conditions):
            summary = _by_policy(results.get(c.name, ()))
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
STALL_DIR = "stall"


def stall_numbers(outcome) -> dict[str, Any]:
    """One stall-study episode: its steady-state AVE and MAX (NaN if it diverged, with the reason),
    the largest commanded fin angle (deg) and the share of control steps with a measured fin angle
    beyond the stall angle."""
    if outcome.status != "ok":
        return {"AVE": math.nan, "MAX": math.nan, "note": outcome.message.splitlines()[0]}
    log = outcome.log
    stats = log.statistics()
    return {
        "AVE": stats["AVE"],
        "MAX": stats["MAX"],
        "max_command_deg": float(np.degrees(np.nanmax(np.abs(log["fins_cmd"])))),
        "beyond_stall": float(np.mean(np.any(np.abs(log["fins"]) > FinStall().stall_angle, axis=1))),
    }


def _check_stall(value: Any) -> None:
    if not isinstance(value, dict) or not all(isinstance(value.get(k), (int, float)) for k in ("AVE", "MAX")):
        raise ValueError(f"not a stall-study result: {value!r:.200}")


STALL = Measure("stall", stall_numbers, _check_stall, record="log")


def stall_episodes(policy: str = "proposed", plant: str = "mujoco") -> list[Episode]:
    """The paper's scenarios that push the fins hardest, with eq. (4)'s linear lift and with
    stalled fins, over the paper's 150 s."""
    return [
        Episode(task, plant, policy, options=options)
        for task in STALL_TASKS
        for options in ({}, {"fin_stall": True})
    ]


def stall_study(out: str | Path, *, jobs: int = 1, run: bool = True) -> list[dict[str, Any]]:
    """One row per task of :data:`STALL_TASKS`: the linear and the stalled episode's numbers
    (``linear_AVE``, ``stall_AVE``, ...), stored in ``out``/stall; ``run`` False: only those stored."""
    episodes = stall_episodes()
    store = executor.Store(Path(out) / STALL_DIR, STALL)
    if run:
        values = [r.value for r in executor.execute(episodes, measure=STALL, store=store, jobs=jobs)]
    else:
        values = [store.load(e) for e in episodes]
    rows = []
    for k, task in enumerate(STALL_TASKS):
        row: dict[str, Any] = dict(task=task, policy=episodes[2 * k].policy, plant=episodes[2 * k].plant)
        for label, value in zip(("linear", "stall"), values[2 * k : 2 * k + 2]):
            row.update(
                {f"{label}_{key}": v for key, v in (value or {"AVE": math.nan, "MAX": math.nan}).items()}
            )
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
    p.add_argument("--n", type=int, default=100, help="episodes per condition and policy (default 100)")
    p.add_argument(
        "--n-sweep",
        type=int,
        default=10,
        help="episodes per sweep level and policy (default 10; 0: no sweeps)",
    )
    p.add_argument(
        "--out",
        type=arguments.folder,
        default=DEFAULT_OUT,
        help=f"result folder (default {DEFAULT_OUT}; rerun to resume)",
    )
    p.add_argument(
        "--duration",
        type=arguments.duration,
        default=None,
        help="simulated seconds of the Monte Carlo episodes (default: the task's 150; the stall study is the paper's 150 s)",
    )
    arguments.add_backend_arguments(p)
    p.add_argument(
        "--report-only", action="store_true", help="report the episodes already in --out, run none"
    )
    p.set_defaults(func=_cli)


def _results(args, conditions: Sequence[Condition], n: int, ran: list) -> dict[str, list[dict[str, Any]]]:
    """The rows of ``conditions``: run (resuming) or, with --report-only, those already stored."""
    if args.report_only:
        return collect(args.out, n=n, duration=args.duration, conditions=conditions)
    return run_conditions(
        args.out,
        n=n,
        jobs=args.jobs,
        backend=args.backend,
        scheduler=args.scheduler,
        duration=args.duration,
        conditions=conditions,
        progress=not args.no_progress,
        on_row=ran.append,
    )


def _header(args, out: Path, results, wall: float, ran: int) -> str:
    """The report's first lines: the command that made it, the code version, the run's size and
    wall time, and its figures."""
    command = f"xauv conditions --n {args.n} --n-sweep {args.n_sweep} --jobs {args.jobs}"
    command += "" if args.duration is None else f" --duration {args.duration:g}"
    episodes = sum(len(rows) for rows in results.values())
    figures = sorted((out / FIGURES).glob("*.png")) if (out / FIGURES).is_dir() else []
    links = ", ".join(f"[{p.stem}]({FIGURES}/{p.name})" for p in figures)
    return (
        "# Real conditions: proposed, its noise-robust variant, SMC and PID over Monte Carlo episodes\n\n"
        f"Made by `{command}` (code version {code_version()}): {episodes} episodes of the report's "
        f"conditions, {ran} of them run by this command (the rest read back from its folder), "
        f"{wall / 60:.1f} min. The planar MuJoCo plant, {args.n} seeds of each policy per condition "
        f"and {args.n_sweep} per sweep level, {args.duration or 150:g} s episodes; every condition but "
        "the fault rows starts from the seeded random start, the fault rows run the nominal sinusoid "
        "with the fault time drawn from the seed. The interpretation is in docs/real_conditions.md.\n\n"
        + (f"Figures: {links}.\n\n" if links else "")
    )


def _cli(args) -> int:
    montecarlo.check_count(args.n)
    if args.n_sweep != 0:
        montecarlo.check_count(args.n_sweep, "--n-sweep")
    executor.check_jobs(args.jobs)
    executor.check_backend(args.backend, args.scheduler)
    out = ensure_writable_dir(args.out) if not args.report_only else Path(args.out)
    if args.report_only and not out.is_dir():
        raise ValueError(
            f"--report-only needs the results of an earlier run in --out, and {str(out)!r} is not a folder"
        )
    start = time.perf_counter()
    ran: list[dict[str, Any]] = []  # the conditions' rows this command ran (the rest were read back)
    results = _results(args, CONDITIONS, args.n, ran)
    parts = [report_markdown(results), failed_markdown(results), buoyancy_markdown(results)]
    if args.n_sweep:
        parts.append(sweeps_markdown({**results, **_results(args, SWEEP_CONDITIONS, args.n_sweep, [])}))
    stall = stall_study(out, jobs=args.jobs, run=not args.report_only)
    head = _header(args, out, results, time.perf_counter() - start, len(ran))
    text = head + "\n".join(p for p in parts if p) + "\n" + stall_markdown(stall)
    path = atomic_write_text(out / "REPORT.md", text)
    print(text)
    print(f"wrote {path}")
    return 0
