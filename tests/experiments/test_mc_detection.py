"""Monte Carlo rows and summaries carry the fin fault detector's delays and false alarms."""

import math
import types

import pytest

from xauv_mj.experiments import executor, mc_summary
from xauv_mj.experiments import montecarlo as mc
from xauv_mj.experiments import real_conditions as rc
from xauv_mj.experiments.measures import SUMMARY, detection_delays, false_alarms
from xauv_mj.vehicle.faults import Fault


def _policy(times):
    return types.SimpleNamespace(detector=types.SimpleNamespace(detection_times=times))


def test_delay_is_flag_time_minus_fault_time_and_other_fins_are_false_alarms():
    task = types.SimpleNamespace(faults=(Fault("jam", 40.0, 1), Fault("thrust_loss", 40.0, 1, 0.5)))
    policy = _policy({1: 41.5, 3: 12.0})
    # the thrust loss is not the fin detector's to find, so it has no delay
    assert detection_delays(task, policy) == {"fin 1 jam": pytest.approx(1.5)}
    assert false_alarms(task, policy) == [3]
    assert math.isnan(detection_delays(task, _policy({}))["fin 1 jam"])  # missed
    assert detection_delays(task, types.SimpleNamespace(detector=None)) == {}
    assert false_alarms(task, types.SimpleNamespace(detector=None)) == []
    # a wrapping policy's detector is found on its inner policy (registry.detector)
    wrapped = types.SimpleNamespace(inner=policy)
    assert detection_delays(task, wrapped) == {"fin 1 jam": pytest.approx(1.5)}


def test_a_runaway_episode_row_has_its_detection_delay():
    (episode,) = mc.plan(
        "fin_runaway", 1, policies=("proposed",), options={"fault_time": 10.0}, duration=13.0
    )
    (result,) = executor.execute([episode], measure=SUMMARY)
    row = result.value
    assert row["status"] == "ok" and row["false_alarms"] == []
    # the fin leaves the healthy-servo model within a few control steps; the detector then needs
    # 80 % abnormal samples of its 0.5 s window (control/fault_detection.py): well under 1.5 s
    assert 0.5 * 0.8 <= row["detection_delays"]["fin 1 runaway"] <= 1.5


def _row(seed, delay, alarms=()):
    return dict(
        plant="mujoco",
        task="fin_jam",
        policy="proposed",
        seed=seed,
        status="ok",
        AVE=0.01,
        MAX=0.02,
        detection_delays={"fin 1 jam": delay},
        false_alarms=list(alarms),
    )


def test_summary_counts_detected_missed_and_early_and_the_report_shows_them():
    # a missed fault has no finite delay: NaN in a row, or null (None) as strict JSON writes it
    rows = [_row(0, 1.0), _row(1, 2.0), _row(2, 3.0), _row(3, None, [2]), _row(4, -5.0)]
    (s,) = mc_summary.summarize(rows)
    d = s["detection_delays"]["fin 1 jam"]
    assert (d["detected"], d["missed"], d["early"]) == (3, 1, 1)
    assert d["median"] == pytest.approx(2.0)  # of the three late-enough delays 1, 2, 3 s
    assert s["false_alarm_episodes"] == 1
    cond = rc.Condition("jam", "mujoco", "fin_jam")
    text = rc.report_markdown({"jam": rows}, (cond,))
    assert "- jam, proposed: fin 1 jam: 3 detected, 1 missed, 1 early, median 2.00 s" in text
    assert "false alarm (a healthy fin flagged) 1 of 5" in text
    assert "Detection of fin 1 jam (proposed, mujoco): 3 detected" in mc_summary.summary_markdown([s])


def test_where_a_controller_breaks_its_errors_over_every_finished_episode_are_given():
    rows = [_row(k, 1.0) for k in range(4)]
    for k, r in enumerate(rows):
        r["MAX"] = 2.0 + k  # every episode lost the path (> 1.33 m)
    rows.append(dict(rows[0], seed=4, status="diverged", AVE=None, MAX=None))
    text = rc.failed_markdown({"jam": rows}, (rc.Condition("jam", "mujoco", "fin_jam"),))
    # 5 of 5 failed; the 4 finished ones: AVE 1 cm each, MAX 2, 3, 4, 5 m (median 3.5 m)
    assert "| jam | proposed | 100 % | 4 | 1.00 | 350.00 |" in text
    assert rc.failed_markdown({"jam": rows[:1]}, ()) == ""


def test_figures_of_a_condition_where_every_episode_fails_are_written(tmp_path):
    from xauv_mj.experiments.mc_figures import write_figures

    rows = [dict(_row(k, 1.0), MAX=3.0, largest_perturbation=0.0) for k in range(3)]
    paths = write_figures(tmp_path, rows)  # nothing to plot on the log axes: empty figures, no raise
    assert all(p.stat().st_size > 0 for p in paths.values())
