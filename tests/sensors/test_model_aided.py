"""The model-aided position filter: its surge model against the plants, and the DVL failure it fixes."""

import math

import numpy as np
import pytest

from xauv_mj import tasks
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.simulate import simulate
from xauv_mj.sensors.model_aided import SurgeFilter
from xauv_mj.vehicle.paper_model import f_u
from xauv_mj.vehicle.params import VehicleParams


@pytest.mark.parametrize("plant", ["mujoco", "paper"])
def test_surge_model_predicts_the_plants_surge_speed_at_constant_thrust(plant):
    """Open loop, no measurement: from the plant's start (0.1 m/s) at 4 N with the fins at zero
    the vehicle speeds up to 0.70 m/s while it pitches to -27 deg; fed the true pitch, heave speed
    and pitch rate, the filter's prediction follows it (measured: within 1.2 mm/s on MuJoCo, whose
    rigid body and integrator differ from eq. (3) and the filter's Euler step; 0.9 mm/s on the
    paper's ODE). 5 mm/s bounds both; the position then drifts 1 cm in 60 s."""
    env = tasks.load(plant, "nominal", task_kwargs={"time_limit": 60.0})
    timestep, physics = env.reset(), env.physics
    kf = SurgeFilter(VehicleParams(), accel_density=1e-5, bias_density=1e-7, efficiency_density=0.0)
    kf.reset(float(physics.inertial_position()[0]), 0.0, float(physics.body_velocity()[0]), 0.0)
    thrust, t_prev, worst = 4.0, physics.time(), 0.0
    while not timestep.last():
        theta = physics.pitch()
        _, _, w, _, q, _ = physics.body_velocity().tolist()
        timestep = env.step(np.array([thrust, 0.0, 0.0, 0.0, 0.0]))
        kf.predict(physics.time() - t_prev, theta, w, q, thrust)
        t_prev = physics.time()
        worst = max(worst, abs(kf.surge - float(physics.body_velocity()[0])))
    assert physics.body_velocity()[0] == pytest.approx(0.70, abs=0.01)  # it did speed up
    assert worst < 5e-3
    assert kf.position == pytest.approx(float(physics.inertial_position()[0]), abs=0.03)


def test_dvl_failure_tracking_holds_under_realistic_sensors():
    """dvl_failure, realistic preset, the noise-robust variant, seed 0, planar MuJoCo: after the DVL
    fails for good at 60 s the true mean error from 90 s is 0.059 m (x 4.6 cm, z 3.1 cm; README
    "Sensors and faults"); with the constant-velocity x filter it was 1.55 m. 0.3 m is half the
    target (3 x the acoustic fix's 0.2 m) and far below the 1.27 m of a controller that never had it."""
    log = simulate(Episode("dvl_failure", "mujoco", "robust", 0, 120.0, "realistic")).log
    steady = log["t"] >= 90.0
    assert log["error"][steady].mean() < 0.3


def test_the_thrust_efficiency_state_finds_a_weak_thruster():
    """A thruster delivering half its command (paper eq. (3) in level flight, the thrust stepping
    between 2 and 5 N every 5 s), the DVL's 0.026 m/s at 5 Hz measuring u: eta starts at 1 and
    must settle near 0.5. The DVL's noise, and the bias b taking a share, leave a scatter (seeds
    0-4: 0.504-0.537); 0.06 bounds it, eight times below the loss."""
    params, h = VehicleParams(), 0.02
    rng = np.random.RandomState(0)
    kf = SurgeFilter(params, accel_density=1e-5, bias_density=1e-7, efficiency_density=1e-4)
    u = 1.0
    kf.reset(0.0, 0.04, u, 1e-4)
    for k in range(round(60.0 / h)):
        thrust = 2.0 if (k * h) % 10.0 < 5.0 else 5.0
        kf.predict(h, 0.0, 0.0, 0.0, thrust)
        u += h * (f_u(params, 0.0, u, 0.0, 0.0) + 0.5 * thrust / params.m_u)  # the truth, eq. (3)
        if k % 10 == 9:  # a 5 Hz DVL sample
            kf.update(1, u + rng.normal(0.0, 0.026), 0.026**2)
    assert kf.thrust_efficiency == pytest.approx(0.5, abs=0.06)
    assert kf.surge == pytest.approx(u, abs=0.03)


def test_the_free_filter_turns_the_speed_by_the_heading():
    """6-DOF form: at the thrust that holds u = 1.2 m/s (eq. (3): u' = 0) in level flight on a
    heading of 30 deg with a 0.1 m/s sway, 10 s of prediction must put the vehicle at
    10 s x (u cos(psi) - v sin(psi), u sin(psi) + v cos(psi)): the Euler step is exact for
    constant rates, so only round-off separates them."""
    params = VehicleParams()
    u, v, psi = 1.2, 0.1, math.radians(30.0)
    thrust = -params.m_u * f_u(params, 0.0, u, 0.0, 0.0)
    kf = SurgeFilter(params, accel_density=1e-5, bias_density=1e-7, efficiency_density=1e-4, free=True)
    kf.reset((0.0, 0.0), 0.04, u, 1e-4)
    for _ in range(500):
        kf.predict(0.02, 0.0, 0.0, 0.0, thrust, heading=psi, sway=v)
    assert kf.surge == pytest.approx(u, abs=1e-12)
    assert kf.position == pytest.approx(10.0 * (u * math.cos(psi) - v * math.sin(psi)), abs=1e-9)
    assert kf.lateral == pytest.approx(10.0 * (u * math.sin(psi) + v * math.cos(psi)), abs=1e-9)
