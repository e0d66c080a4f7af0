"""The virtual upright frame: fin mapping against the hydrodynamics, attitude against MuJoCo's rotation."""

import math

import mujoco
import numpy as np
import pytest

from xauv_mj.vehicle import frames, inverted_frame
from xauv_mj.vehicle.hydrodynamics import fin_drag_matrix, fin_wrench_matrix
from xauv_mj.vehicle.params import FinGeometry, VehicleParams

P, FINS = VehicleParams(), FinGeometry()


def test_each_fins_wrench_turned_over_is_its_partners_reversed():
    """R G_i = -G_j, j = FIN_PARTNER[i], exactly up to rounding (1e-12: the geometry's sin/cos); the
    fins' drag, along -x at the same arms, maps to the partner with the same sign."""
    G, D = fin_wrench_matrix(P, FINS), fin_drag_matrix(P, FINS)
    for i, j in enumerate(inverted_frame.FIN_PARTNER):
        np.testing.assert_allclose(inverted_frame.rotate(G[:, i]), -G[:, j], atol=1e-12)
        np.testing.assert_allclose(inverted_frame.rotate(D[:, i]), D[:, j], atol=1e-12)


def test_a_fin_force_round_trip_gives_the_same_body_wrench():
    """Real fins delta give the body wrench G delta; the virtual fins give, in the virtual frame, its
    rotation R G delta; converted back, the fins are delta again."""
    G = fin_wrench_matrix(P, FINS)
    delta = np.radians([10.0, -11.8, 21.3, -21.3])
    virtual = inverted_frame.fins(delta)
    np.testing.assert_allclose(G @ virtual, inverted_frame.rotate(G @ delta), atol=1e-12)
    np.testing.assert_array_equal(inverted_frame.fins(virtual), delta)
    assert inverted_frame.stuck_fins({1: 0.1}) == {3: -0.1}
    assert inverted_frame.stuck_fins(inverted_frame.stuck_fins({2: 0.2, 3: -0.3})) == {2: 0.2, 3: -0.3}


@pytest.mark.parametrize("roll", [math.pi, -3.0, 2.9, 0.3])
def test_virtual_attitude_is_the_body_turned_pi_about_x(roll):
    """The virtual attitude's rotation is R_world_body Rx(pi), computed by MuJoCo (1e-12)."""
    pitch, yaw = -0.08, 0.2
    q_real = frames.quat_from_paper_euler(roll, pitch, yaw)
    turned = np.zeros(4)
    mujoco.mju_mulQuat(turned, q_real, np.array([0.0, 1.0, 0.0, 0.0]))  # Rx(pi), MuJoCo body axes
    q_virtual = frames.quat_from_paper_euler(*inverted_frame.attitude(roll, pitch, yaw))
    assert abs(abs(turned @ q_virtual) - 1.0) < 1e-12  # the same rotation (q and -q)
    v_roll, _, _ = inverted_frame.attitude(roll, pitch, yaw)
    assert -math.pi <= v_roll < math.pi


def test_rates_velocities_and_params():
    np.testing.assert_array_equal(inverted_frame.rotate([1.0, 0.1, 0.2]), [1.0, -0.1, -0.2])
    np.testing.assert_array_equal(inverted_frame.rotate([1, 2, 3, 4, 5, 6]), [1, -2, -3, 4, -5, -6])
    p = inverted_frame.params(P)
    assert p.z_g == -P.z_g and p.z_b == -P.z_b and p.W == P.W
