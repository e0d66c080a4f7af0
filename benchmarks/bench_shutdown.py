"""Benchmark of how fast ``xauv montecarlo`` stops on SIGTERM and what it keeps, A/B.

Starts ``python -m xauv_mj.cli montecarlo uncertain --n 60 --jobs 2 --out D`` (the command of
issue 23), sends SIGTERM once two episodes are stored, and times the exit; then counts the rows
kept (every finished one must be) against those stored at the signal. With ``--base DIR``
another checkout runs the same command in alternate rounds. Asserts nothing:

    python benchmarks/bench_shutdown.py [--rounds 3] [--base /tmp/base]
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent


def _rows(out: Path) -> int:
    folder = out / "episodes"
    return len(list(folder.glob("*.json"))) if folder.is_dir() else 0


def once(checkout: Path) -> tuple[float, int, int, int]:
    """(seconds from SIGTERM to exit, rows at the signal, rows after, exit code) of one run."""
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "mc"
        argv = [sys.executable, "-m", "xauv_mj.cli", "montecarlo", "uncertain", "--n", "60", "--jobs", "2"]
        child = subprocess.Popen(
            [*argv, "--out", str(out)], env=env, cwd=tmp, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        while _rows(out) < 2:
            time.sleep(0.02)
        at_signal = _rows(out)
        child.send_signal(signal.SIGTERM)
        start = time.perf_counter()
        code = child.wait()
        return time.perf_counter() - start, at_signal, _rows(out), code


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--base", type=Path, default=None, help="a checkout of the commit to compare with")
    args = parser.parse_args()
    checkouts = {"this": HERE, **({"base": args.base.resolve()} if args.base else {})}
    waits: dict[str, list[float]] = {label: [] for label in checkouts}
    for k in range(args.rounds):
        for label, checkout in checkouts.items() if k % 2 == 0 else reversed(checkouts.items()):
            wait, before, after, code = once(checkout)
            waits[label].append(wait)
            print(
                f"{label}: exit {code} {wait:.2f} s after SIGTERM; rows {before} at the signal, {after} kept",
                flush=True,
            )
    for label, values in waits.items():
        print(f"{label}: median {statistics.median(values):.2f} s from SIGTERM to exit ({len(values)} runs)")


if __name__ == "__main__":
    main()
