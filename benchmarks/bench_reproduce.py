"""Benchmark of the cold reproduction: `xauv reproduce --jobs N` into a fresh folder, per section.

Target (issue 12): the full reproduction <= 5 min on the 2-core development machine with
``--jobs 2`` and an empty cache. Runs :func:`xauv_mj.experiments.reproduction.reproduce` once
into a temporary folder and prints its wall time and the report's split (the paper episodes, the
end of the section "Sensors and faults", the end of the 6-DOF section), with the load average
before and after. ``--map`` also times the trim map alone (cold, the same pool size). Run:

    python benchmarks/bench_reproduce.py [--jobs 2] [--map]

Prints the figures; asserts nothing (timings depend on the machine and its load: compare two
versions back to back, in the same session).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import tempfile
import time

from xauv_mj.experiments.reproduction import reproduce
from xauv_mj.experiments.reproduction.six_dof import compute_map, worker_pool


def cold_reproduction(jobs: int) -> tuple[float, str]:
    """(wall s, the report's wall-time line) of a reproduction into an empty folder."""
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        reproduce(out, jobs=jobs, progress=False)
        wall = time.perf_counter() - start
        line = next(x for x in (pathlib.Path(out) / "REPORT.md").read_text().splitlines() if "wall time" in x)
    return wall, line.strip("- ")


def cold_map(jobs: int) -> float:
    """Wall s of the full trim map into an empty cache."""
    with tempfile.TemporaryDirectory() as out, worker_pool(jobs) as pool:
        start = time.perf_counter()
        compute_map(pathlib.Path(out), pool, quick=False)
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--map", action="store_true", help="also time the trim map alone")
    args = parser.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    if args.map:
        print(f"trim map, cold, {args.jobs} job(s): {cold_map(args.jobs):.1f} s")
    wall, line = cold_reproduction(args.jobs)
    print(f"xauv reproduce --jobs {args.jobs}, cold: {wall:.1f} s ({line})")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
