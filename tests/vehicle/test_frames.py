"""Frame conversions MuJoCo <-> paper (xauv_mj.vehicle.frames) and their signs in the compiled models."""

import math

import mujoco
import numpy as np
import pytest

from xauv_mj.vehicle import frames
from xauv_mj.vehicle.physics import load_physics

# Conversions are exact rotations; 1e-12 leaves room for a few roundings only.
TOL = 1e-12


def test_flip_is_its_own_inverse():
    v = (0.3, -1.2, 4.5)
    assert frames.flip(frames.flip(v)) == pytest.approx(v, abs=0)
    assert frames.flip(v) == pytest.approx((0.3, 1.2, -4.5), abs=0)


def test_depth_is_minus_world_z():
    p = frames.world_to_paper_position((2.0, 1.0, -5.0))
    # MuJoCo world y is left (port): paper y (starboard) is its negative; depth is -z.
    np.testing.assert_allclose(p, [2.0, -1.0, 5.0], atol=0)
    np.testing.assert_allclose(frames.paper_to_world_position(p), [2.0, 1.0, -5.0], atol=0)


@pytest.mark.parametrize("euler", [(0.0, 0.3, 0.0), (0.2, -0.4, 1.1), (-1.0, 0.7, -2.5), (0.5, 1.2, 3.0)])
def test_euler_round_trip(euler):
    q = frames.quat_from_paper_euler(*euler)
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=TOL)
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, q)
    np.testing.assert_allclose(frames.attitude_from_xmat(R), euler, atol=1e-12)


def test_positive_pitch_is_nose_up():
    theta = 0.3
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, frames.quat_from_paper_euler(0.0, theta, 0.0))
    nose = R.reshape(3, 3)[:, 0]  # body x axis in MuJoCo world (z up)
    np.testing.assert_allclose(nose, [math.cos(theta), 0.0, math.sin(theta)], atol=TOL)


def test_positive_yaw_turns_to_starboard():
    psi = 0.4
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, frames.quat_from_paper_euler(0.0, 0.0, psi))
    nose = R.reshape(3, 3)[:, 0]
    # Starboard is MuJoCo -y when heading along +x.
    np.testing.assert_allclose(nose, [math.cos(psi), -math.sin(psi), 0.0], atol=TOL)


def test_planar_velocity_conversions_invert_eq1():
    th, u, w = 0.25, 1.3, -0.2
    xd, zd = frames.planar_body_to_velocity(th, u, w)
    # Eq. (1): xdot = u cos + w sin, zdot = -u sin + w cos.
    assert xd == pytest.approx(u * math.cos(th) + w * math.sin(th), abs=TOL)
    assert zd == pytest.approx(-u * math.sin(th) + w * math.cos(th), abs=TOL)
    assert frames.planar_velocity_to_body(th, xd, zd) == pytest.approx((u, w), abs=TOL)


@pytest.mark.parametrize("config", ["planar", "free"])
def test_model_signs(config):
    """In both configurations: depth positive down, nose-up pitch positive, w positive down."""
    ph = load_physics(config)
    theta = 0.2
    ph.set_planar_state([1.0, 5.0, theta, 0.0, 0.7, 0.0])  # pure heave w = 0.7 m/s
    hull = ph.model.body("hull").id
    xpos = ph.data.xpos[hull]
    np.testing.assert_allclose(xpos, [1.0, 0.0, -5.0], atol=TOL)  # 5 m deep = world z -5
    nose = ph.data.xmat[hull].reshape(3, 3)[:, 0]
    assert nose[2] == pytest.approx(math.sin(theta), abs=TOL)  # nose up
    # Body z (down) in the world: positive w moves along -(body MuJoCo z).
    down_body = -ph.data.xmat[hull].reshape(3, 3)[:, 2]
    mujoco.mj_forward(ph.model.ptr, ph.data.ptr)
    v_world = np.zeros(6)
    mujoco.mj_objectVelocity(ph.model.ptr, ph.data.ptr, mujoco.mjtObj.mjOBJ_BODY, hull, v_world, 0)
    np.testing.assert_allclose(v_world[3:], 0.7 * down_body, atol=1e-12)
    assert ph.depth() == pytest.approx(5.0, abs=TOL)
    assert ph.pitch() == pytest.approx(theta, abs=TOL)
    np.testing.assert_allclose(ph.body_velocity(), [0.0, 0.0, 0.7, 0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(ph.planar_state(), [1.0, 5.0, theta, 0.0, 0.7, 0.0], atol=1e-12)


def test_pitch_rate_sign():
    for config in ("planar", "free"):
        ph = load_physics(config)
        ph.set_planar_state([0.0, 5.0, 0.0, 0.0, 0.0, 0.1])
        ph.step(20)  # 0.1 s: nose-up rate raises the nose
        assert ph.pitch() > 0.009, config
        assert ph.pitch_rate() > 0.0, config
