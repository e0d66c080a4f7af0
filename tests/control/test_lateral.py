"""Horizontal-plane and roll hold for the 6-DOF plant, an extension beyond the paper: gains, signs,
loop poles, policy wiring, and closed-loop runs on the 6-DOF MuJoCo plant with and without it."""

import dataclasses
import math

import numpy as np
import pytest
from observation_spy import Recording, Step

from xauv_mj import tasks
from xauv_mj.control.policy import ControllerPolicy
from xauv_mj.control.six_dof.lateral import (
    ROLL_INERTIA,
    ROLL_STIFFNESS,
    YAW_INERTIA,
    LateralGains,
    LateralHold,
    design_gains,
)
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.simulate import simulate
from xauv_mj.tasks.scenarios import SCENARIOS

_DEG = math.pi / 180.0
# what the hold may read: the paper's measurements plus y, heading, roll and the gyro rates p, r
_ALLOWED = {
    "time",
    "position",
    "pitch",
    "pitch_rate",
    "fin_angles",
    "lateral",
    "heading",
    "roll",
    "roll_rate",
    "yaw_rate",
}


def test_default_gains_are_the_stated_design():
    g = LateralGains()
    assert g == LateralGains(**design_gains())
    assert design_gains(omega_psi=2.0)["k_psi"] == pytest.approx(4.0 * g.k_psi, rel=1e-15)
    with pytest.raises(ValueError, match="omega_psi"):
        design_gains(omega_psi=0.0)
    w = 1.0
    assert pytest.approx(3.45 + 4.88) == YAW_INERTIA and pytest.approx(0.177 + 0.0704) == ROLL_INERTIA
    assert pytest.approx(299.0 * 0.0196) == ROLL_STIFFNESS
    # triple pole at -omega: J s^3 + k_r s^2 + k_psi s + k_ipsi = J (s + omega)^3
    np.testing.assert_allclose(
        np.array([1.0, g.k_r, g.k_psi, g.k_ipsi]) / np.array([1.0, YAW_INERTIA, YAW_INERTIA, YAW_INERTIA]),
        np.poly([-w, -w, -w]),
        rtol=1e-12,
    )
    # roll: J s^2 + k_p s + W z_g has damping ratio 0.7
    assert g.k_p / (2.0 * math.sqrt(ROLL_STIFFNESS * ROLL_INERTIA)) == pytest.approx(0.7)
    with pytest.raises(ValueError, match="k_r"):
        LateralGains(k_r=-1.0)
    with pytest.raises(ValueError, match="lateral_lookahead"):
        LateralGains(lateral_lookahead=0.0)


def test_signs_of_guidance_and_laws():
    h = LateralHold()
    g = h.gains
    # starboard of the plane (y > 0): steer to port (psi_d < 0, LOS psi_d = -atan(y / Delta_h)),
    # so the yaw moment turns the nose to port (N < 0; z down, yaw positive to starboard)
    K, N = h.step(0.0, 1.5, 0.0, 0.0, 0.0, 0.0)
    assert h.psi_d == pytest.approx(-math.atan(1.5 / g.lateral_lookahead)) and N < 0.0 and K == 0.0
    h.reset(0.0)
    K, N = h.step(0.0, 0.0, 0.2, 0.1, 0.3, 0.05)  # nose right, rolled starboard-down, rates positive
    assert pytest.approx(-g.k_psi * 0.2 - g.k_r * 0.05) == N
    assert pytest.approx(-g.k_phi * 0.1 - g.k_p * 0.3) == K
    # the heading error wraps to [-pi, pi): 181 deg is -179 deg, 360.1 deg is 0.1 deg
    for a, b in ((181.0, -179.0), (360.1, 0.1)):
        h.reset(0.0)
        _, N1 = h.step(0.0, 0.0, math.radians(a), 0.0, 0.0, 0.0)
        assert pytest.approx(-g.k_psi * math.radians(b)) == N1
    with pytest.raises(ValueError, match="finite"):
        h.step(1.0, math.nan, 0.0, 0.0, 0.0, 0.0)


def test_integrals_are_clamped():
    h = LateralHold()
    g = h.gains
    for k in range(2000):  # a constant 0.5 rad heading error and 0.2 rad roll for 40 s
        K, N = h.step(0.02 * k, 0.0, 0.5, 0.2, 0.0, 0.0)
    assert g.k_ipsi * h.I_psi == pytest.approx(g.yaw_integral_max)
    assert g.k_iphi * h.I_phi == pytest.approx(g.roll_integral_max)
    assert pytest.approx(-g.k_psi * 0.5 - g.yaw_integral_max) == N


def test_initial_demands_start_the_integrals_at_every_reset():
    """At zero errors the first demands are the given moments; beyond a clamp they stop at it;
    with no integral gain a nonzero one is refused."""
    h = LateralHold()
    h.set_initial_demands(0.2, -0.1)
    for _ in range(2):  # a second reset starts there again
        h.reset(0.0)
        assert h.step(0.0, 0.0, 0.0, 0.0, 0.0, 0.0) == pytest.approx((0.2, -0.1), abs=1e-12)
    h.set_initial_demands(5.0, 0.0)
    h.reset(0.0)
    assert h.step(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)[0] == pytest.approx(h.gains.roll_integral_max)
    with pytest.raises(ValueError, match="initial roll moment of 0.2 N m needs its integral gain"):
        LateralHold(dataclasses.replace(LateralGains(), k_iphi=0.0)).set_initial_demands(0.2, 0.0)


def test_yaw_loop_follows_the_design_model():
    # J psi'' = N_d with the hold, from psi(0) = psi0, r(0) = 0, no integral: the triple pole at
    # -omega = -1 rad/s gives psi(t) = psi0 e^-t (1 + t - t^2) (the integral forces one undershoot
    # of 25 % near t = 3.2 s, since the error's area must return to zero).
    h = LateralHold(dataclasses.replace(LateralGains(), yaw_integral_max=1e3))  # clamp out of the way
    psi0, dt = 0.3, 0.002
    psi, r = psi0, 0.0
    worst = 0.0
    for k in range(int(12.0 / dt) + 1):
        t = k * dt
        worst = max(worst, abs(psi - psi0 * math.exp(-t) * (1.0 + t - t * t)))
        _, N = h.step(t, 0.0, psi, 0.0, 0.0, r)
        r += dt * N / YAW_INERTIA  # symplectic Euler of the rigid yaw axis
        psi += dt * r
    # first-order discretisation: measured 3.6e-4 rad at dt = 2 ms, halving with dt
    assert worst < 1e-3
    assert psi == pytest.approx(psi0 * math.exp(-12.0) * (1.0 + 12.0 - 144.0), abs=1e-5)


def test_policy_modes_and_what_the_hold_reads():
    env = tasks.load("mujoco-6dof", "nominal", task_kwargs=dict(time_limit=1.0, observe_velocities=True))
    policy = ControllerPolicy.for_environment(env)
    assert policy.lateral_hold is not None and policy.allocator is not None
    ts = env.reset()
    for _ in range(5):
        rec = Recording(ts.observation)
        action = policy(Step(ts, rec))
        assert rec.read <= _ALLOWED, rec.read - _ALLOWED  # never the linear velocities
        assert np.all(np.isfinite(action))
        ts = env.step(action)
    d = policy.diagnostics()
    assert {"psi_d", "K_d", "N_d", "tau_qd"} <= set(d)
    planar = tasks.load("mujoco", "nominal", task_kwargs=dict(time_limit=1.0))
    assert ControllerPolicy.for_environment(planar).lateral_hold is None
    assert ControllerPolicy.for_environment(env, lateral_hold=False).lateral_hold is None
    with pytest.raises(ValueError, match="free"):
        ControllerPolicy.for_environment(planar, lateral_hold=True)
    with pytest.raises(ValueError, match="lateral_hold"):
        ControllerPolicy.for_environment(env, lateral_hold="yaw")


def _run(task, lateral_hold, time_limit=None):
    kwargs = {"lateral_hold": lateral_hold}
    log = simulate(Episode(task, "mujoco-6dof", "proposed", duration=time_limit, policy_options=kwargs)).log
    ss = log["t"] >= SCENARIOS[task].steady_state_start
    return log, log, ss


def _deg(a):
    return float(np.degrees(np.max(np.abs(a))))


def test_six_dof_nominal_tracks_with_the_hold():
    r, log, ss = _run("nominal", True)
    # Measured 6.9 mm AVE, 18.7 mm MAX; bounds about 2x, since the plant is still being tuned.
    assert r.statistics()["AVE"] <= 0.015 and r.statistics()["MAX"] <= 0.045
    # Heading: measured 2.4 deg at most (start: fins saturated by the pitch demand at u = 0.1-0.7 m/s),
    # 0.01 deg after 50 s; lateral deviation 85 mm at most, 1 mm after 50 s.
    assert _deg(log["yaw"]) <= 5.0 and _deg(log["yaw"][ss]) <= 1.0
    assert np.max(np.abs(log["y"])) <= 0.2 and np.max(np.abs(log["y"][ss])) <= 0.02
    # Roll: measured 10.4 deg during the start (full thrust's 0.54 N m propeller torque against a
    # roll authority of 0.83 u^2 N m/rad), 0.4 deg after 50 s.
    assert _deg(log["roll"]) <= 20.0 and _deg(log["roll"][ss]) <= 1.0


def test_six_dof_nominal_drifts_without_the_hold():
    # The paper's controller alone: nothing opposes roll and yaw moments; measured -56 deg of
    # heading by 15 s and 180 deg later. This is why the hold exists.
    r, log, _ = _run("nominal", False, time_limit=20.0)
    assert _deg(log["yaw"]) > 20.0


def test_six_dof_stuck_fin_case5_excursions_are_bounded():
    # Fin 1 stuck at +10 deg adds (K, M, N) = u^2 (-0.072, -0.38, -0.38) N m. Measured with the
    # hold: yaw 3.3 deg, roll 12.0 deg (start), 4.4 deg after 50 s, |y| 0.12 m. (Without it: 180 deg
    # of yaw, 27 deg of roll.) Depth is not held: with the yaw moment balanced the three free fins
    # reach at most 1.52 u^2 N m of pitch moment (a linear programme; fins at -10, -30, +30 deg),
    # less than the 1.80 N m trim of planar case 5 (fins 2-4 at 19.2 deg), so the allocator's
    # yaw-first priority gives up depth (AVE 7.5 m, deeper than the reference).
    r, log, ss = _run("case5", True)
    assert _deg(log["yaw"]) <= 6.0 and _deg(log["roll"]) <= 20.0 and _deg(log["roll"][ss]) <= 8.0
    assert np.max(np.abs(log["y"])) <= 0.3
    assert np.all(log["fins"][:, 0] == pytest.approx(10.0 * _DEG, abs=1e-9))


def test_six_dof_two_stuck_fins_case8_tracks_with_the_hold():
    # Fins 1 and 2 stuck at 0: yaw and roll share delta_3 + delta_4. Measured 6.5 mm AVE, yaw
    # 2.1 deg, roll 12.2 deg (start) and 2.8 deg after 50 s; bounds about 2x (1.6x on the start roll).
    r, log, ss = _run("case8", True)
    assert r.statistics()["AVE"] <= 0.015
    assert _deg(log["yaw"]) <= 5.0 and _deg(log["roll"]) <= 20.0 and _deg(log["roll"][ss]) <= 6.0


def test_integral_los_removes_the_cross_current_offset_of_the_plain_los():
    # Crossing a 0.3 m/s current at 1 m/s over ground needs a crab of atan(0.3); the plain LOS
    # gets it only from a steady deviation y = Delta_h tan(crab) = 6 m x 0.3 = 1.8 m, the integral
    # LOS at y = 0 (lateral.py). 100 s: both have settled after 50 s (docs/real_conditions.md).
    def lateral(sigma):
        episode = Episode(
            "cross_current", "mujoco-6dof", "proposed", duration=100.0, policy_options={"ilos_gain": sigma}
        )
        log = simulate(episode).log
        return np.abs(log["y"][log["t"] >= 50.0])

    plain, integral = lateral(0.0), lateral(1.0)
    assert plain.mean() == pytest.approx(6.0 * 0.3, rel=0.01)  # the settled offset, to 1 %
    assert integral.mean() < 0.02 and integral.max() < 0.10  # measured 0.5 cm and 4.3 cm over 150 s
