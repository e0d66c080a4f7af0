"""Benchmark: false alarms of the fin fault detector in long fault-free runs with realistic sensors.

Target (issue 10): zero false alarms in at least 10 simulated hours. Each episode is the nominal
sinusoid on the planar MuJoCo plant with the realistic sensor preset (noise, sample rates, 30 deg/s
servos) and a different seed; the detector runs as the policy wires it for such tasks.

    python benchmarks/bench_false_alarms.py [--hours H] [--episode-hours E] [--controller C]
"""

from __future__ import annotations

import argparse
import math
import time

from xauv_mj.control import registry
from xauv_mj.experiments.episode import Episode


def episode(controller: str, seed: int, hours: float) -> tuple[dict, float, float]:
    """(the detector's faults, simulated s, wall s) of one fault-free realistic episode."""
    env, policy = Episode("nominal", "mujoco", controller, seed, 3600.0 * hours, "realistic").build()
    t0 = time.perf_counter()
    ts = env.reset()
    while not ts.last():
        ts = env.step(policy(ts))
    return dict(registry.detector(policy).faults), env.physics.time(), time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=10.0, help="simulated hours in all (default 10)")
    ap.add_argument("--episode-hours", type=float, default=1.0, help="hours per episode (default 1)")
    ap.add_argument(
        "--controller",
        default="robust",
        help="a policy: robust (the noise-robust variant) | proposed | pid | smc | auto",
    )
    args = ap.parse_args()
    n = math.ceil(args.hours / args.episode_hours)
    alarms, simulated, wall = 0, 0.0, 0.0
    for seed in range(n):
        faults, sim, w = episode(args.controller, seed, args.episode_hours)
        alarms += len(faults)
        simulated += sim
        wall += w
        print(
            f"seed {seed}: {sim / 3600:.2f} h simulated in {w:.0f} s, alarms {faults or 'none'}", flush=True
        )
    print(
        f"{args.controller}: {alarms} false alarm(s) in {simulated / 3600:.2f} simulated hours ({wall:.0f} s wall)"
    )


if __name__ == "__main__":
    main()
