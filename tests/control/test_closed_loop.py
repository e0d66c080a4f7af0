"""Closed loop on the paper's 3-DOF plant: Section 4.2 (nominal), 4.3 (cases 1-3), 4.4 (cases 4-8).

Position error = Euclidean distance from (x, z) to (x_d(t), z_d(t)); steady state is t >= 50 s.
Each 150 s run is 7500 control steps at dt = 0.02 s (about 0.8 s of wall time); runs are
shared through module-scoped fixtures.
"""

import math

import numpy as np
import pytest

from xauv_mj.control.controllers import ControlOptions, make_controller
from xauv_mj.control.trajectory import DepthChange
from xauv_mj.experiments.closed_loop import run_paper_closed_loop, steady_state_stats
from xauv_mj.vehicle.disturbances import disturbance_case

DEG = math.pi / 180.0
CM = 0.01

STUCK_CASES = {
    "4": ({1: 0.0}, 0.5),
    "5": ({1: 10 * DEG}, 0.5),
    "6": ({1: 20 * DEG}, 0.5),
    "7": ({1: 30 * DEG}, 0.5),
    "8-xi0.5": ({1: 0.0, 2: 0.0}, 0.5),
    "8-xi1": ({1: 0.0, 2: 0.0}, 1.0),
}


def _run(name="proposed", *, dist=0, stuck=None, xi=0.5, options=ControlOptions(), dt=0.02):
    c = make_controller(name, xi=xi, stuck_fins=stuck, options=options, dt=dt)
    log = run_paper_closed_loop(c, disturbance=disturbance_case(dist), stuck_fins=stuck, dt=dt)
    return c, log


@pytest.fixture(scope="module")
def nominal():
    return {name: _run(name) for name in ("proposed", "pid", "smc")}


@pytest.fixture(scope="module")
def stats(nominal):
    return {name: steady_state_stats(log) for name, (_, log) in nominal.items()}


def test_proposed_tracks_within_a_centimetre(stats):
    s = stats["proposed"]
    # measured: AVE 0.70 cm, MAX 1.91 cm (the max is the tail of the transient at t = 50 s)
    assert s.ave <= 1.0 * CM
    assert s.max <= 3.0 * CM
    assert s.stdev < s.ave


def test_actuator_limits_hold_throughout(nominal):
    for name, (_c, log) in nominal.items():
        assert np.all(np.abs(log.commands[:, 0]) <= 6.48), name
        assert np.all(np.abs(log.commands[:, 1:]) <= 30 * DEG), name
        assert np.all(np.isfinite(log.commands)), name
    # the transient really saturates the thrust (so the limit is exercised, not idle)
    c, log = nominal["proposed"]
    assert np.sum(np.abs(log.diagnostics["thrust_unsat"]) > 6.48) > 100


def test_velocity_estimates_after_50_s(nominal):
    for name, (_c, log) in nominal.items():
        late = log.t >= 50.0
        eu = np.abs(log.diagnostics["u_hat"] - log.states[:, 3])[late].max()
        ew = np.abs(log.diagnostics["w_hat"] - log.states[:, 4])[late].max()
        # requirement: 1 cm/s; proposed measures 0.4 / 0.6 mm/s
        assert eu < 0.01 and ew < 0.01, (name, eu, ew)


def test_pid_is_worse_than_proposed_and_smc_is_reported(stats):
    p, pid, smc = stats["proposed"], stats["pid"], stats["smc"]
    print(
        f"\nsteady state (t >= 50 s) AVE/MAX/STDEV cm: proposed {p.ave / CM:.3f}/{p.max / CM:.3f}/{p.stdev / CM:.3f}"
        f"  pid {pid.ave / CM:.3f}/{pid.max / CM:.3f}/{pid.stdev / CM:.3f}  smc {smc.ave / CM:.3f}/{smc.max / CM:.3f}/{smc.stdev / CM:.3f}"
    )
    assert pid.ave > p.ave
    # PID's surge loop has no feed-forward: drag 1.62 N / kp 25 = 6.5 cm/s slip, x_e ~ 13 cm
    assert pid.ave > 10 * CM
    # SMC tracks too (measured AVE 0.84 cm, MAX 1.03 cm); its order against the proposed one is
    # reported, not asserted (docs/errata_control.md)
    assert smc.ave < 2 * CM


def test_allocator_never_fell_back(nominal):
    for name, (_c, log) in nominal.items():
        assert np.all(log.diagnostics["alloc_status"] == 0.0), name


@pytest.fixture(scope="module")
def disturbed():
    return {case: _run(dist=case)[1] for case in (1, 2, 3)}


@pytest.mark.parametrize("case", [1, 2, 3])
def test_disturbance_cases_track(disturbed, case):
    s = steady_state_stats(disturbed[case])
    assert s.ave <= 2 * CM, (case, s)  # measured 0.56, 0.74, 0.79 cm


def test_disturbance_observers_in_closed_loop(disturbed):
    """Case 1 (Figs. 13-15): d_hat follows d_u, d_w, d_q (amplitude 0.02) after 50 s.

    Measured max errors 0.5e-3, 1.2e-3, 1.9e-3. The lag of (43), A omega / k, is 0.4e-3 (d_u, d_w)
    and 0.8e-3 (d_q); the rest is what the ESO errors put into f(u_hat, w_hat, q), which the DOB
    sees as disturbance too (for d_q up to 1.5e-3).
    """
    log = disturbed[1]
    late = log.t >= 50.0
    d = np.array([disturbance_case(1)(t, *s[3:]) for t, s in zip(log.t, log.states)])
    for i, key in enumerate(("d_u_hat", "d_w_hat", "d_q_hat")):
        err = np.abs(log.diagnostics[key] - d[:, i])[late].max()
        assert err < 2.5e-3, (key, err)


@pytest.fixture(scope="module")
def stuck_runs():
    return {k: _run(stuck=stuck, xi=xi) for k, (stuck, xi) in STUCK_CASES.items()}


@pytest.mark.parametrize("case", list(STUCK_CASES))
def test_stuck_fin_cases_track(stuck_runs, case):
    c, log = stuck_runs[case]
    stuck, xi = STUCK_CASES[case]
    s = steady_state_stats(log)
    assert s.ave <= 2 * CM, (case, s)  # measured 0.65-0.72 cm
    for fin, angle in stuck.items():
        assert np.all(log.applied_fins[:, fin - 1] == angle)  # the plant's fault
        assert np.all(log.commands[:, fin] == angle)  # the allocator commands it exactly too
    assert np.all(np.abs(log.commands[:, 1:]) <= 30 * DEG)


def test_printed_f_is_the_one_that_tracks():
    """Erratum 5: with Section 4.1's gains the corrected cross term makes the loop oscillate."""
    _, log = _run(options=ControlOptions(f_los="corrected"))
    s = steady_state_stats(log)
    assert s.ave > 1.0  # measured AVE 4.2 m: it never settles (pitch and thrust saturate)


def test_conditional_surge_integral_removes_the_windup_offset(stats):
    """The steady 6 mm along-track offset is surge-surface windup from the start-up saturation."""
    _, log = _run(options=ControlOptions(surge_integral="conditional"))
    s = steady_state_stats(log)
    assert s.ave < 0.5 * stats["proposed"].ave  # measured 0.26 cm against 0.70 cm


def test_result_does_not_depend_on_the_control_step(stats):
    """Erratum 11: halving dt changes the steady-state mean by < 0.05 cm (measured 0.0002 cm)."""
    _, log = _run(dt=0.01)
    assert abs(steady_state_stats(log).ave - stats["proposed"].ave) < 0.05 * CM


def test_library_works_on_another_trajectory():
    c = make_controller("proposed", trajectory=DepthChange(z0=10.0, z1=15.0, t0=20.0, duration=40.0))
    log = run_paper_closed_loop(c, state0=(0.0, 10.0, 0.0, 1.0, 0.0, 0.0), t_final=100.0)
    assert log.position_error.max() < 0.15  # measured 0.10 m during the 5 m depth change
    assert steady_state_stats(log, t_start=80.0).ave < 0.5 * CM


def test_bad_closed_loop_inputs():
    c = make_controller("proposed")
    with pytest.raises(ValueError, match="state0"):
        run_paper_closed_loop(c, state0=(0, 7, 0, float("nan"), 0, 0), t_final=1.0)
    with pytest.raises(ValueError, match="index"):
        run_paper_closed_loop(c, stuck_fins={9: 0.0}, t_final=1.0)
    log = run_paper_closed_loop(c, t_final=10.0)
    with pytest.raises(ValueError, match="t_start"):
        steady_state_stats(log, t_start=50.0)
