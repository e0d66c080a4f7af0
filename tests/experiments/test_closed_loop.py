"""Closed loop on the paper's 3-DOF plant: Section 4.2 (nominal), 4.3 (cases 1-3), 4.4 (cases 4-8).

Every run is an Episode on the task suite's 'paper' plant (two RK4 steps per control step), flown by
the controller it names (the policies of the paper's laws, xauv_mj/control/registry.py).
Position error = Euclidean distance from (x, z) to (x_d(t), z_d(t)); steady state is t >= 50 s.
Each 150 s run is 7500 control steps; runs are shared through module-scoped fixtures.
"""

import dataclasses
import math

import numpy as np
import pytest

from xauv_mj.control.paper.controllers import CONTROLLERS
from xauv_mj.control.paper.trajectory import DepthChange
from xauv_mj.control.registry import make_policy
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.simulate import run_episode, simulate
from xauv_mj.tasks import paper
from xauv_mj.tasks.base import CONTROL_TIMESTEP
from xauv_mj.tasks.common import make_environment
from xauv_mj.tasks.scenarios import STEADY_STATE_START, scenario
from xauv_mj.vehicle.disturbances import disturbance_case

DEG = math.pi / 180.0
CM = 0.01
THRUST_MAX = 6.48  # N, Remark 1
FIN_MAX = 30 * DEG  # rad, Remark 1

STUCK_TASKS = ("case4", "case5", "case6", "case7", "case8", "case8_xi1")


def _run(task="nominal", controller="proposed", options=None):
    """The log of ``task`` on the paper plant flown by ``controller`` with ControlOptions fields ``options``."""
    return simulate(Episode(task, "paper", controller, policy_options=options or {})).log


@pytest.fixture(scope="module")
def nominal():
    return {name: _run(controller=name) for name in CONTROLLERS}


@pytest.fixture(scope="module")
def stats(nominal):
    return {name: log.statistics() for name, log in nominal.items()}


def test_proposed_tracks_within_a_centimetre(stats):
    s = stats["proposed"]
    # measured: AVE 0.70 cm, MAX 1.91 cm (the max is the tail of the transient at t = 50 s)
    assert s["AVE"] <= 1.0 * CM
    assert s["MAX"] <= 3.0 * CM
    assert s["STDEV"] < s["AVE"]


def test_actuator_limits_hold_throughout(nominal):
    for name, log in nominal.items():
        assert np.all(np.abs(log["thrust"]) <= THRUST_MAX), name
        assert np.all(np.abs(log["fins_cmd"]) <= FIN_MAX), name
        assert np.all(np.isfinite(log["fins_cmd"])), name
    # the transient really saturates the thrust (so the limit is exercised, not idle)
    assert np.sum(np.abs(nominal["proposed"]["thrust_unsat"]) > THRUST_MAX) > 100


def test_velocity_estimates_after_50_s(nominal):
    for name, log in nominal.items():
        late = log["t"] >= STEADY_STATE_START
        eu = np.abs(log["u_hat"] - log["u"])[late].max()
        ew = np.abs(log["w_hat"] - log["w"])[late].max()
        # requirement: 1 cm/s; proposed measures 0.4 / 0.6 mm/s
        assert eu < 0.01 and ew < 0.01, (name, eu, ew)


def test_pid_is_worse_than_proposed_and_smc_is_reported(stats):
    p, pid, smc = stats["proposed"], stats["pid"], stats["smc"]
    assert pid["AVE"] > p["AVE"]
    # PID's surge loop has no feed-forward: drag 1.62 N / kp 25 = 6.5 cm/s slip, x_e ~ 13 cm
    assert pid["AVE"] > 10 * CM
    # SMC tracks too (measured AVE 0.84 cm, MAX 1.03 cm); its order against the proposed one is
    # reported, not asserted (docs/errata_control.md)
    assert smc["AVE"] < 2 * CM


def test_allocator_never_fell_back(nominal):
    for name, log in nominal.items():
        assert np.all(log["alloc_status"] == 0.0), name


@pytest.fixture(scope="module")
def disturbed():
    return {case: _run(f"case{case}") for case in (1, 2, 3)}


@pytest.mark.parametrize("case", [1, 2, 3])
def test_disturbance_cases_track(disturbed, case):
    s = disturbed[case].statistics()
    assert s["AVE"] <= 2 * CM, (case, s)  # measured 0.56, 0.74, 0.79 cm


def test_disturbance_observers_in_closed_loop(disturbed):
    """Case 1 (Figs. 13-15): d_hat follows d_u, d_w, d_q (amplitude 0.02) after 50 s.

    Measured max errors 0.5e-3, 1.2e-3, 1.9e-3. The lag of (43), A omega / k, is 0.4e-3 (d_u, d_w)
    and 0.8e-3 (d_q); the rest is what the ESO errors put into f(u_hat, w_hat, q), which the DOB
    sees as disturbance too (for d_q up to 1.5e-3).
    """
    log = disturbed[1]
    late = log["t"] >= STEADY_STATE_START
    d = np.array(
        [disturbance_case(1)(t, u, w, q) for t, u, w, q in zip(log["t"], log["u"], log["w"], log["q"])]
    )
    for i, key in enumerate(("d_u", "d_w", "d_q")):
        np.testing.assert_allclose(log[key], d[:, i], atol=1e-15)  # the log has the applied d
        err = np.abs(log[key + "_hat"] - d[:, i])[late].max()
        assert err < 2.5e-3, (key, err)


@pytest.fixture(scope="module")
def stuck_runs():
    return {task: _run(task) for task in STUCK_TASKS}


@pytest.mark.parametrize("task", STUCK_TASKS)
def test_stuck_fin_cases_track(stuck_runs, task):
    log = stuck_runs[task]
    s = log.statistics()
    assert s["AVE"] <= 2 * CM, (task, s)  # measured 0.65-0.72 cm
    for fin, angle in scenario(task).stuck_fins:
        assert np.all(log["fins"][:, fin - 1] == angle)  # the plant's fault
        assert np.all(log["fins_cmd"][:, fin - 1] == angle)  # the allocator commands it exactly too
    assert np.all(np.abs(log["fins_cmd"]) <= FIN_MAX)


def test_printed_f_is_the_one_that_tracks():
    """Erratum 5: with Section 4.1's gains the corrected cross term makes the loop oscillate."""
    s = _run(options={"f_los": "corrected"}).statistics()
    assert s["AVE"] > 1.0  # measured AVE 4.2 m: it never settles (pitch and thrust saturate)


def test_conditional_surge_integral_removes_the_windup_offset(stats):
    """The steady 6 mm along-track offset is surge-surface windup from the start-up saturation."""
    s = _run(options={"surge_integral": "conditional"}).statistics()
    assert s["AVE"] < 0.5 * stats["proposed"]["AVE"]  # measured 0.26 cm against 0.70 cm


def _episode(sc, *, control_timestep=CONTROL_TIMESTEP, trajectory=None):
    env = make_environment(
        sc,
        paper.make_physics,
        free=False,
        trajectory=trajectory,
        environment_kwargs={"control_timestep": control_timestep},
    )
    return run_episode(env, make_policy("proposed", env))


def test_result_does_not_depend_on_the_control_step(stats):
    """Erratum 11: halving the control step changes the steady-state mean by < 0.05 cm."""
    log = _episode(scenario("nominal"), control_timestep=CONTROL_TIMESTEP / 2)
    assert abs(log.statistics()["AVE"] - stats["proposed"]["AVE"]) < 0.05 * CM


def test_library_works_on_another_trajectory():
    sc = dataclasses.replace(
        scenario("nominal"), initial_state=(0.0, 10.0, 0.0, 1.0, 0.0, 0.0), time_limit=100.0
    )
    log = _episode(sc, trajectory=DepthChange(z0=10.0, z1=15.0, t0=20.0, duration=40.0))
    assert log["error"].max() < 0.15  # measured 0.10 m during the 5 m depth change
    assert log.statistics(t_start=80.0)["AVE"] < 0.5 * CM


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(options={"params": "REMUS"}), "params must be a VehicleParams, got 'REMUS'"),
        (dict(policy_options={"f_los": "bogus"}), "ControlOptions.f_los must be one of"),
        (
            dict(policy_options={"control_options": {"f_los": "corrected"}}),
            r"policy 'proposed' takes no option\(s\) \['control_options'\]",
        ),
    ],
)
def test_bad_plant_and_controller_readings_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        simulate(Episode("nominal", "paper", "proposed", duration=1.0, **kwargs))
