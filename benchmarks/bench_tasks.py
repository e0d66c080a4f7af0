"""Benchmarks of the task suite: closed-loop real-time factor and offscreen rendering speed.

Targets (issue 4): a 150 s planar MuJoCo episode with the proposed controller and PIQP at >= 200x
real time on one core; rendering >= 15 frames/s at 640x480. Run:

    python benchmarks/bench_tasks.py [--quick]

Prints the figures; asserts nothing (timings depend on the machine and its load).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import math
import time

import numpy as np

from xauv_mj import tasks
from xauv_mj.experiments import render
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.simulate import run_episode


class _Zero:
    """A policy that costs nothing: isolates plant + task + logging."""

    def __call__(self, ts):
        return np.zeros(5)


def closed_loop(plant: str, seconds: float, controller: str = "proposed", repeats: int = 2) -> dict:
    """Wall time of one episode, and how it splits: physics, task + dm_control, the log, controller."""
    best = dict(full=math.inf, zero=math.inf, env=math.inf, physics=math.inf)
    for _ in range(repeats):
        # headless, as every episode that is not filmed is built (the scene's visual geoms left out)
        env, policy = Episode("nominal", plant, controller, duration=seconds).build()
        t0 = time.perf_counter()
        log = run_episode(env, policy)
        best["full"] = min(best["full"], time.perf_counter() - t0)
        t0 = time.perf_counter()
        run_episode(env, _Zero())
        best["zero"] = min(best["zero"], time.perf_counter() - t0)
        ts = env.reset()
        a = np.zeros(5)
        t0 = time.perf_counter()
        while not ts.last():
            ts = env.step(a)
        best["env"] = min(best["env"], time.perf_counter() - t0)
        env.reset()
        n_sub = round(env.control_timestep() / env.physics.timestep())
        steps = log.n_steps - 1
        t0 = time.perf_counter()
        for _ in range(steps):
            env.physics.step(n_sub)
        best["physics"] = min(best["physics"], time.perf_counter() - t0)
    steps = log.n_steps - 1
    us = {k: 1e6 * v / steps for k, v in best.items()}
    return {
        "plant": plant,
        "sim_s": seconds,
        "wall_s": best["full"],
        "rtf": seconds / best["full"],
        "us_per_step": us["full"],
        "physics_us": us["physics"],
        "task_us": us["env"] - us["physics"],
        "log_us": us["zero"] - us["env"],
        "controller_us": us["full"] - us["zero"],
        "AVE_cm": 100 * log.statistics()["AVE"],
    }


def _fps(fn, n: int) -> tuple[float, float]:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1.0 / float(np.median(times)), 1.0 / float(np.min(times))


def rendering(width: int = 640, height: int = 480, frames: int = 40) -> dict:
    """Frames per second of the episode video's frames (scene, desired path, trail, fin close-up, overlay)."""
    env = Episode("nominal", "mujoco", duration=10.0).environment(scenery=True)
    env.reset()
    video = render.EpisodeVideo(
        env,
        render.VideoOptions(width=width, height=height),
        controller="proposed",
        scenario="nominal",
        plant="mujoco",
    )
    action = np.array([3.0, 0.1, -0.1, 0.1, -0.1])
    try:
        for _ in range(5):  # warm-up (first upload of meshes and textures)
            video.frame(0.0, 0.0)

        def one():
            env.step(action)
            video.frame(float(env.physics.time()), 0.1)

        fps, best = _fps(one, frames)
        bare, bare_best = _fps(video.renderer.render, frames)
    finally:
        video.close()
    return {
        "size": f"{width}x{height}",
        "fps": fps,
        "best": best,
        "bare_fps": bare,
        "bare_best": bare_best,
        "backend": video.renderer.backend,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="30 s episodes instead of 150 s")
    args = ap.parse_args()
    seconds = 30.0 if args.quick else 150.0
    print(f"closed loop, nominal scenario, proposed controller + PIQP, {seconds:g} s episodes (best of 2)")
    print(
        f"{'plant':<12} {'wall s':>7} {'x real time':>11} {'us/step':>8} {'physics':>8} {'task+env':>8}"
        f" {'log':>5} {'controller':>10} {'AVE cm':>7}"
    )
    for plant in tasks.PLANTS:
        r = closed_loop(plant, seconds)
        print(
            f"{r['plant']:<12} {r['wall_s']:7.3f} {r['rtf']:11.0f} {r['us_per_step']:8.0f} {r['physics_us']:8.0f} "
            f"{r['task_us']:8.0f} {r['log_us']:5.0f} {r['controller_us']:10.0f} {r['AVE_cm']:7.2f}"
        )
    print(f"(us per {tasks.CONTROL_TIMESTEP:g} s control step; target: mujoco >= 200x real time)")
    print()
    for w, h in ((640, 480), (1280, 720)):
        r = rendering(w, h)
        print(
            f"rendering {r['size']} ({r['backend']}): {r['fps']:.1f} frames/s median ({r['best']:.1f} best) with "
            f"path, trail, fin close-up and overlay; bare scene {r['bare_fps']:.1f} ({r['bare_best']:.1f} best)"
        )
    print("target: >= 15 frames/s at 640x480")


if __name__ == "__main__":
    main()
