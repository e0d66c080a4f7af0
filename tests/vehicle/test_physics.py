"""AUVPhysics: exact added mass, statics and signs, fin modes, fins, robustness, bad input."""

import dataclasses
import math

import numpy as np
import pytest
from dm_control.rl import control
from dm_control.suite import base

from xauv_mj.errors import DivergenceError
from xauv_mj.vehicle import frames
from xauv_mj.vehicle.disturbances import case2
from xauv_mj.vehicle.hydrodynamics import body_loads, fin_wrench_matrix
from xauv_mj.vehicle.paper_model import f_q, f_u, f_w, fin_force_moment
from xauv_mj.vehicle.params import FinGeometry, LateralParams, VehicleParams
from xauv_mj.vehicle.physics import load_physics

P = VehicleParams()
L = LateralParams()
DEG = math.pi / 180


def _rigid_paper_matrix(mass, r_g, I_cb):
    """Fossen's rigid-body inertia about the CB, paper axes (u, v, w, p, q, r)."""
    x, y, z = r_g
    S = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.block([[mass * np.eye(3), -mass * S], [mass * S, I_cb]])


def _added_mass_6(paper_coupling):
    MA = np.zeros((6, 6))
    MA[np.diag_indices(6)] = [-P.X_udot, -L.Y_vdot, -P.Z_wdot, -L.K_pdot, -P.M_qdot, -L.N_rdot]
    MA[1, 5] = -L.Y_rdot
    MA[5, 1] = -L.N_vdot
    if paper_coupling:
        MA[0, 4] = MA[4, 0] = -P.m * P.z_g
    return MA


def _body_accel(ph, th, R):
    """Paper body-frame acceleration (udot, ..., rdot) of the last step from rest, with the
    attitude (theta or xmat) the step started from."""
    qacc = ph.data.qacc
    if ph.variant == "planar":
        c, s = math.cos(th), math.sin(th)
        return np.array([c * qacc[0] - s * qacc[1], 0.0, s * qacc[0] + c * qacc[1], 0.0, qacc[2], 0.0])
    return np.concatenate([frames.flip(R.T @ qacc[0:3]), frames.flip(qacc[3:6])])


def _push(ph, wrench_paper):
    """Apply a paper body-frame wrench (X, Y, Z, K, M, N) about the CB through xfrc_applied."""
    m, d = ph.model.ptr, ph.data.ptr
    hull = m.body("hull").id
    R = d.xmat[hull].reshape(3, 3)
    f = R @ np.array(frames.flip(wrench_paper[:3]))
    t = R @ np.array(frames.flip(wrench_paper[3:]))
    arm = d.xipos[hull] - d.xpos[hull]  # xfrc acts at the hull body's centre of mass
    d.xfrc_applied[hull, :3] = f
    d.xfrc_applied[hull, 3:] = t - np.cross(arm, f)


def _accel_response(variant, paper_coupling, wrench, set_state):
    """Body acceleration caused by ``wrench`` alone (difference of two identical steps)."""
    out = []
    for w in (np.zeros(6), np.asarray(wrench, float)):
        ph = load_physics(variant, ideal_fins=True, paper_coupling=paper_coupling)
        set_state(ph)
        _push(ph, w)
        th, R = float(ph.data.qpos[2]), ph.data.xmat[ph.model.body("hull").id].reshape(3, 3).copy()
        ph.step(1)
        out.append(_body_accel(ph, th, R))
    return out[1] - out[0]


def _pitched_planar(ph):
    ph.set_planar_state([0.0, 10.0, 0.5, 0.0, 0.0, 0.0])


def _rolled_free(ph):
    ph.set_planar_state([0.0, 10.0, 0.0, 0.0, 0.0, 0.0])
    ph.data.qpos[3:7] = frames.quat_from_paper_euler(0.4, 0.5, -0.3)
    ph.forward()


# Ideal fins (held rigid): the hull then carries the fins' full inertia, as Table 1's I_yy assumes.
# Accelerations are exact up to floating point; 1e-9 relative is the tolerance.
@pytest.mark.parametrize("axis, inertia", [(0, P.m - P.X_udot), (2, P.m - P.Z_wdot), (4, P.I_yy - P.M_qdot)])
def test_added_mass_planar_paper_coupling(axis, inertia):
    wrench = np.zeros(6)
    wrench[axis] = 7.0
    a = _accel_response("planar", True, wrench, _pitched_planar)
    expected = np.zeros(6)
    expected[axis] = 7.0 / inertia
    np.testing.assert_allclose(a, expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("axis", [0, 2, 4])
def test_added_mass_planar_physical(axis):
    """Physical default: a = (M_RB + M_A)^-1 F with the rigid m z_g couplings, 3x3 (u, w, q)."""
    wrench = np.zeros(6)
    wrench[axis] = 7.0
    a = _accel_response("planar", False, wrench, _pitched_planar)
    idx = [0, 2, 4]
    M = (_rigid_paper_matrix(P.m, (0, 0, P.z_g), np.diag([L.I_xx, P.I_yy, L.I_zz])) + _added_mass_6(False))[
        np.ix_(idx, idx)
    ]
    expected = np.zeros(6)
    expected[idx] = np.linalg.solve(M, wrench[idx])
    np.testing.assert_allclose(a, expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("paper_coupling", [False, True])
@pytest.mark.parametrize("axis", range(6))
def test_added_mass_free(axis, paper_coupling):
    """Free: a = (M_RB + M_A)^-1 F along each body axis at a rolled, pitched, yawed attitude."""
    wrench = np.zeros(6)
    wrench[axis] = 5.0
    a = _accel_response("free", paper_coupling, wrench, _rolled_free)
    M = _rigid_paper_matrix(P.m, (0, 0, P.z_g), np.diag([L.I_xx, P.I_yy, L.I_zz])) + _added_mass_6(
        paper_coupling
    )
    np.testing.assert_allclose(a, np.linalg.solve(M, wrench), rtol=1e-9, atol=1e-12)
    if paper_coupling and axis in (0, 2, 4):
        # Eq. (2)'s diagonal inertia: a = F / (m + m_added) along u, w and q.
        inertia = {0: P.m - P.X_udot, 2: P.m - P.Z_wdot, 4: P.I_yy - P.M_qdot}[axis]
        assert a[axis] == pytest.approx(5.0 / inertia, rel=1e-9)


def test_heave_dominated_manoeuvre_stays_stable():
    """1e5 steps of strongly forced heave; the heave added mass (35.5 kg) exceeds the rigid mass."""
    ph = load_physics("planar", disturbance=lambda t, u, w, q: (0.0, 0.6 * math.sin(1.5 * t), 0.0))
    ph.set_planar_state([0.0, 20.0, 0.0, 0.2, 1.5, 0.0])
    ph.set_control([0.0] * 5)
    w_max = 0.0
    for _ in range(100):
        ph.step(1000)
        w_max = max(w_max, abs(ph.body_velocity()[2]))
        assert np.all(np.isfinite(ph.data.qvel))
    assert ph.data.time == pytest.approx(500.0, abs=1e-6)
    # After the 1.5 m/s start decays, the forcing (amplitude 0.6 m/s^2 on m - Z_wdot = 66 kg)
    # drives heave at most to the quadratic-drag balance sqrt(66 * 0.6 / 131) = 0.55 m/s.
    assert abs(ph.body_velocity()[2]) < 0.6
    assert w_max < 1.5
    assert ph.data.warning.number.sum() == 0


def test_positive_buoyancy_ascends_at_zero_thrust():
    ph = load_physics("planar")
    ph.set_planar_state([0.0, 10.0, 0.0, 0.0, 0.0, 0.0])
    ph.step(1)
    # At rest and level: (m - Z_wdot) wdot = W - B < 0 exactly (no coupling at theta = 0, x_g = 0).
    assert ph.data.qacc[1] == pytest.approx((P.W - P.B) / (P.m - P.Z_wdot), rel=1e-12)
    ph.step(2000)
    assert ph.depth() < 10.0 - 1.0  # risen more than a metre in 10 s


def test_zg_gives_pitch_restoring_moment():
    theta = 0.2
    ph = load_physics("planar", paper_coupling=True, ideal_fins=True)
    ph.set_planar_state([0.0, 10.0, theta, 0.0, 0.0, 0.0])
    ph.step(1)
    # Eq. (2): (I_yy - M_qdot) qdot = -(z_g W - z_b B) sin(theta).
    assert ph.data.qacc[2] == pytest.approx(-(P.z_g * P.W - P.z_b * P.B) * math.sin(theta) / P.I_q, rel=1e-9)
    for variant in ("planar", "free"):
        ph = load_physics(variant)
        ph.set_planar_state([0.0, 10.0, -theta, 0.0, 0.0, 0.0])
        ph.step(200)
        assert ph.pitch_rate() > 0.0 and ph.pitch() > -theta, variant  # nose-down -> back up


def test_fin_wrench_matrix_modes():
    """docs/vehicle.md's table: (-,+,-,+) heave+pitch, (+,+,+,+) sway+yaw, (+,+,-,-) roll, (+,-,-,+) none."""
    G = fin_wrench_matrix(P, FinGeometry())
    np.testing.assert_allclose(G[2], P.Z_uud, rtol=1e-12)  # eq. (4) rows exactly
    np.testing.assert_allclose(G[4], P.M_uud, rtol=1e-12)
    np.testing.assert_allclose(G[1], [3.4083] * 4, rtol=1e-4)
    np.testing.assert_allclose(G[3], [-0.4145, -0.4145, 0.4145, 0.4145], rtol=1e-3)
    np.testing.assert_allclose(G[5], [-2.1744] * 4, rtol=1e-4)
    modes = {
        "pitch": ([-1, 1, -1, 1], {2, 4}),
        "yaw": ([1, 1, 1, 1], {1, 5}),
        "roll": ([1, 1, -1, -1], {3}),
        "drag": ([1, -1, -1, 1], set()),
    }
    for name, (pattern, nonzero) in modes.items():
        w = G @ np.asarray(pattern, float)
        for k in range(6):
            if k in nonzero:
                assert abs(w[k]) > 0.4, (name, k)
            else:
                assert abs(w[k]) < 1e-12, (name, k)


@pytest.mark.parametrize("ideal", [True, False])
def test_free_fin_modes(ideal):
    """Response after 0.5 s at 1.5 m/s, zero thrust, relative to undeflected fins."""
    out = {}
    for name, pattern in {
        "zero": [0, 0, 0, 0],
        "pitch": [-1, 1, -1, 1],
        "yaw": [1, 1, 1, 1],
        "roll": [1, 1, -1, -1],
        "drag": [1, -1, -1, 1],
    }.items():
        ph = load_physics("free", ideal_fins=ideal)
        ph.set_planar_state([0.0, 10.0, 0.0, 1.5, 0.0, 0.0])
        ph.set_control([0.0, *(0.1 * np.array(pattern, float))])
        ph.step(100)
        out[name] = ph.body_velocity()
    u, v, w, p, q, r = range(6)
    dp = out["pitch"] - out["zero"]
    assert dp[w] > 0.02 and dp[q] > 0.05  # heave down, nose up (Table 1's signs)
    assert np.all(np.abs(dp[[v, p, r]]) < 1e-9)
    dy = out["yaw"] - out["zero"]
    assert dy[v] > 0.02 and dy[r] < -0.05  # sway to starboard, nose to port
    assert abs(dy[w]) < 1e-3 and abs(dy[q]) < 1e-3
    dr = out["roll"] - out["zero"]
    assert dr[p] < -0.1 and abs(dr[p]) > 20 * max(abs(dr[v]), abs(dr[r]), abs(dr[w]), abs(dr[q]))
    dd = out["drag"] - out["zero"]
    # No net force or moment; what remains (< 1e-8) is the deflected fins' slightly changed
    # inertia tensor acting on the statics-driven pitching.
    np.testing.assert_allclose(dd, 0.0, atol=1e-7)


def test_stuck_fin_holds_and_couples_into_roll_and_yaw():
    ph = load_physics("free", stuck_fins={1: 0.2})
    ph.set_planar_state([0.0, 10.0, 0.0, 1.5, 0.0, 0.0])
    ph.set_control([0.0, 0.0, 0.0, 0.0, 0.0])
    ph.step(40)  # 0.2 s, a sixth of the roll period 2 pi sqrt((I_xx - K_pdot) / (z_g W)) = 1.3 s
    angles = ph.fin_angles()
    assert angles[0] == 0.2  # held exactly, whatever the command
    # The other servos hold their zero command; the hull's roll and yaw accelerations about
    # their hinge axes deflect them by the servo's compliance only (~1e-4 rad).
    np.testing.assert_allclose(angles[1:], 0.0, atol=1e-3)
    nu = ph.body_velocity()
    # Fin 1 alone (docs/vehicle.md's table): Y > 0, Z < 0, K, M, N < 0, so sway, roll and yaw appear.
    assert nu[1] > 0.002 and nu[3] < -0.05 and nu[5] < -0.01
    assert nu[2] < -0.01 and nu[4] < -0.01
    ph.set_stuck_fins({})
    ph.set_control([0.0, 0.1, 0.0, 0.0, 0.0])
    ph.step(200)
    assert ph.fin_angles()[0] == pytest.approx(0.1, abs=1e-3)


def test_ideal_fins_follow_clipped_commands():
    ph = load_physics("planar", ideal_fins=True)
    ph.set_planar_state([0.0, 10.0, 0.0, 1.0, 0.0, 0.0])
    ph.set_control([1.0, 0.1, -0.2, 1.0, -1.0])
    ph.step(1)
    np.testing.assert_allclose(ph.fin_angles(), [0.1, -0.2, 30 * DEG, -30 * DEG], atol=0)


def test_servo_fins_lag_then_settle():
    ph = load_physics("planar")
    ph.set_planar_state([0.0, 10.0, 0.0, 1.0, 0.0, 0.0])
    ph.set_control([0.0, 0.1, 0.1, 0.1, 0.1])
    ph.step(4)  # 0.02 s
    # A critically damped servo at omega_n = sqrt(kp / I) reaches 1 - (1 + w t) exp(-w t) of a step
    # (0.34 at 60 rad/s after 0.02 s); 0.005 rad covers zeta = 0.99 and the discrete 0.005 s step.
    # kp and the hinge inertia I (MuJoCo's dof_M0, the mass matrix diagonal) are the XML's.
    kp = ph.named.model.actuator_gainprm["fin1", 0]
    w_n = math.sqrt(kp / ph.model.dof_M0[ph.named.model.jnt_dofadr["fin1"]])
    expected = 0.1 * (1 - (1 + w_n * 0.02) * math.exp(-w_n * 0.02))
    np.testing.assert_allclose(ph.fin_angles(), expected, atol=5e-3)
    ph.step(100)  # 0.52 s
    np.testing.assert_allclose(ph.fin_angles(), 0.1, atol=1e-3)


def test_fin_lift_uses_measured_angle():
    """With a slow servo the heave force follows the fin, not the command (paper-frame Z)."""
    ph = load_physics("planar", paper_coupling=True)
    ph.set_planar_state([0.0, 10.0, 0.0, 1.0, 0.0, 0.0])
    ph.set_control([0.0, -0.2, 0.2, -0.2, 0.2])
    ph.step(1)
    # First step: fins still at 0 -> only the statics act on heave.
    assert ph.data.qacc[1] == pytest.approx((P.W - P.B) / P.m_w + P.Z_uw * 0.0, rel=1e-9)


def test_disturbance_forces_are_accelerations():
    d = (0.01, 0.02, 0.03)
    base_ = load_physics("planar", ideal_fins=True, paper_coupling=True)
    pushed = load_physics("planar", ideal_fins=True, paper_coupling=True, disturbance=lambda t, u, w, q: d)
    for ph in (base_, pushed):
        ph.set_planar_state([0.0, 10.0, 0.0, 0.0, 0.0, 0.0])
        ph.step(1)
    # D = d (m - X_udot) etc. give exactly d as accelerations with eq. (2)'s inertia.
    np.testing.assert_allclose(
        pushed.data.qacc[:3] - base_.data.qacc[:3], [d[0], -0.0 + d[1], d[2]], rtol=1e-9, atol=1e-15
    )
    assert pushed.disturbance_now() == d
    ph = load_physics("planar", disturbance=lambda t, u, w, q: (t, 0.0, 0.0))
    ph.step(3)
    assert ph.disturbance_now()[0] == pytest.approx(2 * ph.timestep(), abs=1e-15)  # last step's start time


@pytest.mark.parametrize(
    "variant, kwargs",
    [
        ("planar", {}),
        ("free", {}),
        ("planar", {"ideal_fins": True}),
        ("free", {"stuck_fins": {2: -0.3}}),
        ("planar", {"disturbance": case2}),
    ],
)
def test_random_controls_are_robust(variant, kwargs):
    """10 s of random controls within ctrlrange: finite state, no MuJoCo warning."""
    rng = np.random.default_rng(7)
    ph = load_physics(variant, **kwargs)
    lo, hi = ph.model.ptr.actuator_ctrlrange.T
    ph.set_planar_state([0.0, 10.0, 0.0, rng.uniform(0.0, 2.0), 0.0, 0.0])
    for _ in range(500):
        ph.set_control(rng.uniform(lo, hi))
        ph.step(4)
    assert ph.data.time == pytest.approx(10.0, abs=1e-9)
    assert np.all(np.isfinite(ph.data.qpos)) and np.all(np.isfinite(ph.data.qvel))
    assert ph.data.warning.number.sum() == 0
    assert np.all(np.abs(ph.fin_angles()) <= 30 * DEG + 1e-3)


def test_bad_input_names_the_value():
    with pytest.raises(ValueError, match="'sideways'"):
        load_physics("sideways")
    with pytest.raises(ValueError, match="5"):
        load_physics("planar", stuck_fins={5: 0.1})
    with pytest.raises(ValueError, match="0"):
        load_physics("planar", stuck_fins={0: 0.1})
    with pytest.raises(ValueError, match="0.6"):
        load_physics("planar", stuck_fins={1: 0.6})
    ph = load_physics("planar")
    with pytest.raises(ValueError, match="nan"):
        ph.set_control([float("nan"), 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="inf"):
        ph.set_control([1.0, 0.0, 0.0, float("inf"), 0.0])
    with pytest.raises(ValueError, match="shape"):
        ph.set_control([1.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="nan"):
        ph.set_control([0.0, 0.0, float("nan"), 0.0, 0.0])
    with pytest.raises(ValueError, match="nan"):
        ph.set_planar_state([0.0, 1.0, float("nan"), 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="7"):
        ph.set_stuck_fins({7: 0.0})
    with pytest.raises(ValueError, match="disturbance"):
        ph.set_disturbance(3.0)


def test_divergence_raises_physics_error_not_nan():
    for bad in (1e30, float("nan")):
        ph = load_physics("planar", disturbance=lambda t, u, w, q, bad=bad: (bad, bad, bad))
        ph.set_planar_state([0.0, 10.0, 0.0, 1.0, 0.0, 0.0])
        with pytest.raises(DivergenceError) as err:
            ph.step(10)
        assert isinstance(err.value, control.PhysicsError)


class _Hold(base.Task):
    """A minimal task: constant action, observation from the paper-frame read-outs."""

    def initialize_episode(self, physics):
        physics.set_planar_state([0.0, 10.0, 0.0, 1.0, 0.0, 0.0])

    def get_observation(self, physics):
        return {"state": physics.planar_state(), "fins": physics.fin_angles()}

    def get_reward(self, physics):
        return 0.0


def test_runs_under_dm_control_environment():
    ph = load_physics("planar", disturbance=case2)
    env = control.Environment(ph, _Hold(random=0), control_timestep=0.02, time_limit=1.0)
    ts = env.reset()
    assert ts.observation["state"][3] == pytest.approx(1.0, abs=1e-12)
    n = 0
    while not ts.last():
        ts = env.step(np.array([3.0, -0.1, 0.1, -0.1, 0.1]))
        n += 1
        assert np.all(np.isfinite(ts.observation["state"]))
    assert n == 50 and ph.data.time == pytest.approx(1.0, abs=1e-9)
    assert ph.disturbance_now() != (0.0, 0.0, 0.0)
    # Same episode again from reset: identical trajectory.
    first = ts.observation["state"].copy()
    ts = env.reset()
    while not ts.last():
        ts = env.step(np.array([3.0, -0.1, 0.1, -0.1, 0.1]))
    np.testing.assert_array_equal(ts.observation["state"], first)


def test_copy_keeps_hydrodynamics():
    ph = load_physics("planar", disturbance=case2, stuck_fins={3: 0.1})
    ph.set_planar_state([0.0, 10.0, 0.0, 1.0, 0.0, 0.0])
    ph.set_control([2.0, 0.1, 0.1, 0.1, 0.1])
    ph.step(10)
    twin = ph.copy()
    ph.step(100)
    twin.step(100)
    np.testing.assert_array_equal(twin.planar_state(), ph.planar_state())
    assert twin.stuck_fins() == {3: 0.1}


def test_read_outs_planar_and_free_agree():
    """The free vehicle kept in the vertical plane reproduces the planar one (no propeller torque)."""
    lat = LateralParams(prop_roll_torque=0.0)
    out = []
    for variant in ("planar", "free"):
        ph = load_physics(variant, lateral=lat, ideal_fins=True)
        ph.set_planar_state([0.0, 10.0, 0.05, 1.2, 0.02, 0.0])
        for k in range(500):
            sign = 1 if (k // 100) % 2 else -1
            ph.set_control([4.0, *(0.1 * sign * np.array([-1, 1, -1, 1]))])
            ph.step(4)
        out.append((ph.planar_state(), ph.inertial_position(), ph.attitude(), ph.body_velocity()))
    # Same equations in other coordinates: agreement to rounding over 10 s.
    np.testing.assert_allclose(out[0][0], out[1][0], atol=1e-8)
    np.testing.assert_allclose(out[1][1][1], 0.0, atol=1e-8)
    np.testing.assert_allclose(out[1][2][0], 0.0, atol=1e-8)
    np.testing.assert_allclose(out[1][3][[1, 3, 5]], 0.0, atol=1e-8)


@pytest.mark.parametrize("params", [VehicleParams(), VehicleParams.as_printed()])
def test_loads_share_eq2_with_paper_model(params):
    """The loads MuJoCo gets are eq. (3)'s numerators minus what the rigid body supplies."""
    p = params
    G = fin_wrench_matrix(p, FinGeometry())
    rng = np.random.default_rng(3)
    for _ in range(20):
        th, u, w, q = rng.uniform(-0.5, 0.5), rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-0.5, 0.5)
        fins = rng.uniform(-0.5, 0.5, 4)
        s, c = math.sin(th), math.cos(th)
        up = np.array([s, 0.0, -c])  # the world's up in paper body axes at pitch theta
        X, _, Z, _, M, _ = body_loads(p, L, G, np.array([u, 0.0, w, 0.0, q, 0.0]), up, fins, thrust=0.0)
        tw, tq = fin_force_moment(p, u, fins)
        # Weight and the rigid Coriolis terms are MuJoCo's; everything else is the module's.
        X_eq3 = p.m_u * f_u(p, th, u, w, q) + p.W * s + p.m * w * q - p.m * p.x_g * q * q
        Z_eq3 = p.m_w * f_w(p, th, u, w, q) + tw - p.W * c - p.m * u * q - p.m * p.z_g * q * q
        assert pytest.approx(X_eq3, rel=1e-12, abs=1e-12) == X
        assert pytest.approx(Z_eq3, rel=1e-12, abs=1e-12) == Z
        statics = p.z_g * p.W * s + p.x_g * p.W * c + p.m * p.z_g * w * q + p.m * p.x_g * u * q
        divided = dataclasses.replace(p, fq_as_printed=False)
        expected = p.I_q * f_q(divided, th, u, w, q) + statics + tq
        if p.fq_as_printed:
            # Printed f_q: statics / I_q + hydro; the MuJoCo loads then carry I_q * hydro.
            hydro = f_q(p, th, u, w, q) - f_q(divided, th, u, w, q)
            expected += hydro * p.I_q
        assert pytest.approx(expected, rel=1e-12, abs=1e-12) == M
