"""Benchmark of the Monte Carlo: throughput of planar 150 s episodes with 1 and 2 jobs.

Targets (issue 11): 1,000 planar episodes of 150 s in <= 10 min with 2 jobs; 2 jobs >= 1.8x as
fast as 1. Runs ``--episodes`` episodes (default 40) of ``random_start`` with the proposed
controller, first with one job then with two, each into a fresh folder, and extrapolates the
wall time of 1,000. Run:

    python benchmarks/bench_montecarlo.py [--episodes 40] [--task random_start] [--backend local]

Prints the figures; asserts nothing (timings depend on the machine and its load).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

from xauv_mj.experiments import montecarlo as mc


def throughput(task: str, episodes: int, jobs: int, backend: str, first_seed: int) -> float:
    """Wall seconds of ``episodes`` fresh episodes with ``jobs`` workers (pool start-up included)."""
    plan = mc.plan(task, episodes, plants=("mujoco",), controllers=("proposed",), first_seed=first_seed)
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        rows = mc.run(plan, out, jobs=jobs, backend=backend)
        wall = time.perf_counter() - start
    bad = [r["seed"] for r in rows if r["status"] != "ok"]
    if bad:
        print(f"  (episodes not ok: seeds {bad})")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--task", default="random_start")
    parser.add_argument("--backend", default="local")
    args = parser.parse_args()
    print(f"cpus: {os.cpu_count()}, load average {os.getloadavg()[0]:.2f}")
    results = {}
    for jobs in (1, 2):
        # Different seeds for the two runs: nothing is cached, and the work per episode is alike.
        wall = throughput(args.task, args.episodes, jobs, args.backend, first_seed=1000 * jobs)
        results[jobs] = wall
        per = wall / args.episodes
        print(
            f"jobs {jobs}: {args.episodes} episodes in {wall:.1f} s = {per:.2f} s/episode; "
            f"1,000 episodes would take {1000 * per / 60:.1f} min"
        )
    print(f"speed-up of 2 jobs over 1: {results[1] / results[2]:.2f}x (target >= 1.8x)")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
