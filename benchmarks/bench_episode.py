"""Benchmark of one planar closed-loop episode, for A/B comparisons of two checkouts.

Runs one warm-up episode and then ``--episodes`` planar ``random_start`` episodes of 150 s with
the proposed controller (the Monte Carlo's own path: the episode, its tracking loop and its
summary row), and prints the fastest and the median wall time and each episode's AVE (equal
digits: the same results). To compare with a commit of another API, use benchmarks/bench_run.py,
which times the ``xauv run`` command of each checkout.

Prints the figures; asserts nothing (timings depend on the machine and its load).
"""

from __future__ import annotations

import argparse
import statistics
import time

import xauv_mj
from xauv_mj.experiments import montecarlo as mc
from xauv_mj.experiments.measures import summary
from xauv_mj.experiments.simulate import simulate


def _row(episode) -> dict:
    return summary(simulate(episode, record="tracking", errors="record"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--first-seed", type=int, default=11)
    args = parser.parse_args()
    plan = mc.plan("random_start", args.episodes + 1, policies=("proposed",), first_seed=args.first_seed)
    _row(plan[0])  # imports, compiled models and caches warm
    seconds, aves = [], []
    for episode in plan[1:]:
        start = time.perf_counter()
        row = _row(episode)
        seconds.append(time.perf_counter() - start)
        aves.append(row["AVE"])
    print(
        f"{xauv_mj.__file__}: fastest {min(seconds):.4f} s, median {statistics.median(seconds):.4f} s "
        f"an episode; AVE {', '.join(f'{a!r}' for a in aves)}"
    )


if __name__ == "__main__":
    main()
