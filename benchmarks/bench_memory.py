"""Benchmark of the peak memory of one long episode, ``xauv run nominal --duration D``, A/B.

Runs the command as a user does (``python -m xauv_mj.cli run nominal --plant P --duration D
--no-progress``) in a child process and reads the child's peak resident set size from the
kernel (``os.wait4``'s ``ru_maxrss``). The log holds about 0.5 kB a control step; beyond
EpisodeRecorder.SPILL_ROWS rows it goes to disk (xauv_mj/experiments/spill.py), so the peak must
not grow with D. With ``--base DIR`` another checkout runs the same commands. Asserts nothing:

    python benchmarks/bench_memory.py [--durations 150 2000 20000] [--base /tmp/base]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent


def peak(checkout: Path, plant: str, duration: float) -> tuple[float, float]:
    """(peak RSS in MB, wall time in s) of one run of the command from ``checkout``."""
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    with tempfile.TemporaryDirectory() as out:
        argv = [sys.executable, "-m", "xauv_mj.cli", "run", "nominal", "--plant", plant]
        argv += ["--duration", f"{duration:g}", "--no-progress", "--out", out]
        start = time.perf_counter()
        child = subprocess.Popen(argv, env=env, cwd=out, stdout=subprocess.DEVNULL)
        _, status, usage = os.wait4(child.pid, 0)
        wall = time.perf_counter() - start
        if os.waitstatus_to_exitcode(status) != 0:
            raise RuntimeError(f"{' '.join(argv)} exited {os.waitstatus_to_exitcode(status)}")
    return usage.ru_maxrss / 1024.0, wall  # Linux reports kB


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--durations", type=float, nargs="+", default=[150.0, 2000.0, 20000.0])
    parser.add_argument("--plant", default="mujoco")
    parser.add_argument("--base", type=Path, default=None, help="a checkout of the commit to compare with")
    args = parser.parse_args()
    checkouts = {"this": HERE, **({"base": args.base.resolve()} if args.base else {})}
    for duration in args.durations:
        for label, checkout in checkouts.items():
            mb, wall = peak(checkout, args.plant, duration)
            print(
                f"{args.plant} {duration:>8g} s  {label}: peak RSS {mb:7.1f} MB  ({wall:.0f} s)", flush=True
            )


if __name__ == "__main__":
    main()
