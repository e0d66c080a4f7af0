"""How well this machine runs two processes at once: the ceiling of the Monte Carlo's speed-up.

Runs, in turn for ``--rounds`` rounds, one process alone and two at once, each a fresh interpreter
running ``--episodes`` planar ``random_start`` episodes of 150 s (after one to warm up) with the
Monte Carlo's own function and no pool; then the same with a pure-arithmetic loop. Prints the
seconds a unit of work takes alone and, each, at once, and the throughput of two over one. The
Monte Carlo's pool cannot beat the first ratio (issue 11 asks 2 jobs >= 1.8x as fast as 1). Run:

    python benchmarks/bench_scaling.py [--episodes 6] [--rounds 3]

Prints the figures; asserts nothing (timings depend on the machine and its load).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys

EPISODES = """
import sys, time
from xauv_mj.experiments import montecarlo as mc
n, seed = int(sys.argv[1]), int(sys.argv[2])
plan = mc.plan("random_start", n + 1, first_seed=seed)
mc.run_one(plan[0])
start = time.perf_counter()
for episode in plan[1:]:
    mc.run_one(episode)
print((time.perf_counter() - start) / n)
"""

ARITHMETIC = """
import math, sys, time
n = 3_000_000 * int(sys.argv[1])
start = time.perf_counter()
s = 0.0
for i in range(n):
    s += math.sin(i * 1e-3)
print(time.perf_counter() - start)
"""


def _seconds(code: str, n: int, seeds: list[int]) -> list[float]:
    """Each process's seconds per unit of work, the processes started together."""
    procs = [
        subprocess.Popen([sys.executable, "-c", code, str(n), str(s)], stdout=subprocess.PIPE, text=True)
        for s in seeds
    ]
    return [float(p.communicate()[0]) for p in procs]


def scaling(name: str, code: str, n: int, rounds: int) -> float:
    """Print each round's times alone and two at once; return the median throughput ratio."""
    ratios = []
    for k in range(rounds):
        (alone,) = _seconds(code, n, [100 + k])
        pair = _seconds(code, n, [200 + k, 300 + k])
        ratios.append(2 * alone / statistics.mean(pair))
        print(
            f"{name}: alone {alone:.3f} s; two at once {pair[0]:.3f} and {pair[1]:.3f} s: {ratios[-1]:.2f}x"
        )
    return statistics.median(ratios)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    episodes = scaling("episodes (s each)", EPISODES, args.episodes, args.rounds)
    arithmetic = scaling("arithmetic (s)", ARITHMETIC, 10, args.rounds)
    print(
        f"median throughput of two processes over one: episodes {episodes:.2f}x, arithmetic {arithmetic:.2f}x"
    )


if __name__ == "__main__":
    main()
