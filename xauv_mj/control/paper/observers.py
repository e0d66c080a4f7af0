"""Velocity ESOs (10)-(11) and disturbance observers (24)-(26), as pure functions of floats.

The ESOs are written in the form whose error dynamics are eqs. (18)-(19) (erratum 3): the
estimate is the algebraic output u_hat = p_u + k1 x_e, and only p_u is integrated. With
u_tilde = u_hat - u, (18) reads u_tilde' = -k1 [u_tilde cos(theta - v_d) + w_tilde sin(theta - v_d)] - u'.

The disturbance observers likewise output d_hat = m + k y (y = u_hat, w_hat or q) and integrate
m' = -k (f + g tau + d_hat), so that d_tilde' = -k d_tilde - d' whenever y follows eq. (23).

The states p and m are integrated by the caller (explicit Euler over the control step in
:mod:`xauv_mj.control.paper.controllers`, whose ControllerState holds them).
"""

from __future__ import annotations


def eso_init(x_e: float, z_e: float, u_hat0: float, w_hat0: float, k1: float) -> tuple[float, float]:
    """p_u(0), p_w(0) that make the ESO start from the estimates (u_hat0, w_hat0)."""
    return u_hat0 - k1 * x_e, w_hat0 - k1 * z_e


def eso_output(p_u: float, p_w: float, x_e: float, z_e: float, k1: float) -> tuple[float, float]:
    """Velocity estimates u_hat = p_u + k1 x_e, w_hat = p_w + k1 z_e, eqs. (10)-(11) [erratum 3]."""
    return p_u + k1 * x_e, p_w + k1 * z_e


def eso_rates(x_e_dot: float, z_e_dot: float, k1: float) -> tuple[float, float]:
    """p_u' and p_w' of eqs. (10)-(11): -k1 times the error rates (7)-(8) at the estimates.

    ``x_e_dot, z_e_dot`` are :func:`xauv_mj.control.paper.guidance.error_rates` of (u_hat, w_hat).
    """
    return -k1 * x_e_dot, -k1 * z_e_dot


def dob_init(y: float, d_hat0: float, k: float) -> float:
    """The auxiliary state m(0) that makes a disturbance observer start from the estimate d_hat0."""
    return d_hat0 - k * y


def dob_output(aux: float, y: float, k: float) -> float:
    """Disturbance estimate d_hat = m + k y, eqs. (24)-(26); ``aux`` is the auxiliary state m."""
    return aux + k * y


def dob_rate(f: float, g_tau: float, d_hat: float, k: float) -> float:
    """m' = -k (f + g tau + d_hat), eqs. (24)-(26); f is the drift at the estimated velocities."""
    return -k * (f + g_tau + d_hat)
