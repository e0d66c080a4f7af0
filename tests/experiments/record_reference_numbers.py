"""Re-record ``reference_numbers.json``, the pins of test_regression.py, from the code as it is.

Only for a change meant to alter behaviour, named in the commit that re-records: run
``python tests/experiments/record_reference_numbers.py [--write]``. Without ``--write`` it prints,
per pinned run, the largest change against the stored numbers (relative as the tests measure it)
and writes nothing.
"""

from __future__ import annotations

import argparse
import json
import pathlib

import numpy as np

from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.logs import EpisodeLog
from xauv_mj.experiments.simulate import simulate

HERE = pathlib.Path(__file__).parent
PATH = HERE / "reference_numbers.json"
TASKS = ("nominal", "case2", "case5", "case8")
PLANTS = ("mujoco", "mujoco-6dof", "paper")
CONTROLLERS = ("pid", "proposed", "smc")
SAMPLE_TIMES = (10.0, 50.0, 100.0, 150.0)  # s, the times of the stored samples


def pinned_log(task: str, controller: str, plant: str) -> EpisodeLog:
    """The log of a pinned run, its ``error`` the vertical-plane error sqrt(e_x^2 + e_z^2) the pins
    were recorded with (the 6-DOF log's ``error`` has counted the lateral deviation since; the two
    agree on the vertical-plane plants, where it is 0)."""
    log = simulate(Episode(task, plant, controller)).log
    data = dict(log)
    data["error"] = np.sqrt(log["e_x"] ** 2 + log["e_z"] ** 2)
    return EpisodeLog(data, log.meta)


def flat_columns(log) -> dict[str, np.ndarray]:
    """The log's columns, a 2-D one split into NAME_0, NAME_1, ... (the pins' names)."""
    out = {}
    for name, values in log.items():
        if getattr(values, "ndim", 1) == 2:
            out.update({f"{name}_{j}": values[:, j] for j in range(values.shape[1])})
        else:
            out[name] = values
    return out


def record(task: str, controller: str, plant: str) -> dict:
    """The pinned numbers of one run: its statistics and, for the proposed controller, the samples."""
    log = pinned_log(task, controller, plant)
    stats = log.statistics()
    entry = {key: float(stats[key]) for key in ("AVE", "MAX", "STDEV")}
    if controller != "proposed":
        return entry
    columns = flat_columns(log)
    t = columns["t"]
    rows = [int(round(ts / (t[1] - t[0]))) for ts in SAMPLE_TIMES]
    entry["n_steps"] = int(log.n_steps)
    entry["rms"] = {k: float(f"{np.sqrt(np.mean(np.square(v))):.6g}") for k, v in columns.items()}
    entry["samples"] = {k: [float(v[r]) for r in rows] for k, v in columns.items()}
    return entry


def change(new: dict, old: dict) -> float:
    """The largest change of ``new`` against ``old``: statistics relative, samples against the
    larger of the sample and the column's RMS (test_regression.py's measure)."""
    worst = max(abs(new[k] - old[k]) / abs(old[k]) for k in ("AVE", "MAX", "STDEV"))
    for name, values in old.get("samples", {}).items():
        scale = old["rms"][name]
        for got, want in zip(new["samples"][name], values):
            worst = max(worst, abs(got - want) / max(abs(want), scale, 1e-300))
    return worst


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="write the new numbers to the file")
    args = parser.parse_args()
    old = json.loads(PATH.read_text())
    new = {}
    for task in TASKS:
        for controller in CONTROLLERS:
            for plant in PLANTS:
                key = f"{task}/{controller}/{plant}"
                new[key] = record(task, controller, plant)
                print(f"{key:32s} largest change {change(new[key], old[key]):.2e}", flush=True)
    if args.write:
        PATH.write_text(json.dumps(new, indent=0, sort_keys=True) + "\n")
        print(f"wrote {PATH}")


if __name__ == "__main__":
    main()
