"""Frenet-Serret errors (5)-(8), LOS (12) and the kinematic law (13)-(14)."""

import math

import numpy as np
import pytest
from scipy import integrate

from xauv_mj.control.paper import guidance as g
from xauv_mj.control.paper.trajectory import Sinusoid


def test_frenet_rotation():
    # v_d = 0: plain differences; in general a rotation, so the distance is kept
    assert g.frenet_errors(3.0, 5.0, 1.0, 2.0, 0.0) == pytest.approx((2.0, 3.0))
    x_e, z_e = g.frenet_errors(3.0, 5.0, 1.0, 2.0, 0.7)
    assert math.hypot(x_e, z_e) == pytest.approx(math.hypot(2.0, 3.0), rel=1e-14)
    # the vehicle directly "below" a descending path point: cross-track only
    v_d = -0.4  # path descends at 0.4 rad along (cos 0.4, sin 0.4); its normal is (-sin 0.4, cos 0.4)
    x_e, z_e = g.frenet_errors(-math.sin(0.4), math.cos(0.4), 0.0, 0.0, v_d)
    assert x_e == pytest.approx(0.0, abs=1e-15)
    assert z_e == pytest.approx(1.0, abs=1e-15)


def test_error_rates_are_the_derivative_of_the_errors():
    """Eqs. (7)-(8) against the numerical derivative of (6) along a simulated motion."""
    tr = Sinusoid()

    def body(t):  # a made-up body motion: u, w and theta smooth in time
        return 1.0 + 0.2 * math.sin(0.3 * t), 0.1 * math.cos(0.2 * t), 0.15 * math.sin(0.25 * t)

    def rhs(t, y):
        u, w, th = body(t)
        return [u * math.cos(th) + w * math.sin(th), -u * math.sin(th) + w * math.cos(th)]

    sol = integrate.solve_ivp(rhs, (0, 40), [0.5, 8.0], dense_output=True, rtol=1e-12, atol=1e-12)

    def errors(t):
        x, z = sol.sol(t)
        p = tr.evaluate(t)
        return g.frenet_errors(x, z, p.x_d, p.z_d, p.v_d)

    h = 1e-4
    for t in np.linspace(1.0, 39.0, 20):
        t = float(t)
        u, w, th = body(t)
        p = tr.evaluate(t)
        x_e, z_e = errors(t)
        rates = g.error_rates(u, w, th, p.v_d, p.U_d, p.kappa, x_e, z_e)
        ep, em = errors(t + h), errors(t - h)
        # central difference error ~h^2 plus the ODE's 1e-12 tolerance / h: below 1e-6
        assert rates[0] == pytest.approx((ep[0] - em[0]) / (2 * h), abs=1e-6)
        assert rates[1] == pytest.approx((ep[1] - em[1]) / (2 * h), abs=1e-6)


def test_los():
    assert g.los_angle(0.0, 2.772) == 0.0
    assert g.los_angle(2.772, 2.772) == pytest.approx(math.pi / 4)
    # rate is the chain rule of atan(z_e/Delta)
    z, zd, d, h = 1.3, 0.4, 2.772, 1e-6
    fd = (g.los_angle(z + h * zd, d) - g.los_angle(z - h * zd, d)) / (2 * h)
    assert g.los_rate(z, zd, d) == pytest.approx(fd, rel=1e-8)


def test_f_printed_and_its_zero_branch():
    assert g.f_printed(0.3, 0.1) == pytest.approx(math.sin(0.3) / 0.2, rel=1e-15)
    assert g.f_printed(0.3, 0.3) == 0.0  # the printed equality branch
    assert g.f_printed(0.3, 0.3 - 5e-4, tol=1e-3) == 0.0  # inside the tolerance band
    assert g.f_printed(0.3, 0.3 - 2e-3, tol=1e-3) == pytest.approx(math.sin(0.3) / 2e-3)
    # bounded by |sin v_e| / tol everywhere
    for e in np.linspace(-0.01, 0.01, 201):
        assert abs(g.f_printed(0.3 + e, 0.3, tol=1e-3)) <= math.sin(0.31) / 1e-3


def test_f_corrected_is_the_backstepping_cross_term():
    u = 0.9
    for ve, vl in [(0.3, 0.1), (-0.2, 0.25), (1.0, -0.5)]:
        direct = u * (math.sin(ve) - math.sin(vl)) / (ve - vl)
        assert g.f_corrected(ve, vl, u) == pytest.approx(direct, rel=1e-13)
    # limit at equality: u cos(v_LOS), continuous through it
    assert g.f_corrected(0.4, 0.4, u) == pytest.approx(u * math.cos(0.4), rel=1e-15)
    assert g.f_corrected(0.4 + 1e-7, 0.4, u) == pytest.approx(u * math.cos(0.4), rel=1e-7)


def test_kinematic_law_values():
    # on the path, aligned: u_d = U_d; q_d = kappa U_d + v_LOS'
    assert g.desired_surge(0.0, 1.2, 0.0, 0.0, 0.5) == pytest.approx(1.2)
    assert g.desired_surge(0.4, 1.0, 0.1, 0.2, 0.5) == pytest.approx(0.8 * math.cos(0.1) / math.cos(0.2))
    q = g.desired_pitch_rate(0.0, 0.01, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0)
    assert q == pytest.approx(0.01)
    # heading error drives q_d with gain -k3
    q = g.desired_pitch_rate(0.0, 0.0, 1.0, 0.0, 0.3, 0.1, 0.0, 0.0, 0.0, 2.0)
    assert q == pytest.approx(-0.4)


def test_wrap_angle():
    assert g.wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert g.wrap_angle(-0.3) == pytest.approx(-0.3)
    assert g.wrap_angle(2 * math.pi + 0.1) == pytest.approx(0.1)
