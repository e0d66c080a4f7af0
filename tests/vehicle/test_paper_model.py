"""The paper's 3-DOF model (xauv_mj.vehicle.paper_model): integrators, statics, signs and errata."""

import math

import numpy as np
import pytest

from xauv_mj.vehicle.paper_model import PaperModel, f_q, fin_force_moment, simulate
from xauv_mj.vehicle.params import VehicleParams

P = VehicleParams()
DEG = math.pi / 180
PITCH_MODE = np.array([-1.0, 1.0, -1.0, 1.0])


def fin_step(t, state):
    return 4.0, list(PITCH_MODE * (6 * DEG if t >= 5.0 else 0.0))


def test_rk4_matches_solve_ivp():
    s0 = [0.0, 10.0, 0.0, 1.2, 0.0, 0.0]
    a = simulate(PaperModel(), s0, fin_step, 20.0, 0.02)
    b = simulate(PaperModel(), s0, fin_step, 20.0, 0.02, method="RK45", rtol=1e-10, atol=1e-12)
    # Same zero-order-hold problem; RK4's local error at 0.02 s is ~1e-10 here.
    np.testing.assert_allclose(a.states, b.states, atol=1e-7)
    assert a.x[-1] > 20.0


def test_rk4_is_fourth_order():
    s0 = [0.0, 10.0, 0.1, 1.5, 0.1, 0.05]
    hold = lambda t, s: (4.0, list(PITCH_MODE * 6 * DEG))  # noqa: E731 - constant inputs, no ZOH error
    fine = simulate(PaperModel(), s0, hold, 10.0, 0.0025).states[-1]
    e1 = np.abs(simulate(PaperModel(), s0, hold, 10.0, 0.04).states[-1] - fine).max()
    e2 = np.abs(simulate(PaperModel(), s0, hold, 10.0, 0.02).states[-1] - fine).max()
    assert 10.0 < e1 / e2 < 22.0  # 2^4 = 16


def test_rest_statics_ascent_and_pitch_restoring():
    m = PaperModel()
    d = m.derivatives(0.0, [0.0, 10.0, 0.0, 0.0, 0.0, 0.0], 0.0, [0.0] * 4)
    # Level at rest: only W - B < 0 acts, so the vehicle accelerates upward (depth decreasing).
    np.testing.assert_allclose(d, [0.0, 0.0, 0.0, 0.0, (P.W - P.B) / P.m_w, 0.0], atol=1e-15)
    assert d[4] < 0.0
    th = 0.2
    d = m.derivatives(0.0, [0.0, 10.0, th, 0.0, 0.0, 0.0], 0.0, [0.0] * 4)
    assert d[5] == pytest.approx(-(P.z_g * P.W - P.z_b * P.B) * math.sin(th) / P.I_q, rel=1e-12)
    assert d[5] < 0.0  # CG below CB: nose-up pitch is pushed back


def test_kinematics_eq1():
    th, u, w, q = 0.3, 1.1, 0.2, 0.05
    d = PaperModel().derivatives(0.0, [0.0, 10.0, th, u, w, q], 0.0, [0.0] * 4)
    assert d[0] == pytest.approx(u * math.cos(th) + w * math.sin(th), abs=1e-15)
    assert d[1] == pytest.approx(-u * math.sin(th) + w * math.cos(th), abs=1e-15)
    assert d[2] == q


def test_input_signs():
    m = PaperModel()
    base = m.derivatives(0.0, [0.0, 10.0, 0.0, 1.0, 0.0, 0.0], 0.0, [0.0] * 4)
    thrust = m.derivatives(0.0, [0.0, 10.0, 0.0, 1.0, 0.0, 0.0], 2.0, [0.0] * 4)
    assert thrust[3] - base[3] == pytest.approx(2.0 / P.m_u, rel=1e-12)
    delta = 0.1
    fins = m.derivatives(0.0, [0.0, 10.0, 0.0, 1.0, 0.0, 0.0], 0.0, list(PITCH_MODE * delta))
    # Pitch-mode deflection: heave down and nose up, eq. (4) with Table 1's signs.
    assert fins[4] - base[4] == pytest.approx(4 * 3.4083 * delta / P.m_w, rel=1e-12)
    assert fins[5] - base[5] == pytest.approx(4 * 2.1744 * delta / P.I_q, rel=1e-12)
    # The (+, -, -, +) pattern cancels in both rows of eq. (4).
    assert fin_force_moment(P, 1.3, [0.2, -0.2, -0.2, 0.2]) == (0.0, 0.0)


def test_disturbance_enters_as_acceleration():
    d = (0.01, -0.02, 0.03)
    state = [0.0, 10.0, 0.1, 1.0, 0.1, 0.02]
    a = PaperModel().derivatives(1.0, state, 3.0, [0.0] * 4)
    b = PaperModel(disturbance=lambda t, u, w, q: d).derivatives(1.0, state, 3.0, [0.0] * 4)
    np.testing.assert_allclose(b - a, [0.0, 0.0, 0.0, *d], atol=1e-15)


def test_steady_surge():
    """With B = W and a level start the motion stays pure surge: X_T = -X_u|u| u^2 at the end."""
    p = VehicleParams(B=VehicleParams().W)
    tr = simulate(PaperModel(p), [0.0, 10.0, 0.0, 0.0, 0.0, 0.0], lambda t, s: (3.0, [0.0] * 4), 200.0, 0.05)
    assert tr.u[-1] == pytest.approx(math.sqrt(3.0 / -p.X_uu), rel=1e-6)
    np.testing.assert_allclose(tr.states[:, [2, 4, 5]], 0.0, atol=1e-12)
    assert tr.z[-1] == pytest.approx(10.0, abs=1e-12)


def test_errata_readings():
    printed = VehicleParams.as_printed()
    m = PaperModel(printed)
    # Erratum 1: x_b = -0.611 m adds x_b B cos(theta) = -187 N m at rest.
    d = m.derivatives(0.0, [0.0, 10.0, 0.0, 0.0, 0.0, 0.0], 0.0, [0.0] * 4)
    assert d[5] == pytest.approx(-0.611 * P.B / P.I_q, rel=1e-12)
    # Erratum 2: the printed parentheses leave the hydrodynamic moments undivided.
    th, u, w, q = 0.0, 1.2, 0.1, 0.05
    hydro = P.M_ww * w * abs(w) + P.M_qq * q * abs(q) + P.M_uq * u * q + P.M_uw * u * w
    corrected = f_q(P, th, u, w, q)
    as_printed = f_q(VehicleParams(fq_as_printed=True), th, u, w, q)
    assert as_printed - corrected == pytest.approx(hydro * (1.0 - 1.0 / P.I_q), rel=1e-12)


def test_simulate_rejects_bad_input():
    with pytest.raises(ValueError, match="shape"):
        simulate(PaperModel(), [0.0] * 5, fin_step, 1.0, 0.02)
    with pytest.raises(ValueError, match="nan"):
        simulate(PaperModel(), [0.0, 0.0, float("nan"), 0.0, 0.0, 0.0], fin_step, 1.0, 0.02)
    with pytest.raises(ValueError, match="-0.02"):
        simulate(PaperModel(), [0.0] * 6, fin_step, 1.0, -0.02)
    with pytest.raises(ValueError, match="fin"):
        simulate(PaperModel(), [0.0] * 6, lambda t, s: (1.0, [0.0, float("inf"), 0.0, 0.0]), 1.0, 0.02)
