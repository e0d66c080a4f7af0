"""Mid-run actuator faults and the servo slew limit on the plants."""

import math

import numpy as np
import pytest

from xauv_mj import tasks
from xauv_mj.errors import check_fin_effectiveness
from xauv_mj.vehicle.faults import Fault
from xauv_mj.vehicle.hydrodynamics import body_loads, fin_wrench_matrix
from xauv_mj.vehicle.params import FinGeometry, LateralParams, VehicleParams

_DEG = math.pi / 180.0


def _run(plant, task, action, **kwargs):
    env = tasks.load(plant, task, task_kwargs=kwargs)
    ts = env.reset()
    fins, ctrl = [], []
    while not ts.last():
        ts = env.step(action)
        fins.append(np.asarray(env.physics.fin_angles(), dtype=float))
        ctrl.append(np.array(env.physics.data.ctrl) if plant != "paper" else None)
    return env, np.array(fins), ctrl


@pytest.mark.parametrize("plant", ["mujoco", "paper"])
def test_jam_holds_the_fin_where_it_was_at_the_fault_time(plant):
    # Command fin 1 to 20 deg from the start; it jams at 0.5 s (long after the servo got there),
    # then the command goes to -20 deg and the fin must not follow.
    env = tasks.load(plant, "fin_jam", task_kwargs={"time_limit": 1.2, "fault_time": 0.5})
    ts = env.reset()
    angle_at_fault = None
    while not ts.last():
        t = env.physics.time()
        if angle_at_fault is None and t >= 0.5 - 1e-9:
            angle_at_fault = float(env.physics.fin_angles()[0])
        cmd = 20 * _DEG if t < 0.5 - 1e-9 else -20 * _DEG
        ts = env.step(np.array([2.0, cmd, cmd, cmd, cmd]))
    final = env.physics.fin_angles()
    assert final[0] == pytest.approx(angle_at_fault, abs=1e-12)  # held exactly
    assert angle_at_fault == pytest.approx(20 * _DEG, abs=0.5 * _DEG)  # the servo had settled
    assert final[1] == pytest.approx(-20 * _DEG, abs=0.5 * _DEG)  # the others follow


def test_runaway_drives_the_fin_hard_over_at_the_servo_rate():
    env, fins, _ = _run(
        "mujoco", "fin_runaway", np.zeros(5), time_limit=1.5, fault_time=0.2, sensors="realistic"
    )
    # 30 deg/s (realistic servo) from 0 deg: +30 deg after 1 s
    t = (np.arange(len(fins)) + 1) * 0.02
    k = np.searchsorted(t, 0.7 - 1e-9)
    assert fins[k, 0] == pytest.approx(0.5 * 30 * _DEG, abs=1.5 * _DEG)  # 0.5 s into the ramp, servo lag
    assert fins[-1, 0] == pytest.approx(30 * _DEG, abs=0.2 * _DEG)
    assert np.all(np.abs(fins[:, 1:]) < 1e-3)


def test_thrust_loss_scales_the_thrust_the_plant_receives():
    _, _, ctrl = _run("mujoco", "thrust_loss", np.array([4.0, 0, 0, 0, 0]), time_limit=0.4, fault_time=0.2)
    assert ctrl[0][0] == pytest.approx(4.0)
    assert ctrl[-1][0] == pytest.approx(2.0)  # half the thrust after the fault


def test_servo_slew_limit_of_the_realistic_preset():
    _, fins, _ = _run(
        "mujoco", "nominal", np.array([0, 0.5, 0.5, 0.5, 0.5]), time_limit=1.2, sensors="realistic"
    )
    rate = np.abs(np.diff(fins[:, 0])) / 0.02
    assert rate.max() <= 30 * _DEG * 1.1  # the position servo's small overshoot of the ramp rate
    assert fins[-1, 0] == pytest.approx(0.5, abs=1e-3)  # 28.6 deg: 0.95 s of ramp and the servo lag


@pytest.mark.parametrize(
    "kwargs,message",
    [
        (dict(kind="melt", time=1.0), "unknown fault type 'melt'"),
        (dict(kind="jam", time=1.0, fin=5), "fin number must be an integer 1..4, got 5"),
        (dict(kind="jam", time=-1.0), "fault time -1.0 s is outside"),
        (dict(kind="runaway", time=1.0, value=0.5), "hard-over side"),
        (dict(kind="thrust_loss", time=1.0, value=1.5), "fraction in"),
    ],
)
def test_bad_faults_are_refused_by_name(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Fault(**kwargs)


def test_fault_time_outside_the_episode_is_refused():
    with pytest.raises(ValueError, match="fault time 200.0 s is outside the episode"):
        tasks.load("mujoco", "fin_jam", task_kwargs={"fault_time": 200.0})
    with pytest.raises(ValueError, match="fault_time must be a number"):
        tasks.load("mujoco", "fin_jam", task_kwargs={"fault_time": "soon"})
    with pytest.raises(ValueError, match="fin number must be an integer 1..4, got 0"):
        tasks.load("mujoco", "fin_jam", task_kwargs={"fin": 0})


def _drawn_fault_time(seed) -> float:
    env = tasks.load("mujoco", "fin_jam", task_kwargs={"fault_time": "random", "random": seed})
    env.reset()  # the fault of an episode is drawn when it starts
    return env.task.faults[0].time


def test_random_fault_time_comes_from_the_seed():
    times = [_drawn_fault_time(s) for s in (1, 1, 2)]
    assert times[0] == times[1] != times[2]
    assert all(30.0 <= t <= 120.0 for t in times)


def test_each_episode_draws_its_own_fault_time_from_the_task_random_state():
    env = tasks.load("mujoco", "fin_jam", task_kwargs={"fault_time": "random", "random": 1})
    env.reset()
    first = env.task.faults[0].time
    env.reset()  # the same random state, drawn on: another episode, another time
    assert env.task.faults[0].time != first
    env.task._random = np.random.RandomState(1)  # what Gymnasium's reset(seed=1) does (shimmy)
    env.reset()
    assert env.task.faults[0].time == first


def test_a_damaged_fin_gives_the_stated_fraction_of_its_lift():
    # Known answer: fin 1 alone at 0.2 rad, u = 1.5 m/s; at 50 % its wrench is half of eq. (4)'s
    # G u^2 delta_1 (the lift is linear in the factor: exact up to rounding, 1e-12).
    p, lat, fins = VehicleParams(), LateralParams(), FinGeometry()
    G = fin_wrench_matrix(p, fins)
    nu, up, delta = np.array([1.5, 0, 0, 0, 0, 0]), np.array([0.0, 0.0, -1.0]), np.array([0.2, 0, 0, 0])
    base = body_loads(p, lat, G, nu, up, np.zeros(4), 0.0)
    whole = body_loads(p, lat, G, nu, up, delta, 0.0) - base
    half = body_loads(p, lat, G, nu, up, delta, 0.0, effectiveness=np.array([0.5, 1, 1, 1])) - base
    np.testing.assert_allclose(whole, 1.5**2 * G[:, 0] * 0.2, atol=1e-12)
    np.testing.assert_allclose(half, 0.5 * whole, atol=1e-12)


@pytest.mark.parametrize("plant", ["mujoco", "paper"])
def test_fin_loss_strikes_at_its_time_and_the_fin_still_turns(plant):
    env = tasks.load(plant, "fin_loss", task_kwargs={"time_limit": 0.6, "fault_time": 0.3})
    ts = env.reset()
    seen = []
    while not ts.last():
        ts = env.step(np.array([2.0, 0.2, 0.2, 0.2, 0.2]))
        seen.append((env.physics.time(), env.physics.fin_effectiveness()))
    assert all(e == {} for t, e in seen if t < 0.3 - 1e-9)  # whole before the fault time
    assert seen[-1][1] == {1: 0.5}  # the task's 50 % from its fault time on
    assert env.physics.fin_angles()[0] == pytest.approx(0.2, abs=0.01)  # it turns as commanded
    env.reset()
    assert env.physics.fin_effectiveness() == {}  # a new episode starts with whole fins


def test_bad_fin_effectiveness_is_refused_by_name():
    with pytest.raises(ValueError, match="effectiveness of fin 2 must be a number in \\[0, 1\\], got 1.5"):
        check_fin_effectiveness({2: 1.5})
    with pytest.raises(ValueError, match="fin number must be an integer 1..4, got 7"):
        check_fin_effectiveness({7: 0.5})
    with pytest.raises(ValueError, match="a loss keeps a fraction in \\[0, 1\\) of the fin's lift"):
        Fault("loss", 1.0, value=1.0)
