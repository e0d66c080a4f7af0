"""Benchmarks of the comparison video: frame rate with three plants, and the size of a 150 s episode's MP4.

Targets (issue 13): >= 15 frames/s at 640x480 with three plants; the video of a 150 s episode at
30 fps under 10 MB. Run:

    python benchmarks/bench_render.py [--quick]

``--quick`` skips the real-time (speed-up 1, 4501 frames) video. Prints the figures; asserts nothing
(timings depend on the machine and its load).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from xauv_mj.experiments import ghosts, render
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.simulate import simulate

PLANTS = ("mujoco", "mujoco-6dof", "paper")
TASK = "case5"  # the plants part by metres: the follow camera zooms out, the trails separate
# The scene's cues of motion and depth (models/scene.xml), hidden to measure what they cost.
_DEPTH_CUES = ("seabed", "depth_board")
_HIDDEN_GROUP = 5  # a geom group MuJoCo's default options do not draw


def episode_logs(seconds: float = 150.0) -> dict:
    """The logs of TASK on the three plants with the proposed controller."""
    return {p: simulate(Episode(TASK, p, "proposed", duration=seconds)).log for p in PLANTS}


def _median_fps(video: ghosts.ComparisonVideo, frames: np.ndarray, **kwargs) -> float:
    times = []
    for i in frames:
        t0 = time.perf_counter()
        video.render_frame(int(i), **kwargs)
        times.append(time.perf_counter() - t0)
    return 1.0 / float(np.median(times))


def frame_rate(logs: dict, camera: str, width: int = 640, height: int = 480, n: int = 60) -> dict:
    """Median frames/s over ``n`` frames spread through the episode: full frames, bare scene, no depth cues."""
    options = render.VideoOptions(width=width, height=height, camera=camera)
    with ghosts.ComparisonVideo(logs, options, title=f"{TASK}, proposed") as video:
        frames = np.linspace(0, video.frame_count - 1, n).astype(int)
        for i in frames[:5]:  # warm-up: the first upload of meshes and textures
            video.render_frame(int(i))
        full = _median_fps(video, frames)
        bare = _median_fps(video, frames, ghosts=False, decor=False)
        model = video.model
        ids = [model.geom(name).id for name in _DEPTH_CUES]
        ids += [i for i in range(model.ngeom) if (model.geom(i).name or "").startswith("staff")]
        saved = model.geom_group[ids].copy()
        model.geom_group[ids] = _HIDDEN_GROUP
        try:
            no_cues = _median_fps(video, frames)
        finally:
            model.geom_group[ids] = saved
    return {"camera": camera, "size": f"{width}x{height}", "fps": full, "bare": bare, "no_cues": no_cues}


def video_size(logs: dict, speedup: float, fps: float = 30.0) -> dict:
    """Size and render time of the comparison MP4 of the whole episode at ``fps`` and ``speedup``."""
    options = render.VideoOptions(fps=fps, speedup=speedup)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mp4"
        t0 = time.perf_counter()
        ghosts.render_comparison(logs, path, options)
        wall = time.perf_counter() - t0
        size = path.stat().st_size
    frames = options.frame_count(min(float(log["t"][-1]) for log in logs.values()))
    return {"speedup": speedup, "frames": frames, "MB": size / 1e6, "wall_s": wall, "fps": frames / wall}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the real-time (4501-frame) video")
    args = ap.parse_args()
    logs = episode_logs()
    print(f"comparison video of {TASK} on {', '.join(PLANTS)} (150 s, proposed controller)")
    for camera in ghosts.CAMERAS:
        r = frame_rate(logs, camera)
        print(
            f"frame rate {r['size']}, {r['camera']} camera: {r['fps']:.1f} frames/s median (three plants, trails,"
            f" text, inset); bare scene {r['bare']:.1f}; without the depth cues {r['no_cues']:.1f}"
        )
    from bench_tasks import rendering  # the single-plant episode video, in the same session

    r = rendering(640, 480)
    print(f"for scale, the single-plant episode video (bench_tasks.py) now: {r['fps']:.1f} frames/s")
    print("target: >= 15 frames/s at 640x480")
    for speedup in (7.5,) if args.quick else (7.5, 1.0):
        r = video_size(logs, speedup)
        print(
            f"150 s at 30 fps, speed-up {r['speedup']:g}: {r['frames']} frames, {r['MB']:.2f} MB, "
            f"rendered and encoded in {r['wall_s']:.1f} s ({r['fps']:.1f} frames/s)"
        )
    print("target: < 10 MB")


if __name__ == "__main__":
    main()
