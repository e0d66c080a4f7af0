"""The controller policy: reads only the observation, learns faults from the scenario, matches the closed loop."""

import math

import numpy as np
import pytest
from observation_spy import Recording, Step

from xauv_mj import tasks
from xauv_mj.control.policy import ControllerPolicy
from xauv_mj.experiments.runner import run_episode

_DEG = math.pi / 180.0
_ALLOWED = {"time", "position", "pitch", "pitch_rate", "fin_angles"}


def _env(task="nominal", plant="paper", **kw):
    kw.setdefault("time_limit", 1.0)
    return tasks.load(plant, task, task_kwargs=kw)


@pytest.mark.parametrize("controller", ["proposed", "pid", "smc"])
def test_policy_reads_only_the_measurable_entries(controller):
    # Even with the diagnostic velocities in the observation, the controller never reads them.
    env = _env(observe_velocities=True)
    policy = ControllerPolicy.for_environment(env, controller)
    ts = env.reset()
    for _ in range(5):
        rec = Recording(ts.observation)
        action = policy(Step(ts, rec))
        assert rec.read <= _ALLOWED, rec.read - _ALLOWED
        assert action.shape == (5,) and np.all(np.isfinite(action))
        ts = env.step(action)


@pytest.mark.parametrize(
    "task,stuck,xi", [("case5", {1: 10 * _DEG}, 0.5), ("case8_xi1", {1: 0.0, 2: 0.0}, 1.0)]
)
def test_policy_learns_stuck_fins_and_xi_from_the_scenario(task, stuck, xi):
    env = _env(task)
    policy = ControllerPolicy.for_environment(env)
    assert policy.controller.allocator.stuck_fins == pytest.approx(stuck)
    assert policy.controller.xi == xi
    ts = env.reset()
    action = policy(ts)
    # The allocator holds a stuck fin at its angle; interior-point accuracy is about 1e-5 rad.
    for fin, angle in stuck.items():
        assert action[fin] == pytest.approx(angle, abs=1e-4)


def test_policy_resets_on_the_first_step_of_each_episode():
    env = _env()
    policy = ControllerPolicy.for_environment(env, "smc")
    first = run_episode(env, policy)
    second = run_episode(env, policy)
    # The PIQP solver object lives on (set up once, then updated), which moves the fin angles by
    # rounding only; every controller state starts afresh.
    np.testing.assert_allclose(first["thrust"], second["thrust"], atol=1e-12)
    np.testing.assert_allclose(first["fins_cmd"], second["fins_cmd"], atol=1e-12)


def test_proposed_policy_tracks_the_sinusoid_on_the_paper_plant():
    env = _env(time_limit=60.0)
    log = run_episode(env, ControllerPolicy.for_environment(env))
    stats = log.statistics(50.0)
    # Fig. 6 puts the proposed controller's steady-state error at the centimetre level; from 3 m
    # off the path at t = 0 it must be inside 3 cm by t = 50 s.
    assert stats["MAX"] < 0.03
    assert log["error"][0] == pytest.approx(3.0, abs=1e-9)  # the paper's start is 3 m above z_d(0) = 10 m


def test_unknown_controller_is_named():
    with pytest.raises(ValueError, match="'lqr'"):
        ControllerPolicy("lqr")
