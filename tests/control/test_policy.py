"""The controller policy: reads only the observation, learns faults from the scenario, adds nothing to the loop."""

import math

import numpy as np
import pytest
from observation_spy import Recording, Step

from xauv_mj import tasks
from xauv_mj.control.paper.controllers import CONTROLLERS, Measurement, make_controller
from xauv_mj.control.policy import ControllerPolicy
from xauv_mj.experiments.simulate import run_episode
from xauv_mj.vehicle.disturbances import disturbance_case
from xauv_mj.vehicle.paper_model import PaperModel
from xauv_mj.vehicle.params import VehicleParams

_DEG = math.pi / 180.0
_ALLOWED = {"time", "position", "pitch", "pitch_rate", "fin_angles"}


def _env(task="nominal", plant="paper", **kw):
    kw.setdefault("time_limit", 1.0)
    return tasks.load(plant, task, task_kwargs=kw)


@pytest.mark.parametrize("controller", list(CONTROLLERS))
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


def _paper_loop(env, n_steps: int, substeps: int):
    """The controller on eqs. (1)-(4) by hand: ``substeps`` RK4 steps per control step, inputs
    clipped to Remark 1's limits and stuck fins held, as the paper plant does."""
    sc, params = env.task.scenario, VehicleParams()
    model = PaperModel(params, disturbance_case(sc.disturbance_case))
    controller = make_controller("proposed", xi=sc.xi, stuck_fins=sc.stuck_fin_map or None)
    dt = env.control_timestep()
    h = dt / substeps
    state = np.array(sc.initial_state, dtype=float)
    fins = np.zeros(4)
    for fin, angle in sc.stuck_fin_map.items():
        fins[fin - 1] = angle
    rows = []
    for k in range(n_steps):
        t = k * dt
        meas = Measurement(t=t, x=state[0], z=state[1], theta=state[2], q=state[5], fins=fins)
        if k == 0:
            controller.reset(meas)
        cmd = controller.step(meas)
        rows.append([t, *state, cmd.thrust, controller.state.u_hat])
        thrust = float(np.clip(cmd.thrust, -params.thrust_max, params.thrust_max))
        fins = np.clip(cmd.fins, -params.fin_max, params.fin_max)
        for fin, angle in sc.stuck_fin_map.items():
            fins[fin - 1] = angle
        for j in range(substeps):
            state = model.step_rk4(t + j * h, state, thrust, fins, h)
    return np.array(rows)


@pytest.mark.parametrize("task", ["nominal", "case2", "case6"])
def test_policy_on_the_paper_plant_equals_a_hand_written_loop(task):
    """Task, policy and runner add nothing to the loop: the same run as eqs. (1)-(4) stepped by hand."""
    env = _env(task, time_limit=4.0)
    log = run_episode(env, ControllerPolicy.for_environment(env))
    substeps = round(env.control_timestep() / env.physics.timestep())
    assert substeps == 2  # the paper plant: two RK4 steps of 0.01 s per control step
    ref = _paper_loop(env, len(log["t"]), substeps)
    # Identical arithmetic in both loops; only the plant's accumulated time (the disturbance's
    # argument) can differ by rounding, so 1e-9.
    np.testing.assert_allclose(log["t"], ref[:, 0], atol=1e-12)
    states = np.column_stack([log[k] for k in ("x", "z", "theta", "u", "w", "q")])
    np.testing.assert_allclose(states, ref[:, 1:7], atol=1e-9)
    np.testing.assert_allclose(log["thrust"], ref[:, 7], atol=1e-9)
    np.testing.assert_allclose(log["u_hat"], ref[:, 8], atol=1e-9)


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
    stats = log.statistics()  # from the scenario's steady-state start, 50 s
    # Fig. 6 puts the proposed controller's steady-state error at the centimetre level; from 3 m
    # off the path at t = 0 it must be inside 3 cm by t = 50 s.
    assert stats["MAX"] < 0.03
    assert log["error"][0] == pytest.approx(3.0, abs=1e-9)  # the paper's start is 3 m above z_d(0) = 10 m


def test_unknown_controller_is_named():
    with pytest.raises(ValueError, match="'lqr'"):
        ControllerPolicy("lqr")


def test_missing_observation_entry_is_named():
    env = _env()
    policy = ControllerPolicy.for_environment(env)
    obs = dict(env.reset().observation)
    del obs["pitch_rate"]
    with pytest.raises(ValueError, match=r"'pitch_rate'.*'fin_angles'"):
        policy.measurement(obs)


def test_policy_has_no_control_period_of_its_own():
    # The environment's control timestep is the only one: the controller steps at observed times.
    with pytest.raises(TypeError, match="control_timestep"):
        ControllerPolicy("proposed", control_timestep=0.02)
