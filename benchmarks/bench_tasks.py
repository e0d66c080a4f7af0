"""Benchmarks of the task suite: closed-loop real-time factor and offscreen rendering speed.

Targets (issue 4): a 150 s planar MuJoCo episode with the proposed controller and PIQP at >= 200x
real time on one core; rendering >= 15 frames/s at 640x480. Run:

    python benchmarks/bench_tasks.py [--quick]

Prints the figures; asserts nothing (timings depend on the machine and its load).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from xauv_mj import runner  # noqa: E402
from xauv_mj.policy import ControllerPolicy  # noqa: E402


class _Zero:
    """A policy that costs nothing: isolates plant + task + logging."""

    def __call__(self, ts):
        return np.zeros(5)


def closed_loop(plant: str, seconds: float, controller: str = "proposed", repeats: int = 1) -> dict:
    """Wall time of one episode: full loop, and the same loop with a free policy."""
    best_full, best_zero = float("inf"), float("inf")
    for _ in range(repeats):
        env = runner.make_environment("nominal", plant, time_limit=seconds)
        policy = ControllerPolicy.for_environment(env, controller)
        t0 = time.perf_counter()
        log = runner.run_episode(env, policy)
        best_full = min(best_full, time.perf_counter() - t0)
        t0 = time.perf_counter()
        runner.run_episode(env, _Zero())
        best_zero = min(best_zero, time.perf_counter() - t0)
    steps = log.n_steps - 1
    return {
        "plant": plant, "sim_s": seconds, "wall_s": best_full, "rtf": seconds / best_full,
        "us_per_step": 1e6 * best_full / steps, "plant_task_log_us": 1e6 * best_zero / steps,
        "controller_us": 1e6 * (best_full - best_zero) / steps, "AVE_cm": 100 * log.statistics()["AVE"],
    }


def rendering(width: int = 640, height: int = 480, frames: int = 60) -> dict:
    """Frames per second of the episode video's frames (scene, desired path, trail, overlay)."""
    from xauv_mj import render

    env = runner.make_environment("nominal", "mujoco", time_limit=10.0)
    env.reset()
    video = render.EpisodeVideo(env, render.VideoOptions(width=width, height=height), controller="proposed",
                                scenario="nominal", plant="mujoco")
    try:
        for _ in range(5):  # warm-up (shader compile, first upload)
            video.frame(0.0, 0.0)
        t0 = time.perf_counter()
        for k in range(frames):
            env.step(np.array([3.0, 0.1, -0.1, 0.1, -0.1]))
            video.frame(0.02 * k, 0.1)
        fps = frames / (time.perf_counter() - t0)
        t0 = time.perf_counter()
        for _ in range(frames):
            video.renderer.render()
        bare = frames / (time.perf_counter() - t0)
    finally:
        video.close()
    return {"size": f"{width}x{height}", "fps": fps, "bare_fps": bare, "backend": video.renderer.backend}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="30 s episodes instead of 150 s")
    args = ap.parse_args()
    seconds = 30.0 if args.quick else 150.0
    print(f"closed loop, nominal scenario, proposed controller + PIQP, {seconds:g} s episodes (best of 2)")
    print(f"{'plant':<12} {'wall s':>7} {'x real time':>11} {'us/step':>8} {'plant+task+log':>14} {'controller':>10}"
          f" {'AVE cm':>7}")
    for plant in ("mujoco", "mujoco-6dof", "paper"):
        r = closed_loop(plant, seconds, repeats=2)
        print(f"{r['plant']:<12} {r['wall_s']:7.3f} {r['rtf']:11.0f} {r['us_per_step']:8.0f} "
              f"{r['plant_task_log_us']:14.0f} {r['controller_us']:10.0f} {r['AVE_cm']:7.2f}")
    print("target: mujoco >= 200x real time")
    print()
    for w, h in ((640, 480), (1280, 720)):
        r = rendering(w, h)
        print(f"rendering {r['size']} ({r['backend']}): {r['fps']:.1f} frames/s with path, trail and overlay; "
              f"{r['bare_fps']:.1f} frames/s bare scene")
    print("target: >= 15 frames/s at 640x480")


if __name__ == "__main__":
    main()
