"""Benchmark of one planar closed-loop episode, for A/B comparisons of two checkouts.

Runs one warm-up episode and then ``--episodes`` planar ``random_start`` episodes of 150 s with
the proposed controller (the Monte Carlo's own function, ``montecarlo.run_one``), and prints the
fastest and the median wall time and each episode's AVE (equal digits: the same results). To
compare with another commit, check it out beside this one and alternate the two, several times
each (this machine's speed drifts from minute to minute):

    git worktree add /tmp/base <commit>
    PYTHONPATH=/tmp/base python benchmarks/bench_episode.py; python benchmarks/bench_episode.py

Prints the figures; asserts nothing (timings depend on the machine and its load).
"""

from __future__ import annotations

import argparse
import statistics
import time

import xauv_mj
from xauv_mj.experiments import montecarlo as mc


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--first-seed", type=int, default=11)
    args = parser.parse_args()
    plan = mc.plan("random_start", args.episodes + 1, first_seed=args.first_seed)
    mc.run_one(plan[0])  # imports, compiled models and caches warm
    seconds, aves = [], []
    for episode in plan[1:]:
        start = time.perf_counter()
        row = mc.run_one(episode)
        seconds.append(time.perf_counter() - start)
        aves.append(row["AVE"])
    print(
        f"{xauv_mj.__file__}: fastest {min(seconds):.4f} s, median {statistics.median(seconds):.4f} s "
        f"an episode; AVE {', '.join(f'{a!r}' for a in aves)}"
    )


if __name__ == "__main__":
    main()
