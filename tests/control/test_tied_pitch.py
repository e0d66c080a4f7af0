"""The plant linearized about an inverted trim, and the LQG that flies the pitch-tied pairs."""

import math

import numpy as np
import pytest

from xauv_mj import tasks
from xauv_mj.control.paper.trajectory import Sinusoid
from xauv_mj.control.six_dof.inverted_flight import InvertedFlightPolicy, inverted_launch
from xauv_mj.control.six_dof.lateral import ROLL_INERTIA, ROLL_STIFFNESS
from xauv_mj.control.six_dof.tied_pitch import DT, TiedPitchPolicy, TrimTable, lqr_gain, pitch_tied
from xauv_mj.experiments import simulate as runner
from xauv_mj.tasks import mujoco_6dof
from xauv_mj.tasks.common import make_environment
from xauv_mj.tasks.scenarios import Scenario
from xauv_mj.vehicle import linearization
from xauv_mj.vehicle.trim import TrimSolver

DEG = math.pi / 180
PAIR = {1: 15 * DEG, 4: -15 * DEG}


@pytest.fixture(scope="module")
def plant():
    trim = TrimSolver().solve(PAIR, 1.0, branch="inverted")
    return trim, *linearization.linearize(trim, PAIR)


def test_the_inverted_trim_has_three_unstable_modes_each_reachable_from_the_two_free_fins(plant):
    """Fins 1:+15 4:-15 deg, inverted trim at 1 m/s. Measured: roll 4.865 1/s, pitch-heave 1.148,
    sway-yaw 0.639; the fastest is the hydrostatic roll sqrt(W z_g / J_x) = 4.87 (within 1 %: the
    trim's pitch and the fins' damping move it). PBH [A - z I, B_fins] has full rank 11 at each,
    least singular value 3.8e-3 to 9.8e-3 (stated bound 1e-3: well away from 0, which would mean
    the mode cannot be reached); the stuck fins' columns are zero."""
    _, A, B = plant
    fins = B[:, 1:]
    np.testing.assert_array_equal(fins[:, [0, 3]], 0.0)
    modes = linearization.unstable_modes(A, fins, DT)
    assert len(modes) == 3
    assert modes[0][0] == pytest.approx(math.sqrt(ROLL_STIFFNESS / ROLL_INERTIA), rel=0.01)
    for rate, rank, margin in modes:
        assert rank == 11 and margin > 1e-3, (rate, rank, margin)


def test_the_lqr_on_the_two_free_fins_stabilizes_the_linear_model(plant):
    """Every closed-loop eigenvalue of A - B K inside the unit circle (the x-free model has no
    neutral mode left: depth, heading and lateral offset are in the state)."""
    _, A, B = plant
    K = lqr_gain(A, B[:, [2, 3]])
    assert np.abs(np.linalg.eigvals(A - B[:, [2, 3]] @ K)).max() < 1.0


def test_pitch_tied_sets_and_bad_input():
    assert pitch_tied({1: 0.1, 4: -0.1}) and pitch_tied({2: -0.1, 3: 0.1})
    assert not pitch_tied({1: 0.1, 2: -0.1}) and not pitch_tied({1: 0.1}) and not pitch_tied({1: 0.1, 3: 0.1})
    with pytest.raises(ValueError, match="tie the pitch"):
        TiedPitchPolicy(scenario=Scenario("p", "p", stuck_fins=((1, 0.2), (2, -0.2))))
    with pytest.raises(ValueError, match="free"):
        TiedPitchPolicy.for_environment(tasks.load("mujoco", "case5"))


def test_the_trim_table_unwraps_the_roll_across_pi():
    """Fins 2:-30 3:+15 deg: the inverted trims' rolls straddle +-180 deg (178.9 to 181.0 deg over
    the sinusoid's path angles); interpolated raw the reference swung through 0 and the vehicle
    fell back at 23 s. Unwrapped, the table's rolls are one continuous branch (spread measured
    2.1 deg; bound 5 deg) and every interpolated roll stays within it."""
    table = TrimTable({2: -30 * DEG, 3: 15 * DEG}, 1.0, Sinusoid(), TrimSolver())
    rolls = table.table[:, 0]
    assert rolls.min() < math.pi < rolls.max() and np.ptp(rolls) < 5 * DEG
    for t in np.arange(0.0, 63.0, 1.0):
        assert rolls.min() - 1e-9 <= table.at(t)[0] <= rolls.max() + 1e-9


def _pair_env(time_limit):
    stuck = tuple(sorted(PAIR.items()))
    scenario, roll = inverted_launch(Scenario("pair", "pair", stuck_fins=stuck, time_limit=time_limit), 1.0)
    return make_environment(scenario, mujoco_6dof.make_physics, free=True, random=0, initial_roll=roll)


def test_the_lqg_flies_the_pitch_tied_pair_inverted_within_the_pair_target():
    """Fins 1:+15 4:-15 deg over 60 s: stays inverted (|roll| > 170 deg) and over 50-60 s tracks
    within the issue's 5 cm pair target (measured over 50-100 s: 2.33 cm mean, 0.77 cm lateral;
    over 600 s 2.51 cm at 50-150 s, 2.47 cm at 450-600 s, docs/six_dof.md)."""
    env = _pair_env(60.0)
    log = runner.run_episode(env, TiedPitchPolicy.for_environment(env))
    assert np.min(np.abs(log["roll"])) > 170 * DEG
    steady = log["t"] >= 50.0 - 1e-9
    error = np.sqrt(log["e_x"] ** 2 + log["e_z"] ** 2 + log["y"] ** 2)[steady]
    assert error.mean() < 0.05
    assert np.abs(log["y"][steady]).max() < 0.02  # measured 0.77 cm over 50-100 s


def test_the_decoupled_laws_lose_the_same_pair():
    """The diagnosis the LQG answers: the paper's pitch law, the roll hold and the three-axis
    allocator, one axis each, lose it within 10 s (measured: the pitch first, after 4.2-8.6 s)."""
    env = _pair_env(10.0)
    log = runner.run_episode(env, InvertedFlightPolicy.for_environment(env))
    assert np.min(np.abs(log["roll"])) < 90 * DEG
