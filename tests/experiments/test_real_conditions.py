"""The conditions report from known rows; the montecarlo command end to end; the condition tasks."""

import json
import math

import pytest

from xauv_mj import cli, tasks
from xauv_mj.experiments import real_conditions as rc
from xauv_mj.experiments.episode import Episode


def _rows(policy, n, fail_every=0, ave=0.01):
    return [
        dict(
            plant="mujoco",
            task="random_start",
            policy=policy,
            seed=k,
            status="ok",
            AVE=ave,
            MAX=2.0 if fail_every and k % fail_every == 0 else 2 * ave,
        )
        for k in range(n)
    ]


def test_report_gives_the_ratio_and_what_breaks_first():
    conditions = (
        rc.Condition("calm", "mujoco", "random_start"),
        rc.Condition("rough", "mujoco", "random_start"),
    )
    results = {
        "calm": _rows("proposed", 20) + _rows("pid", 20, ave=0.2),
        "rough": _rows("proposed", 20, fail_every=10) + _rows("pid", 20, fail_every=2, ave=0.3),
    }
    text = rc.report_markdown(results, conditions)
    assert "| calm | mujoco | pid | 20 | 0.0 % | 20.00 | 20.00 | 40.00 | 40.00 | 20.00 |" in text
    # proposed fails 2 of 20 (10 % > 5 %) under "rough": that is where it breaks first.
    assert "- proposed: rough (10 % of 20 episodes fail; seeds [0, 10])" in text
    assert "- pid: rough (50 % of 20 episodes fail" in text
    assert "- smc: nothing in the table fails" in text


def test_conditions_table_is_data_with_unique_folders():
    assert len({c.folder for c in rc.CONDITIONS}) == len(rc.CONDITIONS)
    for c in (*rc.CONDITIONS, *rc.SWEEP_CONDITIONS):  # every row builds: plant, task and options exist
        # 100 s, the report's duration: a random fault time is drawn in [30 s, 0.8 T]
        episodes = rc._plan(c, 2, 100.0, None)  # the Monte Carlo's plan builds one environment
        assert [(e.plant, e.task, e.policy, e.seed) for e in episodes] == [
            (c.plant, c.task, p, k) for p in c.policies for k in (0, 1)
        ]
        assert {**dict(episodes[0].options), "sensors": episodes[0].sensors} == {
            "sensors": None,
            **dict(c.options),
        }


def test_run_conditions_stores_the_rows_and_collect_reads_them_back(tmp_path, capsys):
    """``policies`` replaces a condition's own; the rows are stored per condition and a report of a
    partial run (collect) finds exactly those, none run."""
    cond = rc.Condition("noisy", "mujoco", "random_start", (("sensors", "realistic"),), policies=("pid",))
    other = rc.Condition("calm", "mujoco", "random_start")
    results = rc.run_conditions(tmp_path, n=2, duration=0.5, conditions=(cond,), policies=("proposed",))
    rows = results["noisy"]
    assert [(r["policy"], r["seed"], r["status"]) for r in rows] == [
        ("proposed", 0, "ok"),
        ("proposed", 1, "ok"),
    ]
    assert all(r["episode"]["sensors"] == "realistic" for r in rows)
    assert (tmp_path / cond.folder / "results.csv").stat().st_size > 0
    assert "noisy: 2 episodes" in capsys.readouterr().out
    found = rc.collect(tmp_path, n=3, duration=0.5, conditions=(cond, other), policies=("proposed",))
    assert list(found) == ["noisy"]  # the calm condition has no folder; seed 2 has no row
    assert json.dumps(found["noisy"], sort_keys=True) == json.dumps(rows, sort_keys=True)
    assert rc.collect(tmp_path, n=2, duration=0.5, conditions=(cond,)) == {}  # its own policy, pid: none


def test_a_stall_study_of_nothing_stored_is_a_table_of_nan(tmp_path):
    rows = rc.stall_study(tmp_path, run=False)
    assert [r["task"] for r in rows] == list(rc.STALL_TASKS)
    assert all(
        r["policy"] == "proposed" and math.isnan(r["linear_AVE"]) and math.isnan(r["stall_MAX"]) for r in rows
    )
    assert "| nominal | - | - | - | - |" in rc.stall_markdown(rows)


def test_montecarlo_command_writes_table_summary_and_figures(tmp_path, capsys):
    argv = [
        "montecarlo",
        "head_current",
        "--n",
        "1",
        "--duration",
        "50.5",
        "--policy",
        "proposed",
        "--jobs",
        "1",
        "--out",
        str(tmp_path),
    ]
    assert cli.main(argv) == 0
    for name in ("results.csv", "summary.json", "summary.md", "error_cdf.png", "error_vs_perturbation.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert "| mujoco | head_current | proposed | 1 | 0.0 % |" in capsys.readouterr().out
    assert cli.main(argv) == 0  # resumed: nothing left to run
    assert "1 episodes, 1 already in" in capsys.readouterr().out


def test_cross_current_is_a_6dof_task_only():
    assert ("mujoco-6dof", "cross_current") in tasks.ALL_TASKS
    assert ("mujoco", "cross_current") not in tasks.ALL_TASKS
    with pytest.raises(ValueError, match="cross_current"):
        tasks.load("mujoco", "cross_current")
    env = tasks.load("mujoco-6dof", "cross_current", task_kwargs={"time_limit": 1.0})
    assert env.physics.current().velocity == (0.0, 0.3, 0.0)
    with pytest.raises(ValueError, match="paper plant keeps"):
        tasks.load("paper", "nominal", task_kwargs={"fin_stall": True})


def test_net_buoyancy_of_a_row_is_the_drawn_plants():
    episode = Episode("random_start", "paper", "proposed", seed=3, duration=1.0)
    row = dict(task="random_start", plant="paper", seed=3, episode=episode.to_dict())
    assert rc.net_buoyancy(row) == pytest.approx(7.0)  # Table 1: B - W = 306 - 299 N
    row["episode"] = episode.replace(options={"uncertainty": 0.2}).to_dict()
    env = tasks.load(
        "paper", "random_start", task_kwargs={"uncertainty": 0.2, "random": 3, "time_limit": 1.0}
    )
    env.reset()
    assert rc.net_buoyancy(row) == pytest.approx(env.physics.params.B - env.physics.params.W, rel=1e-12)


def test_sweep_breaks_at_the_first_level_failing_more_than_the_threshold():
    from xauv_mj.experiments.conditions import Sweep

    levels = (1.0, 2.0, 3.0)
    sweep = Sweep(
        "noise", "x", levels, tuple(rc.Condition(f"n{k}", "mujoco", "random_start") for k in levels)
    )
    results = {
        "n1.0": _rows("proposed", 20) + _rows("pid", 20),
        "n2.0": _rows("proposed", 20, fail_every=20) + _rows("pid", 20, fail_every=10),  # 5 % and 10 %
        "n3.0": _rows("proposed", 20, fail_every=4) + _rows("pid", 20, fail_every=2),
    }
    # 5 % is not more than BREAK_FAILURE_RATE (5 %): proposed breaks at the third level, pid at the second.
    assert rc.breaking_level(sweep, results, "proposed") == (3.0, 0.25)
    assert rc.breaking_level(sweep, results, "pid") == (2.0, 0.10)
    assert rc.breaking_level(sweep, results, "smc") == (None, 0.0)
    text = rc.sweeps_markdown(results, (sweep,))
    assert "| 2 | 5 %, 1.0 cm | 10 %, 1.0 cm |" in text
    assert "- pid: breaks at 2 x (10 % fail)" in text


def test_sweep_levels_shared_with_the_conditions_run_once():
    from xauv_mj.experiments import conditions

    assert not set(conditions.SWEEP_CONDITIONS) & set(conditions.CONDITIONS)
    every = [c for s in conditions.SWEEPS for c in s.conditions]
    assert set(every) - set(conditions.SWEEP_CONDITIONS) == {
        c for c in conditions.CONDITIONS if c.name == "uncertainty 20 %"
    }
    names = [c.name for c in (*conditions.CONDITIONS, *conditions.SWEEP_CONDITIONS)]
    assert len(set(names)) == len(names)  # one result folder each


def test_fault_free_rows_with_real_sensors_report_their_false_alarms():
    cond = rc.Condition("noisy", "mujoco", "random_start", (("sensors", "realistic"),))
    rows = [
        dict(r, time_limit=100.0, false_alarms=[2] if r["seed"] == 3 else [], detection_delays={})
        for r in _rows("proposed", 36)
    ]
    text = rc.detection_markdown({"noisy": rows}, (cond,))
    assert (
        "- noisy, fault-free: 1 of 36 episodes with a false alarm (1.0 simulated hours, every controller)"
        in text
    )
    assert rc.detection_markdown({"calm": rows}, (rc.Condition("calm", "mujoco", "random_start"),)) == ""
