"""Closed-loop runs of the mid-run fault tasks on the planar MuJoCo plant (paper's controller).

The sensors are ideal here, so what is tested is the detection and reconfiguration alone; the
realistic preset's numbers are in docs/sensors.md (its servos break the paper's laws).
"""

import math

import numpy as np
import pytest

from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.simulate import simulate

_DEG = math.pi / 180.0


def _run(task, time_limit, **task_kwargs):
    sensors = task_kwargs.pop("sensors", None)
    return simulate(Episode(task, "mujoco", "proposed", 0, time_limit, sensors, task_kwargs)).log


@pytest.fixture(scope="module")
def jam():
    return _run("fin_jam", 150.0)


def test_fin_jam_is_detected_isolated_and_reconfigured(jam):
    t = jam["t"]
    fin = jam["fault_fin"]
    assert np.all(fin[t < 60.0] == 0.0)  # no alarm before the fault
    assert fin[-1] == 1.0  # fin 1, the jammed one
    detected = jam["fault_detected_at"][-1]
    # A jammed fin is invisible while the command stays near its angle: the delay is the time the
    # command needs to move 1.5 deg away (measured 13.9 s on this run), plus the 0.5 s window.
    assert 60.0 < detected < 80.0
    true_angle = jam["fins"][-1, 0]
    assert jam["fault_angle"][-1] == pytest.approx(true_angle, abs=0.05 * _DEG)  # ideal encoder
    steady = t >= 100.0
    assert jam["error"][steady].mean() <= 0.02  # the 2 cm; measured 6 mm
    # reconfigured: after the detection the command of fin 1 is its stuck angle
    after = t > detected + 1.0
    assert np.allclose(jam["fins_cmd"][after, 0], jam["fault_angle"][-1], atol=1e-9)


def test_fin_runaway_is_detected_within_a_second():
    log = _run("fin_runaway", 100.0, fault_time=30.0)
    assert log["fault_fin"][-1] == 1.0
    assert 30.0 < log["fault_detected_at"][-1] < 31.0  # the fin leaves its command at once
    assert log["fault_angle"][-1] == pytest.approx(30 * _DEG, abs=0.1 * _DEG)
    assert log["error"][log["t"] >= 70.0].mean() <= 0.02


def test_dvl_failure_switches_to_the_eso_without_a_jump():
    # the default failure time, 60 s: the start transient is over (at 40 s the fins still move
    # 1.2 deg per step with or without a DVL)
    log = _run("dvl_failure", 100.0, sensors="ideal")
    t = log["t"]
    k = int(np.searchsorted(t, 60.0 - 1e-9))  # first step without the DVL
    d_thrust = np.abs(np.diff(log["thrust"]))
    d_fins = np.abs(np.diff(log["fins_cmd"], axis=0)).max(axis=1)
    # The ESOs run all along (the DVL only corrects them), so the step at the switch is of the
    # size of an ordinary step: far below what the servo moves in one step (0.6 deg at 30 deg/s)
    # and the thrust range (6.48 N). Measured on this run: 0.0002 N and 0.16 deg.
    assert d_thrust[k - 1 : k + 1].max() < 0.01
    assert d_fins[k - 1 : k + 1].max() < 0.5 * _DEG
    assert log["error"][t >= 80.0].mean() <= 0.02  # tracking holds on the ESO alone


def test_a_random_fault_time_is_drawn_from_the_seed_inside_the_episode():
    from xauv_mj import tasks

    def fault_time(seed):
        env = tasks.load("mujoco", "fin_jam", task_kwargs={"fault_time": "random", "random": seed})
        env.reset()  # drawn when the episode starts
        return env.task.faults[0].time

    # The draw window is [30 s, 0.8 x 150 s]; the same seed draws the same time.
    assert 30.0 <= fault_time(3) <= 120.0
    assert fault_time(3) == fault_time(3)
    assert fault_time(3) != fault_time(4)
    # Too short an episode for the window: a ValueError naming the time limit, not a late failure.
    with pytest.raises(ValueError, match="time_limit=20.0"):
        tasks.load("mujoco", "fin_jam", task_kwargs={"fault_time": "random", "time_limit": 20.0})
