"""Roll steering of the yaw on two free fins, the path-angle trim schedule, and a pair flown inverted."""

import math

import numpy as np
import pytest

from xauv_mj.control.paper.allocation import fin_moment_matrix
from xauv_mj.control.paper.trajectory import Sinusoid, StraightLine
from xauv_mj.control.six_dof.inverted_flight import InvertedFlightPolicy, inverted_launch, inverted_references
from xauv_mj.control.six_dof.lateral import ROLL_STIFFNESS
from xauv_mj.control.six_dof.path_trims import PathTrims, path_angle
from xauv_mj.control.six_dof.roll_steering import RollSteering, steerable, tie
from xauv_mj.experiments import simulate as runner
from xauv_mj.tasks import mujoco_6dof
from xauv_mj.tasks.common import make_environment
from xauv_mj.tasks.scenarios import Scenario

DEG = math.pi / 180
B = fin_moment_matrix()
B_OVER_A = B[2, 0] / B[0, 0]  # N / K of fin 1: 2.1745 / 0.4145


@pytest.mark.parametrize(
    "stuck, axis, c",
    [
        ({3: 0.1, 4: -0.1}, "N", B_OVER_A),  # free 1, 2: K = -a (d1 + d2), N = -b (d1 + d2)
        ({1: 0.1, 2: -0.1}, "N", -B_OVER_A),  # free 3, 4: K = +a (d3 + d4), N = -b (d3 + d4)
        ({2: 0.1, 3: 0.1}, "M", B_OVER_A),  # free 1, 4: K = -a (d1 - d4), M = -b (d1 - d4)
        ({1: 0.1, 4: 0.1}, "M", -B_OVER_A),
    ],
)
def test_two_adjacent_free_fins_tie_an_axis_to_roll(stuck, axis, c):
    """The known ties of fin_moment_matrix's columns (-a, -b, -b), (-a, b, -b), (a, -b, -b), (a, b, -b);
    exact to rounding (1e-9)."""
    found = tie(stuck)
    assert found[0] == axis and found[1] == pytest.approx(c, rel=1e-9)
    assert abs(c) == pytest.approx(5.2457, abs=1e-4)


def test_diagonal_free_fins_and_singles_tie_nothing():
    assert tie({1: 0.1, 3: 0.0}) is None  # free 2, 4: K free, M and N tied
    assert tie({1: 0.1}) is None and tie({}) is None
    assert steerable({1: 15.0, 2: -15.0}) and steerable({3: 30.0, 4: -15.0})
    assert not steerable({1: 15.0, 4: -15.0}) and not steerable({2: -15.0, 3: 15.0})
    with pytest.raises(ValueError, match="do not tie the yaw"):
        RollSteering({2: 0.1, 3: 0.1}, 1.0)


def test_the_offset_is_the_steady_roll_that_gives_the_yaw_demand():
    """phi_r - phi_trim = -(N_d - N_trim) / (c W z_g), unfiltered for c > 0, clipped to half the
    free fins' margin in roll moment against W z_g; the allocator drops the yaw (w_N = 0)."""
    steering = RollSteering({3: -15 * DEG, 4: 15 * DEG}, 1.0)
    trim = np.array([-16.17, 18.30, -15.0, 15.0]) * DEG
    N_trim = float(B[2] @ trim)
    steering.reset(0.0)
    offset = steering.offset_for(0.02, N_trim - 0.1, trim)
    assert offset == pytest.approx(0.1 / (B_OVER_A * ROLL_STIFFNESS), rel=1e-12)  # 0.19 deg
    margin = 30 * DEG - 18.30 * DEG
    limit = 0.5 * 2 * abs(B[0, 0]) * margin / ROLL_STIFFNESS
    assert steering.max_offset(trim) == pytest.approx(limit, rel=1e-12)
    assert steering.offset_for(0.04, N_trim - 10.0, trim) == pytest.approx(limit, rel=1e-12)
    assert steering.weights((20.0, 1.0, 2.0)) == (20.0, 1.0, 0.0)


def test_path_trims_follow_the_path_angle():
    """On a straight line one trim, the inverted trim of its angle; on the sinusoid, at t = 0 (the
    steepest descent, an end of the table) exactly the launch trim's roll and fins."""
    stuck = {1: 15 * DEG, 2: -15 * DEG}
    line = PathTrims(lambda g: inverted_references(stuck, 1.0, path_angle=g), StraightLine(gamma=0.0))
    level = inverted_references(stuck, 1.0)
    assert line.at(5.0).roll == pytest.approx(level.roll, abs=1e-12)
    path = PathTrims(lambda g: inverted_references(stuck, 1.0, path_angle=g), Sinusoid())
    launch = inverted_references(stuck, 1.0, path_angle=path_angle(Sinusoid(), 0.0))
    assert path.at(0.0).roll == pytest.approx(launch.roll, abs=1e-9)
    np.testing.assert_allclose(path.at(0.0).fins, launch.fins, atol=1e-9)
    assert path_angle(Sinusoid(), 0.0) == pytest.approx(math.atan(0.1), abs=1e-12)


def _pair_run(stuck_deg, time_limit, **kwargs):
    stuck = tuple(sorted((k, v * DEG) for k, v in stuck_deg.items()))
    scenario, roll = inverted_launch(Scenario("pair", "pair", stuck_fins=stuck, time_limit=time_limit), 1.0)
    env = make_environment(scenario, mujoco_6dof.make_physics, free=True, random=0, initial_roll=roll)
    return runner.run_episode(env, InvertedFlightPolicy.for_environment(env, **kwargs))


def test_a_pair_with_only_an_inverted_trim_tracks_with_roll_steering():
    """Fins 1:+15 2:-15 deg have no upright trim at 1 m/s, an inverted one with 11.7 deg of margin.
    With roll steering it stays inverted (|roll| > 170 deg) and over 50-60 s tracks within the
    issue's 5 cm pair target (measured over 50-100 s: 1.4 cm mean, 2.5 cm lateral, docs/six_dof.md)."""
    log = _pair_run({1: 15.0, 2: -15.0}, 60.0)
    assert np.min(np.abs(log["roll"])) > 170 * DEG
    steady = log["t"] >= 50.0 - 1e-9
    error = np.sqrt(log["e_x"] ** 2 + log["e_z"] ** 2 + log["y"] ** 2)[steady]
    assert error.mean() < 0.05


def test_without_roll_steering_the_pair_falls_back_upright():
    """The diagnosis: the three-axis allocator asks two fins for K, M and N; the yaw runs off and the
    roll goes within 3 s (measured: past 90 deg from inverted at 2.5 s)."""
    log = _pair_run({1: 15.0, 2: -15.0}, 5.0, roll_steering=False)
    assert np.min(np.abs(log["roll"])) < 90 * DEG
