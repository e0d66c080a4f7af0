"""The trim-scheduled 6-DOF controller: references, the trim-centred allocator, closed loops."""

import math

import numpy as np
import pytest

from xauv_mj.control.paper.allocation import ThreeAxisFinAllocator
from xauv_mj.control.paper.trajectory import Sinusoid
from xauv_mj.control.policy import ControllerPolicy
from xauv_mj.control.six_dof.lateral import LateralHold
from xauv_mj.control.six_dof.speed_bursts import SpeedBursts, speed_burst_policy
from xauv_mj.control.six_dof.trim_references import TrimCentredAllocator, trim_references
from xauv_mj.experiments import simulate as runner
from xauv_mj.tasks import mujoco_6dof
from xauv_mj.tasks.common import make_environment
from xauv_mj.tasks.scenarios import SCENARIOS, Scenario
from xauv_mj.vehicle.trim import solve_trim

DEG = math.pi / 180


def test_references_are_the_trims_roll_crab_and_fins():
    refs = trim_references({2: 30 * DEG}, 1.0)
    trim = solve_trim({2: 30 * DEG}, 1.0)
    assert refs.feasible
    assert (refs.roll, refs.heading, refs.fins) == (trim.roll, trim.heading, trim.fins)


def test_without_a_trim_the_references_stay_level_and_say_why():
    refs = trim_references({1: 10 * DEG}, 1.0)
    assert not refs.feasible
    assert (refs.roll, refs.heading, refs.fins) == (0.0, 0.0, None)
    assert "fin limit binds" in refs.summary


def test_lateral_hold_references_shift_the_roll_and_heading_errors():
    """With references (phi_r, psi_o) the demands are today's at (phi - phi_r, psi - psi_o)."""
    plain, shifted = LateralHold(), LateralHold()
    shifted.set_references(0.05, -0.02)
    for t in (0.0, 0.02, 0.04):
        today = plain.step(t, 0.3, 0.1 + 0.02, 0.07 - 0.05, 0.01, -0.02)
        referenced = shifted.step(t, 0.3, 0.1, 0.07, 0.01, -0.02)
        assert referenced == pytest.approx(today, abs=1e-12)
    with pytest.raises(ValueError, match="roll reference"):
        shifted.set_references(math.nan, 0.0)


def test_trim_centred_allocator_returns_the_trim_fins_for_the_trim_moments():
    """At the trim's own moments the plain allocator's effort term pulls the fins off the trim;
    centred on it, the QP's minimum is the trim itself (to the solver's 1e-7 rad)."""
    trim = solve_trim({2: 30 * DEG}, 1.0)
    kwargs = dict(xi=0.5, stuck_fins={2: 30 * DEG})
    plain = ThreeAxisFinAllocator(**kwargs)
    centred = TrimCentredAllocator(trim.fins, **kwargs)
    tau = plain.B @ np.array(trim.fins)  # the moments per u^2 of the trim fins, u = 1
    fins_c, _ = centred.allocate(tau, 1.0)
    fins_p, _ = plain.allocate(tau, 1.0)
    np.testing.assert_allclose(fins_c, trim.fins, atol=1e-7)
    assert np.max(np.abs(fins_p - trim.fins)) > 0.1 * DEG  # measured 0.27 deg
    with pytest.raises(ValueError, match="trim_fins"):
        TrimCentredAllocator([0.0, 0.0, math.nan, 0.0])


def test_trim_schedule_needs_the_lateral_hold():
    with pytest.raises(ValueError, match="trim_schedule"):
        ControllerPolicy(scenario=SCENARIOS["case5"], trim_schedule=True)


def _run(stuck, speed, time_limit=70.0):
    """Mean of sqrt(e_x^2 + e_z^2 + y^2) and max |y| over t >= 50 s on the 6-DOF plant."""
    scenario = Scenario("t", "t", stuck_fins=tuple(sorted(stuck.items())), time_limit=time_limit)
    env = make_environment(
        scenario, mujoco_6dof.make_physics, free=True, random=0, trajectory=Sinusoid(speed=speed)
    )
    policy = ControllerPolicy.for_environment(env, "proposed", trim_schedule=True)
    log = runner.run_episode(env, policy)
    sel = log["t"] >= 50.0
    error = np.sqrt(log["e_x"] ** 2 + log["e_z"] ** 2 + log["y"] ** 2)
    return float(error[sel].mean()), float(np.abs(log["y"][sel]).max())


def test_case5_flown_at_1_5_m_per_s_meets_the_single_fin_target():
    """Case 5 has no trim at 1 m/s (fin 3 needs 35.2 deg); on the same sinusoid at 1.5 m/s it has
    one with 6.3 deg of margin, and the controller tracks it: <= 2 cm mean, <= 20 cm lateral (the
    issue's targets; measured 1.4 cm and 0.7 cm over 50-150 s, this 70 s run is shorter)."""
    mean, lateral = _run({1: 10 * DEG}, 1.5)
    assert mean <= 0.02
    assert lateral <= 0.20


def test_a_pair_with_a_trim_meets_the_pair_target():
    """Fins 1 and 2 stuck at -15 and +15 deg: a trim with 19.7 deg of margin at 1 m/s; target
    <= 5 cm (measured 0.8 cm over 50-100 s)."""
    assert solve_trim({1: -15 * DEG, 2: 15 * DEG}, 1.0).feasible
    mean, _ = _run({1: -15 * DEG, 2: 15 * DEG}, 1.0)
    assert mean <= 0.05


def test_without_a_fault_the_trim_schedule_is_todays_hold():
    """Fault-free, the schedule changes nothing (case 2: today 0.79 cm, trim references 0.90 cm)."""
    policy = ControllerPolicy(scenario=SCENARIOS["nominal"], free=True, trim_schedule=True)
    assert policy.trim_references is None
    assert type(policy.allocator) is ThreeAxisFinAllocator
    assert (policy.lateral_hold.roll_ref, policy.lateral_hold.heading_offset) == (0.0, 0.0)
    faulty = ControllerPolicy(scenario=SCENARIOS["case4"], free=True, trim_schedule=True)
    assert isinstance(faulty.allocator, TrimCentredAllocator)


def test_speed_bursts_keep_the_paths_mean_progress_and_depth():
    """x_b = x_d + (dU / Omega) sin(Omega t): after a whole period the burst is back on the path,
    its speed swings U +- dU, and its depth and derivatives are the path's (exact arithmetic, so
    1e-12)."""
    path = Sinusoid()
    burst = SpeedBursts(path, delta_speed=0.4, period=20.0)
    for t in (0.0, 7.3, 20.0, 55.0):
        x, z, xd, zd, xdd, zdd = burst.derivatives(t)
        px, pz, pxd, pzd, _, pzdd = path.derivatives(t)
        assert (z, zd, zdd) == pytest.approx((pz, pzd, pzdd), abs=1e-12)
        w = 2 * math.pi / 20.0
        assert x - px == pytest.approx(0.4 / w * math.sin(w * t), abs=1e-12)
        assert xd - pxd == pytest.approx(0.4 * math.cos(w * t), abs=1e-12)
    assert burst.derivatives(20.0)[0] == pytest.approx(path.derivatives(20.0)[0], abs=1e-12)
    with pytest.raises(ValueError, match="period"):
        SpeedBursts(path, 0.4, 0.0)
    with pytest.raises(ValueError, match="delta_speed"):
        SpeedBursts(path, math.nan, 20.0)


def test_speed_bursts_cut_case5s_error_where_no_trim_exists():
    """Case 5 at the paper's 1 m/s has no trim; surging 1 +- 0.4 m/s every 20 s gives the fins the
    margin of the faster trims half the time. Measured over 50-100 s: 1.28 m mean against 4.95 m
    for the trim-scheduled controller on the plain path (docs/six_dof.md); the bound
    3 x below 4.95 m leaves room for the run's sensitivity to the burst's phase."""
    scenario = Scenario("t", "t", stuck_fins=((1, 10 * DEG),), time_limit=100.0)
    env = make_environment(scenario, mujoco_6dof.make_physics, free=True, random=0, trajectory=Sinusoid())
    log = runner.run_episode(env, speed_burst_policy(env, delta_speed=0.4, period=20.0))
    sel = log["t"] >= 50.0
    error = np.sqrt(log["e_x"] ** 2 + log["e_z"] ** 2 + log["y"] ** 2)
    assert error[sel].mean() <= 4.95 / 3
    assert np.abs(log["y"][sel]).max() <= 0.5  # the lateral hold still holds (measured 0.18 m)
