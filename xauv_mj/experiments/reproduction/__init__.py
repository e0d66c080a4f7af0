"""Reproduction of the paper's Section 4 and the comparison of its model with rigid-body physics.

:func:`reproduce` runs every scenario of Sections 4.2-4.4 on three plants (the paper's ODE, MuJoCo
planar, MuJoCo 6-DOF) in parallel processes, caching each episode by its specification and the code
version; then it draws the figures and writes a report whose tables and claim verdicts are computed
from the runs. The jobs live in one module each: :mod:`.scenarios` (the runs), :mod:`.claims`
(metrics and claims), :mod:`.cache` (cache and process pool), :mod:`.figures`, :mod:`.report`.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import time
from collections.abc import Sequence

from xauv_mj.experiments import arguments, executor
from xauv_mj.experiments.cache import code_version
from xauv_mj.experiments.files import atomic_write_text, default_output, ensure_writable_dir
from xauv_mj.experiments.reproduction import defaults, faults
from xauv_mj.experiments.reproduction.claims import claims
from xauv_mj.experiments.reproduction.report import write_report
from xauv_mj.experiments.reproduction.scenarios import (
    PLANTS,
    QUICK_TIME_LIMIT,
    Run,
    check_errata,
    errata_effects,
    paper_runs,
    paper_scenarios,
    with_horizontal,
)

DEFAULT_OUT = default_output("reproduction")
SIX_DOF = "mujoco-6dof"


def _six_dof_role(name: str) -> bool:
    """The scenarios whose 6-DOF logs are the 6-DOF section's baseline (today's controller)."""
    return name in ("nominal", "case2", "case5", "case6", "case7") or name.startswith("sweep")


def _check(jobs: int, plants: Sequence[str]) -> None:
    if jobs < 1:
        raise ValueError(f"jobs must be a positive integer, got {jobs!r}")
    for p in plants:
        if p not in PLANTS:
            raise ValueError(f"unknown plant {p!r}; expected some of {list(PLANTS)}")
    if "paper" not in plants:
        raise ValueError("the paper plant is the reference of every comparison; include 'paper'")


def reproduce(
    out_dir: str | os.PathLike = DEFAULT_OUT,
    jobs: int = 1,
    quick: bool = False,
    plants: Sequence[str] = PLANTS,
    progress: bool = True,
) -> dict[str, object]:
    """Run the whole reproduction; write figures, ``REPORT.md``, ``claims.json`` and the episode cache."""
    from xauv_mj.experiments.reproduction.figures import make_figures  # matplotlib: only when drawing

    _check(jobs, plants)
    out = ensure_writable_dir(out_dir)
    t0 = time.perf_counter()
    scenarios = paper_scenarios(quick)
    runs = paper_runs(scenarios, plants)
    store = executor.Store(out / "cache", compress=False)
    done = executor.execute([r.episode for r in runs], store=store, jobs=jobs, progress=progress)
    results = {r.key: with_horizontal(d.value) for r, d in zip(runs, done)}
    t_runs = time.perf_counter() - t0
    figures = make_figures(results, scenarios, out / "figures", plants)
    horizon = scenarios["nominal"].time_limit
    errata = errata_effects(out / "cache" / "errata", horizon, jobs)
    check_errata(errata)
    timings = {"runs": t_runs, "errata": time.perf_counter() - t0}
    # the sections on the MuJoCo plants: "Sensors and faults" (planar), the default policy
    extra = _sections(out, plants, jobs, quick)
    timings["sections"] = time.perf_counter() - t0
    meta = _meta(out, jobs, quick, plants, horizon, runs, sum(not d.cached for d in done), timings)
    if SIX_DOF in plants:  # the 6-DOF fault section: the trim map and the fault-tolerant modes
        from xauv_mj.experiments.reproduction.six_dof_report import six_dof_section  # matplotlib

        logs = {k: results[Run(s, "proposed", SIX_DOF).key] for k, s in scenarios.items() if _six_dof_role(k)}
        six_lines, six_figures = six_dof_section(out, logs, jobs, quick)
        extra, figures = [*six_lines, "", *extra], [*figures, *six_figures]
        meta["wall time"] += f"; 6-DOF fault section to {time.perf_counter() - t0:.1f} s"
    text = write_report(out / "REPORT.md", results, scenarios, figures, meta, plants, errata, extra)
    verdicts = [dataclasses.asdict(c) for c in claims(results, scenarios, "paper")]
    atomic_write_text(out / "claims.json", json.dumps(verdicts, indent=1))
    return {
        "report": str(out / "REPORT.md"),
        "figures": figures,
        "episodes": len(runs),
        "ran": sum(not d.cached for d in done),
        "wall_time": time.perf_counter() - t0,  # every section, the 6-DOF one included
        "text": text,
    }


def _sections(out: pathlib.Path, plants: Sequence[str], jobs: int, quick: bool) -> list[str]:
    """The Markdown of the sections beyond the paper that run on the MuJoCo plants: "Sensors and
    faults" (planar) and the default policy (every plant given)."""
    lines = []
    if "mujoco" in plants:
        lines.append(faults.markdown(faults.fault_section(out / "cache" / "faults", jobs, quick)))
    lines.append(defaults.markdown(defaults.default_rows(out / "cache" / "defaults", plants, jobs, quick)))
    return lines


def _meta(out, jobs: int, quick: bool, plants, horizon: float, runs, ran: int, timings) -> dict[str, str]:
    """The report's header: the command, horizon, episodes, code version and wall times."""
    command = f"xauv reproduce --out {out} --jobs {jobs}" + (" --quick" if quick else "")
    if tuple(plants) != PLANTS:
        command += "".join(f" --plant {p}" for p in plants)
    return {
        "command": command,
        "horizon": f"{horizon:.0f} s" + (" (quick)" if quick else ""),
        "episodes": f"{len(runs)} on {len(plants)} plants",
        "code version": code_version(),
        "episodes run (the rest from the cache)": str(ran),
        "wall time": (
            f"{timings['sections']:.1f} s ({timings['runs']:.1f} s of episodes, figures and errata to "
            f"{timings['errata']:.1f} s, {jobs} job(s))"
        ),
    }


def add_subcommand(subparsers) -> None:
    """``xauv reproduce [--out DIR] [--jobs N] [--quick]``."""
    p = subparsers.add_parser("reproduce", help="reproduce Section 4 on three plants: figures and a report")
    p.add_argument(
        "--out", type=arguments.folder, default=DEFAULT_OUT, help="output folder (default: %(default)s)"
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=os.cpu_count() or 1,
        help="parallel processes (default: the number of cores, %(default)s)",
    )
    p.add_argument(
        "--quick", action="store_true", help=f"{QUICK_TIME_LIMIT:.0f} s horizon and coarse sweeps (CI)"
    )
    p.add_argument(
        "--plant",
        action="append",
        dest="plants",
        metavar="PLANT",
        help=f"a plant to run ({', '.join(PLANTS)}; repeat for more; default all, 'paper' always)",
    )
    p.set_defaults(func=_cli)


def _cli(args) -> int:
    plants = PLANTS if args.plants is None else tuple(dict.fromkeys(["paper", *args.plants]))
    result = reproduce(args.out, jobs=args.jobs, quick=args.quick, plants=plants)
    verdicts = [c["confirmed"] for c in json.loads((pathlib.Path(args.out) / "claims.json").read_text())]
    print(
        f"{result['episodes']} episodes ({result['ran']} run, the rest cached) in {result['wall_time']:.1f} s"
    )
    print(
        f"report:  {result['report']}  ({sum(verdicts)} of {len(verdicts)} claims of Section 4 confirmed on the paper ODE)"
    )
    print(f"figures: {pathlib.Path(args.out) / 'figures'} ({len(result['figures'])} PNG files)")
    return 0
