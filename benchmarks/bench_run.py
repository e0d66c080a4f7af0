"""Benchmark of the default command ``xauv run nominal`` on each plant, A/B against another checkout.

Times the whole command (``python -m xauv_mj.cli run nominal --plant P --no-progress``: imports,
the episode's build, the 150 s closed loop, the log written), as a user runs it, and reads the
episode's own wall time and AVE from what it prints. With ``--base DIR`` (a checkout of another
commit, e.g. ``git worktree add /tmp/base 610f465``) the two checkouts alternate round by round,
so that both see the same machine (its speed drifts from minute to minute), and the ratios of the
medians are printed. Asserts nothing (timings depend on the machine and its load):

    python benchmarks/bench_run.py --base /tmp/base [--rounds 5] [--plants mujoco mujoco-6dof]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent


def once(checkout: Path, plant: str) -> tuple[float, float, float]:
    """(the command's wall time s, the episode's wall time s and AVE cm it prints) of one run."""
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "xauv_mj.cli",
                "run",
                "nominal",
                "--plant",
                plant,
                "--no-progress",
                "--out",
                out,
            ],
            env=env,
            cwd=out,
            capture_output=True,
            text=True,
            check=True,
        )
        wall = time.perf_counter() - start
    head, _, row = done.stdout.splitlines()[:3]
    return wall, float(_column(head, row, "wall s")), float(_column(head, row, "AVE cm"))


def _column(head: str, row: str, name: str) -> str:
    """The cell of column ``name`` in a fixed-width table row (columns start where their header does)."""
    start = head.index(name)
    end = len(row)
    for other in head[start + len(name) :].split():
        end = head.index(other, start + len(name))
        break
    return row[start:end].strip()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", type=Path, default=None, help="a checkout of the commit to compare with")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--plants", nargs="+", default=["mujoco", "mujoco-6dof"])
    args = parser.parse_args()
    checkouts = {"this": HERE, **({"base": args.base.resolve()} if args.base else {})}
    print(f"cpus: {os.cpu_count()}, load average {os.getloadavg()[0]:.2f}")
    times: dict[tuple[str, str], list[tuple[float, float, float]]] = {}
    for k in range(args.rounds):
        for plant in args.plants:
            for label, checkout in checkouts.items() if k % 2 == 0 else reversed(checkouts.items()):
                times.setdefault((label, plant), []).append(once(checkout, plant))
    for plant in args.plants:
        medians = {}
        for label in checkouts:
            runs = times[(label, plant)]
            command, episode = (statistics.median(r[i] for r in runs) for i in (0, 1))
            medians[label] = (command, episode)
            aves = sorted({f"{r[2]:.2f}" for r in runs})
            print(
                f"{plant:12s} {label}: command {command:.2f} s, episode {episode:.2f} s (medians of {len(runs)}); AVE {', '.join(aves)} cm"
            )
        if "base" in medians:
            ratio = [medians["this"][i] / medians["base"][i] for i in (0, 1)]
            print(f"{plant:12s} this / base: command {ratio[0]:.3f}, episode {ratio[1]:.3f}")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
