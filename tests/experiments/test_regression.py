"""Behaviour is pinned: the logs of four paper scenarios on three plants against stored numbers.

``reference_numbers.json`` holds, for nominal, case2, case5 and case8 on every plant, the
steady-state AVE, MAX and STDEV of each controller and, for the proposed controller, every logged
column at t = 10, 50, 100 and 150 s with the column's RMS over the run. They were recorded from
the code before the restructure of the package (commit 7f97afc), and re-recorded once, when the fin
allocators began returning the QP's exact minimiser where no bound binds instead of PIQP's
(interior-point tolerance 1e-8): the proposed controller's samples moved by up to 5e-7 relative,
SMC's statistics by up to 1.4 % (its sign function amplifies any difference), PID's by 2e-10. A
change that is meant to keep behaviour must keep these numbers; one that is not re-records them
with record_reference_numbers.py and says so in its commit.

Tolerances:
- proposed controller, every column: 1e-9 relative to the larger of the sample and the column's
  RMS (a column that crosses zero has no relative scale of its own). Reordered floating-point sums
  differ by an ulp; the closed loop contracts, so such differences stay far below 1e-9 over 150 s.
- The 6-DOF plant's ``error`` is pinned as the vertical-plane error it was recorded as
  (record_reference_numbers.pinned_log): the log's own counts the lateral deviation since.
- PID and SMC: their statistics within 0.1 %. SMC's sign function switches on differences of an
  ulp, so its samples may part while its statistics may not; that holds for reordered sums (an
  ulp), not for a change of the computed function: the allocation's 1e-8 moved them by 1.4 %.
"""

import json
import math

import pytest
from record_reference_numbers import PATH, PLANTS, SAMPLE_TIMES, TASKS, flat_columns, pinned_log

_REFERENCE = json.loads(PATH.read_text())


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("task", TASKS)
def test_proposed_controller_logs_are_unchanged(task, plant):
    ref = _REFERENCE[f"{task}/proposed/{plant}"]
    log = pinned_log(task, "proposed", plant)
    assert log.n_steps == ref["n_steps"]
    columns = flat_columns(log)
    missing = sorted(set(ref["samples"]) - set(columns))
    assert not missing, f"columns no longer logged: {missing}"
    t = columns["t"]
    rows = [int(round(ts / (t[1] - t[0]))) for ts in SAMPLE_TIMES]
    bad = []
    for name, expected in ref["samples"].items():
        scale = ref["rms"][name]
        for row, want in zip(rows, expected):
            got = float(columns[name][row])
            if not abs(got - want) <= 1e-9 * max(abs(want), scale) + 1e-300:
                bad.append(f"{name}[t={t[row]:g}]: {got!r} != {want!r}")
    assert not bad, "\n".join(bad[:20])


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("controller", ["pid", "smc"])
def test_baseline_statistics_are_unchanged(controller, task, plant):
    ref = _REFERENCE[f"{task}/{controller}/{plant}"]
    stats = pinned_log(task, controller, plant).statistics()
    for key in ("AVE", "MAX", "STDEV"):
        assert math.isclose(stats[key], ref[key], rel_tol=1e-3), (key, stats[key], ref[key])
