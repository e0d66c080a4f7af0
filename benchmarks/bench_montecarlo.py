"""Benchmark of the Monte Carlo: throughput of planar 150 s episodes with 1 and 2 jobs.

Targets (issue 11): 1,000 planar episodes of 150 s in <= 10 min with 2 jobs; 2 jobs >= 1.8x as
fast as 1. Runs ``--episodes`` episodes (default 40) of ``random_start`` with the proposed
controller for each job count of ``--jobs`` (default 1 then 2), each into a fresh folder. For each
it prints the wall time, the steady rate (episodes a second between the first and the last to
finish, so without the workers' start-up: a fresh interpreter each, its imports and first
episode) and the wall time 1,000 episodes take at that rate after that start-up. Run:

    python benchmarks/bench_montecarlo.py [--episodes 40] [--jobs 1 2] [--rounds 1] [--task random_start]

``--episodes 1000 --jobs 2`` measures the target itself; ``--rounds R`` runs the job counts in turn
R times and prints the median speed-up, as this machine's speed drifts from minute to minute.
Prints the figures; asserts nothing (timings depend on the machine and its load).
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

from xauv_mj.experiments import montecarlo as mc


def throughput(task: str, episodes: int, jobs: int, backend: str, first_seed: int) -> dict[str, float]:
    """Wall time of ``episodes`` fresh episodes with ``jobs`` workers, its steady rate and start-up."""
    plan = mc.plan(task, episodes, plants=("mujoco",), policies=("proposed",), first_seed=first_seed)
    finished = []
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        rows = mc.run(
            plan, out, jobs=jobs, backend=backend, on_row=lambda row: finished.append(time.perf_counter())
        )
        wall = time.perf_counter() - start
    bad = [r["seed"] for r in rows if r["status"] != "ok"]
    if bad:
        print(f"  (episodes not ok: seeds {bad})")
    # The first `jobs` episodes carry the start-up; the rate is that of the rest.
    first = finished[jobs - 1] - start
    rate = (len(finished) - jobs) / (finished[-1] - finished[jobs - 1])
    return {"wall": wall, "rate": rate, "startup": first, "1000": first + (1000 - jobs) / rate}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--task", default="random_start")
    parser.add_argument("--backend", default="local")
    parser.add_argument(
        "--rounds", type=int, default=1, help="repeat the job counts in turn (this machine's speed drifts)"
    )
    args = parser.parse_args()
    print(f"cpus: {os.cpu_count()}, load average {os.getloadavg()[0]:.2f}")
    speedups = []
    for k in range(args.rounds):
        results = {}
        for jobs in args.jobs:
            # Different seeds for each run: nothing is cached, and the work per episode is alike.
            seed = 1000 * jobs + 100_000 * k
            r = results[jobs] = throughput(args.task, args.episodes, jobs, args.backend, first_seed=seed)
            print(
                f"jobs {jobs}: {args.episodes} episodes in {r['wall']:.1f} s "
                f"({r['wall'] / args.episodes:.2f} s an episode); steady {1 / r['rate']:.3f} s an episode after {r['startup']:.1f} s of "
                f"start-up; 1,000 episodes: {r['1000'] / 60:.1f} min"
            )
        if 1 in results and 2 in results:
            speedups.append(results[2]["rate"] / results[1]["rate"])
            print(f"speed-up of 2 jobs over 1, steady rates: {speedups[-1]:.2f}x (target >= 1.8x)")
    if len(speedups) > 1:
        print(f"median speed-up over {len(speedups)} rounds: {statistics.median(speedups):.2f}x")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
