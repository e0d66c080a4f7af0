"""Velocity ESOs (10)-(11) and disturbance observers (24)-(26) against known signals."""

import math

import numpy as np
import pytest
from scipy import integrate

from xauv_mj.control.paper import guidance as g
from xauv_mj.control.paper import observers as ob
from xauv_mj.control.paper.trajectory import Sinusoid

K1 = 1.75  # Section 4.1
DT = 0.02  # s, Euler step of the discrete observers: the control step of the plants (erratum 11)


def _run_eso(body, t_final=40.0):
    """Discrete ESO (Euler, DT) on an exactly integrated vehicle motion; returns t, u_err, w_err."""
    tr = Sinusoid()

    def rhs(t, y):
        u, w, th = body(t)
        return [u * math.cos(th) + w * math.sin(th), -u * math.sin(th) + w * math.cos(th)]

    ts = np.arange(0.0, t_final + 1e-9, DT)
    sol = integrate.solve_ivp(rhs, (0, t_final), [0.0, 7.0], t_eval=ts, rtol=1e-11, atol=1e-11)
    p = tr.evaluate(0.0)
    x_e, z_e = g.frenet_errors(sol.y[0, 0], sol.y[1, 0], p.x_d, p.z_d, p.v_d)
    p_u, p_w = ob.eso_init(x_e, z_e, 0.0, 0.0, K1)  # no prior: estimates start at zero
    eu, ew = [], []
    for k, t in enumerate(ts):
        p = tr.evaluate(float(t))
        x_e, z_e = g.frenet_errors(sol.y[0, k], sol.y[1, k], p.x_d, p.z_d, p.v_d)
        u_hat, w_hat = ob.eso_output(p_u, p_w, x_e, z_e, K1)
        u, w, th = body(float(t))
        eu.append(u_hat - u)
        ew.append(w_hat - w)
        rates = g.error_rates(u_hat, w_hat, th, p.v_d, p.U_d, p.kappa, x_e, z_e)
        dpu, dpw = ob.eso_rates(*rates, K1)
        p_u += DT * dpu
        p_w += DT * dpw
    return ts, np.array(eu), np.array(ew)


def test_eso_init_gives_the_prior():
    p_u, p_w = ob.eso_init(0.3, -2.0, 0.8, 0.1, K1)
    assert ob.eso_output(p_u, p_w, 0.3, -2.0, K1) == pytest.approx((0.8, 0.1), abs=1e-15)


def test_eso_converges_for_constant_velocities():
    """Constant u, w with a pitching body: (18)-(19) decay at k1 cos(theta - v_d) ~ 1.7/s."""
    ts, eu, ew = _run_eso(lambda t: (1.0, 0.08, 0.15 * math.sin(0.25 * t)))
    assert abs(eu[0]) == pytest.approx(1.0) and abs(ew[0]) == pytest.approx(0.08)
    late = ts >= 20.0
    # requirement: below 1e-3 m/s within 20 s (e^{-1.7*20} leaves only the Euler bias ~1e-5)
    assert np.abs(eu[late]).max() < 1e-3
    assert np.abs(ew[late]).max() < 1e-3


def test_eso_lag_for_accelerating_vehicle():
    """Time-varying u: (18) leaves a lag of about |u'| / (k1 cos) (Remark 2: bounded u')."""
    amp, om = 0.2, 0.1  # u' <= 0.02 m/s^2
    ts, eu, ew = _run_eso(
        lambda t: (1.0 + amp * math.sin(om * t), 0.05, 0.1 * math.sin(0.2 * t)), t_final=60.0
    )
    late = ts >= 20.0
    bound = amp * om / (K1 * math.cos(0.1 + 0.1))  # |u'|max / (k1 min cos(theta - v_d))
    assert np.abs(eu[late]).max() < 1.1 * bound
    assert np.abs(eu[late]).max() > 0.5 * bound  # the lag is real, not hidden by the test


def _run_dob(d_fn, k=2.5, t_final=40.0):
    """A first-order plant y' = f(y) + g tau + d(t) with f = -0.5 y, tau = sin(0.2 t); DOB by Euler.

    Euler over DT leaves a bias of about k DT/2 |y''| (< 1e-4 here) on top of the continuous error.
    """
    gain, f = 0.1, (lambda y: -0.5 * y)
    ts = np.arange(0.0, t_final + 1e-9, DT)
    sol = integrate.solve_ivp(
        lambda t, y: [f(y[0]) + gain * math.sin(0.2 * t) + d_fn(t)],
        (0, t_final),
        [0.2],
        t_eval=ts,
        rtol=1e-11,
        atol=1e-12,
    )
    y = sol.y[0]
    aux = ob.dob_init(y[0], 0.0, k)
    err = []
    for i, t in enumerate(ts):
        d_hat = ob.dob_output(aux, y[i], k)
        err.append(d_hat - d_fn(float(t)))
        aux += DT * ob.dob_rate(f(y[i]), gain * math.sin(0.2 * float(t)), d_hat, k)
    return ts, np.array(err)


def test_dob_tracks_a_constant_disturbance():
    ts, err = _run_dob(lambda t: 0.05)
    assert abs(err[0]) == pytest.approx(0.05)
    # d_tilde' = -k d_tilde: e^{-2.5*10} ~ 1e-11; what is left is the Euler bias O(dt y'')
    assert np.abs(err[ts >= 10.0]).max() < 2e-4


def test_dob_tracks_a_sinusoidal_disturbance_with_the_predicted_lag():
    A, om, k = 0.03, 0.2, 2.5
    ts, err = _run_dob(lambda t: A * math.sin(om * t), k=k)
    # d_tilde' = -k d_tilde - d': steady amplitude A om / sqrt(k^2 + om^2) = 2.39e-3
    predicted = A * om / math.hypot(k, om)
    amp = np.abs(err[ts >= 20.0]).max()
    assert amp == pytest.approx(predicted, rel=0.1)  # 10%: Euler discretisation and a finite window
