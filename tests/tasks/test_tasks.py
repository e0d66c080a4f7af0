"""The task suite: dm_env conformance of every task, specs, faults, disturbances, determinism."""

import math
import unittest

import numpy as np
import pytest
from dm_control.utils import rewards
from dm_env import test_utils

from xauv_mj import tasks
from xauv_mj.tasks.scenarios import PAPER_INITIAL_STATE, SWEEP_ANGLES_DEG
from xauv_mj.vehicle.disturbances import disturbance_case
from xauv_mj.vehicle.paper_model import PaperModel, simulate
from xauv_mj.vehicle.params import HullGeometry, VehicleParams

_SHORT = 0.2  # s of simulated time: ten control steps, enough for every API check
_DEG = math.pi / 180.0
_VELOCITY_KEYS = {"velocity", "u", "w", "v", "linear_velocity", "body_velocity"}


def _load(plant, task, **kwargs):
    kwargs.setdefault("time_limit", _SHORT)
    if task in tasks.mujoco.SUITE.tagged("fault"):  # their fault must strike inside the short run
        kwargs.setdefault("fault_time", _SHORT / 2)
    return tasks.load(plant, task, task_kwargs=kwargs)


def _rollout(env, actions):
    ts = env.reset()
    out = [ts]
    for a in actions:
        ts = env.step(a)
        out.append(ts)
        if ts.last():
            break
    return out


def _assert_conforms(value, spec):
    spec.validate(value)  # raises on wrong shape or dtype


@pytest.mark.parametrize("plant,task", tasks.ALL_TASKS)
def test_every_task_steps_within_its_specs(plant, task):
    env = _load(plant, task)
    obs_spec = env.observation_spec()
    act_spec = env.action_spec()
    assert act_spec.shape == (5,)
    rng = np.random.RandomState(0)
    actions = [rng.uniform(act_spec.minimum, act_spec.maximum) for _ in range(20)]
    steps = _rollout(env, actions)
    assert steps[0].first() and steps[-1].last()
    assert len(steps) == round(_SHORT / env.control_timestep()) + 1
    for ts in steps:
        assert set(ts.observation) == set(obs_spec)
        assert not (_VELOCITY_KEYS & set(ts.observation)), "velocities leak into the default observation"
        for name, value in ts.observation.items():
            _assert_conforms(value, obs_spec[name])
            assert np.all(np.isfinite(value)), name
        if not ts.first():
            assert 0.0 <= ts.reward <= 1.0
            assert ts.discount == 1.0
    # No two observations share memory (a policy may keep them).
    a, b = steps[-2].observation, steps[-1].observation
    for name in a:
        assert not np.shares_memory(a[name], b[name]), name


@pytest.mark.parametrize("plant", ["paper", "mujoco", "mujoco-6dof"])
def test_observation_layout_per_plant(plant):
    env = _load(plant, "nominal")
    keys = list(env.observation_spec())
    base = ["time", "position", "pitch", "pitch_rate", "fin_angles", "reference"]
    assert keys[:6] == base
    assert keys[6:] == (
        ["lateral", "heading", "roll", "roll_rate", "yaw_rate"] if plant == "mujoco-6dof" else []
    )
    ts = env.reset()
    # The paper's start: x = 0, depth 7 m, level; reference at t = 0 is (0, 10 m).
    np.testing.assert_allclose(ts.observation["position"], [0.0, 7.0], atol=1e-9)
    np.testing.assert_allclose(ts.observation["reference"], [0.0, 10.0], atol=1e-12)
    assert float(ts.observation["pitch"]) == pytest.approx(0.0, abs=1e-9)


def test_paper_and_planar_specs_are_identical():
    specs = {
        d: (_load(d, "case2").observation_spec(), _load(d, "case2").action_spec())
        for d in ("paper", "mujoco")
    }
    assert specs["paper"][0] == specs["mujoco"][0]
    assert specs["paper"][1] == specs["mujoco"][1]


def test_action_spec_is_the_mujoco_ctrlrange():
    env = _load("mujoco", "nominal")
    spec = env.action_spec()
    ctrl = env.physics.model.actuator_ctrlrange
    np.testing.assert_allclose(spec.minimum, ctrl[:, 0], atol=1e-9)
    np.testing.assert_allclose(spec.maximum, ctrl[:, 1], atol=1e-9)
    p = VehicleParams()
    np.testing.assert_allclose(spec.maximum, [p.thrust_max] + [p.fin_max] * 4, atol=1e-12)


@pytest.mark.parametrize("plant", ["paper", "mujoco", "mujoco-6dof"])
def test_velocity_flag_adds_true_body_velocities(plant):
    env = _load(plant, "nominal", observe_velocities=True)
    ts = env.reset()
    v = ts.observation["velocity"]
    # The paper's start: u = 0.1 m/s, w = 0 (and v = 0 on the free plant).
    expected = [0.1, 0.0, 0.0] if plant == "mujoco-6dof" else [0.1, 0.0]
    np.testing.assert_allclose(v, expected, atol=1e-9)
    ts = env.step(np.zeros(5))
    bv = env.physics.body_velocity()
    np.testing.assert_allclose(
        ts.observation["velocity"], [bv[0], bv[1], bv[2]] if plant == "mujoco-6dof" else [bv[0], bv[2]]
    )


@pytest.mark.parametrize("plant", ["paper", "mujoco", "mujoco-6dof"])
def test_same_seed_same_observations_and_seeds_matter_for_random_start(plant):
    def observations(seed):
        env = _load(plant, "random_start", random=seed)
        steps = _rollout(env, [np.array([2.0, 0.1, -0.1, 0.1, -0.1])] * 5)
        return np.concatenate(
            [np.concatenate([np.ravel(v) for v in ts.observation.values()]) for ts in steps]
        )

    a, b, c = observations(3), observations(3), observations(4)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


@pytest.mark.parametrize("plant", ["paper", "mujoco", "mujoco-6dof"])
def test_stuck_fin_ignores_its_command(plant):
    env = _load(plant, "case6", time_limit=1.0)  # fin 1 stuck at 20 deg
    steps = _rollout(env, [np.array([3.0, -0.5, 0.2, -0.2, 0.2])] * 100)
    fins = np.array([ts.observation["fin_angles"] for ts in steps])
    # The stuck fin stays at 20 deg however hard it is driven the other way; the servo of a MuJoCo
    # fin holds its joint to well under a tenth of a degree.
    np.testing.assert_allclose(fins[:, 0], 20.0 * _DEG, atol=1e-3)
    # A free fin follows its command (ideal on the paper plant, a servo on MuJoCo).
    assert fins[-1, 1] == pytest.approx(0.2, abs=0.02)


def test_paper_plant_is_the_paper_model_with_disturbance_each_step():
    """The paper plant behind dm_env equals xauv_mj.vehicle.paper_model.simulate under the same held inputs."""
    env = _load("paper", "case2", time_limit=2.0)
    action = np.array([4.0, 0.05, -0.02, 0.03, -0.04])
    steps = _rollout(env, [action] * 100)
    model = PaperModel(VehicleParams(), disturbance_case(2))
    ref = simulate(
        model, PAPER_INITIAL_STATE, lambda t, s: (action[0], action[1:]), 2.0, env.physics.timestep()
    )
    # Same RK4 at the same step with the disturbance evaluated inside it: equal to rounding.
    got = np.array([ts.observation["position"] for ts in steps])
    np.testing.assert_allclose(got, ref.states[::2, :2], atol=1e-12)


@pytest.mark.parametrize("plant", ["mujoco", "mujoco-6dof"])
def test_mujoco_disturbance_is_applied_in_every_physics_step(plant):
    env = _load(plant, "case1", time_limit=1.0)
    env.reset()
    phys = env.physics
    d = disturbance_case(1)
    for _ in range(12):  # physics steps, not control steps
        t0 = phys.time()
        phys.step(1)
        u, _, w, _, q, _ = phys.body_velocity()
        # Case 1 depends on time only, evaluated at the start of each physics step: exact.
        assert phys.disturbance_now() == pytest.approx(d(t0, u, w, q), abs=1e-15)
    a = _rollout(_load(plant, "nominal", time_limit=2.0), [np.zeros(5)] * 100)
    b = _rollout(_load(plant, "case1", time_limit=2.0), [np.zeros(5)] * 100)
    # d_u = 0.01 (sin 0.1 t + 1) alone would move x by 0.0201 m in 2 s; d_q's pitching adds about 10 %.
    dx = b[-1].observation["position"][0] - a[-1].observation["position"][0]
    assert dx == pytest.approx(0.0201, rel=0.2)


def test_bad_actions_raise_value_errors_naming_them():
    env = _load("paper", "nominal")
    env.reset()
    with pytest.raises(ValueError, match=r"shape \(5,\)"):
        env.step(np.zeros(4))
    with pytest.raises(ValueError, match="fin2 must be finite"):
        env.step(np.array([0.0, 0.0, np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError, match="thrust must be finite"):
        env.step([np.inf, 0, 0, 0, 0])
    # Out-of-range but finite values are clipped to the actuators' range, as MuJoCo does: the
    # paper plant's ideal fins sit at the limits.
    env.step([100.0, 1.0, -1.0, 0.0, 0.0])
    np.testing.assert_allclose(env.physics.fin_angles(), [30 * _DEG, -30 * _DEG, 0.0, 0.0])


def test_out_of_range_actions_are_clipped_by_mujoco_ctrlrange():
    env = _load("mujoco", "nominal", time_limit=1.0)
    env.reset()
    env.step([100.0, 1.0, -1.0, 0.0, 0.0])
    # The thrust actuator's force is its clamped control (gear 1): Table 1's 6.48 N.
    assert env.physics.data.actuator_force[0] == pytest.approx(6.48, abs=1e-12)


def test_load_names_unknown_plants_tasks_and_keywords():
    with pytest.raises(ValueError, match="'ocean'"):
        tasks.load("ocean", "nominal")
    with pytest.raises(ValueError, match="'case9'"):
        tasks.load("paper", "case9")
    with pytest.raises(ValueError, match="colour"):
        tasks.load("paper", "nominal", task_kwargs={"colour": "red"})
    with pytest.raises(ValueError, match="mars"):
        tasks.check_plant("mars")


def test_registry_holds_the_paper_scenarios_on_every_plant():
    expected = {
        "nominal",
        "case1",
        "case2",
        "case3",
        "case4",
        "case5",
        "case6",
        "case7",
        "case8",
        "case8_xi1",
        "stuck_sweep",
        "stuck",
        "random_start",
    }
    faults = {"fin_jam", "fin_runaway", "fin_loss", "thrust_loss", "dvl_failure"}
    conditions = {"head_current", "uncertain"}
    for plant in ("mujoco", "mujoco-6dof", "paper"):
        extra = conditions | ({"cross_current"} if plant == "mujoco-6dof" else set())
        assert {n for d, n in tasks.ALL_TASKS if d == plant} == expected | faults | extra
    assert {n for d, n in tasks.PAPER_TASKS if d == "paper"} == expected - {"random_start", "stuck"}
    # Table 2 and Section 4.3 as data.
    sc = tasks.SCENARIOS
    assert sc["case7"].stuck_fin_map == {1: pytest.approx(30 * _DEG)}
    assert sc["case8"].stuck_fin_map == {1: 0.0, 2: 0.0} and sc["case8"].xi == 0.5
    assert sc["case8_xi1"].xi == 1.0
    assert [sc[f"case{i}"].disturbance_case for i in (1, 2, 3)] == [1, 2, 3]
    assert SWEEP_ANGLES_DEG[0] == -30 and SWEEP_ANGLES_DEG[-1] == 30


def test_stuck_sweep_takes_the_angle_and_rejects_angles_outside_the_fin_range():
    env = _load("paper", "stuck_sweep", angle_deg=-25.0)
    assert env.task.scenario.stuck_fin_map == {1: pytest.approx(-25 * _DEG)}
    ts = env.reset()
    assert ts.observation["fin_angles"][0] == pytest.approx(-25 * _DEG)
    with pytest.raises(ValueError, match="31"):
        _load("paper", "stuck_sweep", angle_deg=31.0)


def test_reward_is_one_on_the_reference_and_falls_off():
    env = _load("paper", "nominal")
    env.reset()
    phys = env.physics
    phys.set_planar_state([0.0, 10.0, 0.0, 1.0, 0.0, 0.0])  # on the reference at t = 0
    assert env.task.get_reward(phys) == 1.0
    margin = HullGeometry().length
    phys.set_planar_state([0.0, 10.0 + 0.05 + margin, 0.0, 1.0, 0.0, 0.0])  # one hull length beyond the bound
    assert env.task.get_reward(phys) == pytest.approx(0.1, abs=1e-9)  # tolerance()'s value_at_margin
    # Everywhere it is dm_control's tolerance of the position error (the in-bounds shortcut included).
    for dz in (0.0, 0.03, 0.05, 0.0500001, 0.2, 1.0, 5.0):
        phys.set_planar_state([0.0, 10.0 + dz, 0.0, 1.0, 0.0, 0.0])
        expected = rewards.tolerance(
            dz, bounds=(0.0, 0.05), margin=margin, sigmoid="gaussian", value_at_margin=0.1
        )
        assert env.task.get_reward(phys) == pytest.approx(float(expected), abs=1e-15)


class PaperEnvironmentConformance(test_utils.EnvironmentTestMixin, unittest.TestCase):
    """dm_env's own API conformance test on the paper plant."""

    def make_object_under_test(self):
        return _load("paper", "case3", time_limit=1.0)


class PlanarEnvironmentConformance(test_utils.EnvironmentTestMixin, unittest.TestCase):
    """dm_env's own API conformance test on the planar MuJoCo plant."""

    def make_object_under_test(self):
        return _load("mujoco", "case5", time_limit=1.0)


class FreeEnvironmentConformance(test_utils.EnvironmentTestMixin, unittest.TestCase):
    """dm_env's own API conformance test on the 6-DOF MuJoCo plant."""

    def make_object_under_test(self):
        return _load("mujoco-6dof", "case8", time_limit=1.0)


def test_free_tasks_show_horizontal_plane_motion():
    env = _load("mujoco-6dof", "nominal", time_limit=2.0)
    # All four fins at +10 deg: Table 1's fin signs (- + - +) cancel in heave and pitch, so what the
    # fins do is out of the vertical plane.
    steps = _rollout(env, [np.array([4.0, 0.17, 0.17, 0.17, 0.17])] * 100)
    obs = steps[-1].observation
    roll, _, yaw = env.physics.attitude()
    assert float(obs["roll"]) == roll and float(obs["heading"]) == yaw
    assert float(obs["lateral"]) == env.physics.inertial_position()[1]
    nu = env.physics.body_velocity()  # the gyro rates p, r of the free observation
    assert float(obs["roll_rate"]) == nu[3] and float(obs["yaw_rate"]) == nu[5]
    assert abs(float(obs["roll"])) > 0.01  # rad: the out-of-plane motion is visible in the observation


@pytest.mark.parametrize("plant", tasks.PLANTS)
def test_params_reach_the_plant_and_the_task(plant):
    import dataclasses

    params = dataclasses.replace(VehicleParams(), thrust_max=5.0)
    env = tasks.load(plant, "nominal", task_kwargs={"params": params, "time_limit": 0.1})
    assert env.task.params is params
    assert env.action_spec().maximum[0] == 5.0
    with pytest.raises(ValueError, match="params must be a VehicleParams"):
        tasks.load(plant, "nominal", task_kwargs={"params": "REMUS"})


@pytest.mark.parametrize(
    "field,value,message",
    [
        ("disturbance_case", True, "disturbance_case must be an integer 0..3, got True"),
        ("disturbance_case", 4, "got 4"),
        ("steady_state_start", math.nan, "steady_state_start must be finite, got nan"),
        ("steady_state_start", -1.0, "steady_state_start must be >= 0 s, got -1.0"),
        ("xi", math.nan, "xi must be finite, got nan"),
        ("xi", 1.5, "xi must be in [0, 1], got 1.5"),
        ("xi", "0.5", "xi must be a finite number, got '0.5'"),
        ("time_limit", 1e308, "time_limit must be in (0, 1e+07] s, got 1e+308"),
        ("time_limit", "5", "time_limit must be a finite number, got '5'"),
        ("initial_state", (0.0,) * 5, "initial_state must be 6 finite numbers"),
        ("initial_state", (0.0, 7.0, 0.0, math.inf, 0.0, 0.0), "initial_state must be finite, got inf"),
        ("stuck_fins", ((1.5, 0.0),), "fin number must be an integer 1..4, got 1.5"),
        ("stuck_fins", ((1, 0.6),), "stuck angle of fin 1 is 0.6 rad"),
        ("stuck_fins", ((1, 0.0), (1, 0.1)), "fin 1 is stuck twice"),
        ("randomize_initial_state", 1, "randomize_initial_state must be True or False, got 1"),
        ("description", None, "description must be a string, got None"),
    ],
)
def test_scenario_rejects_every_field_out_of_range(field, value, message):
    from xauv_mj.tasks.scenarios import Scenario

    kwargs = {"name": "s", "description": "a scenario", field: value}
    with pytest.raises(ValueError) as info:
        Scenario(**kwargs)
    assert message in str(info.value)


def test_stuck_sweep_rejects_a_fractional_fin():
    with pytest.raises(ValueError, match=r"fin number must be an integer 1\.\.4, got 1\.5"):
        tasks.load("paper", "stuck_sweep", task_kwargs={"fin": 1.5, "time_limit": _SHORT})
    # A whole fin number still works, as an int or a NumPy integer.
    env = tasks.load("paper", "stuck_sweep", task_kwargs={"fin": np.int64(2), "time_limit": _SHORT})
    assert env.task.scenario.stuck_fins == ((2, 0.0),)


@pytest.mark.parametrize("plant", ["mujoco", "mujoco-6dof"])
def test_tracking_error_is_position_minus_reference_and_its_norm_the_position_error(plant):
    env = tasks.load(plant, "nominal")
    env.reset()
    physics, task = env.physics, env.task
    with physics.reset_context():
        physics.named.data.qpos["x" if plant == "mujoco" else "root"][:1] += 0.3  # 0.3 m ahead
        if plant == "mujoco-6dof":
            physics.named.data.qpos["root"][1] += 0.4  # MuJoCo's +y: 0.4 m to port
    x, y, z = physics.inertial_position().tolist()
    x_d, z_d = task.reference(physics.time())
    e_x, e_y, e_z = task.tracking_error(physics)
    assert (e_x, e_z) == pytest.approx((x - x_d, z - z_d), abs=1e-12)
    assert e_y == (pytest.approx(y, abs=1e-12) if plant == "mujoco-6dof" else 0.0)
    assert abs(e_y) == pytest.approx(0.4 if plant == "mujoco-6dof" else 0.0, abs=1e-9)
    assert task.position_error(physics) == pytest.approx(math.hypot(e_x, e_y, e_z), rel=1e-15)


@pytest.mark.parametrize("plant", ["mujoco", "mujoco-6dof"])
def test_without_scenery_the_dynamics_are_bit_identical(plant):
    """scenery=False drops only the scene's visual geoms: the same states, step for step, exactly
    (those geoms have no contacts and no mass, so MuJoCo computes the same numbers)."""
    states, ngeom = [], []
    for scenery in (True, False):
        env = tasks.load(plant, "case5", task_kwargs={"time_limit": 2.0, "scenery": scenery, "random": 0})
        env.reset()
        action = np.array([8.0, 0.1, -0.1, 0.1, -0.1])
        states.append(np.array([env.step(action) and env.physics.data.qpos.copy() for _ in range(100)]))
        ngeom.append(env.physics.model.ngeom)
    assert ngeom[1] < ngeom[0]  # the seabed, board, staffs and surface are gone
    np.testing.assert_array_equal(states[0], states[1])


def test_scenery_must_be_a_bool():
    with pytest.raises(ValueError, match="scenery must be True or False, got 'no'"):
        tasks.load("mujoco", "nominal", task_kwargs={"scenery": "no"})
