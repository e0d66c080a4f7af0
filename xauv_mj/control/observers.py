"""Velocity ESOs (10)-(11) and disturbance observers (24)-(26), as pure functions of floats.

The ESOs are written in the form whose error dynamics are eqs. (18)-(19) (erratum 3): the
estimate is the algebraic output u_hat = p_u + k1 x_e, and only p_u is integrated. With
u_tilde = u_hat - u, (18) reads u_tilde' = -k1 [u_tilde cos(theta - v_d) + w_tilde sin(theta - v_d)] - u'.

The disturbance observers likewise output d_hat = m + k y (y = u_hat, w_hat or q) and integrate
m' = -k (f + g tau + d_hat), so that d_tilde' = -k d_tilde - d' whenever y follows eq. (23).

States are integrated by the caller (explicit Euler over the control step in
:mod:`xauv_mj.control.controllers`); :class:`ESOState` and :class:`DOBState` hold them.
"""

from __future__ import annotations

import dataclasses
import math


@dataclasses.dataclass
class ESOState:
    """Auxiliary ESO states p_u, p_w of eqs. (10)-(11), m/s."""

    p_u: float = 0.0
    p_w: float = 0.0


@dataclasses.dataclass
class DOBState:
    """Auxiliary disturbance-observer states m_u, m_w (m/s^2), m_q (rad/s^2) of eqs. (24)-(26)."""

    m_u: float = 0.0
    m_w: float = 0.0
    m_q: float = 0.0


def eso_init(x_e: float, z_e: float, u_hat0: float, w_hat0: float, k1: float) -> tuple[float, float]:
    """p_u(0), p_w(0) that make the ESO start from the estimates (u_hat0, w_hat0)."""
    return u_hat0 - k1 * x_e, w_hat0 - k1 * z_e


def eso_output(p_u: float, p_w: float, x_e: float, z_e: float, k1: float) -> tuple[float, float]:
    """Velocity estimates u_hat = p_u + k1 x_e, w_hat = p_w + k1 z_e, eqs. (10)-(11) [erratum 3]."""
    return p_u + k1 * x_e, p_w + k1 * z_e


def eso_rates(
    u_hat: float,
    w_hat: float,
    theta: float,
    v_d: float,
    U_d: float,
    kappa: float,
    x_e: float,
    z_e: float,
    k1: float,
) -> tuple[float, float]:
    """p_u' and p_w' of eqs. (10)-(11): -k1 times the error rates (7)-(8) at the estimates."""
    c, s = math.cos(theta - v_d), math.sin(theta - v_d)
    dp_u = -k1 * (u_hat * c + w_hat * s - U_d * (1.0 + kappa * z_e))
    dp_w = -k1 * (-u_hat * s + w_hat * c + kappa * U_d * x_e)
    return dp_u, dp_w


def dob_init(y: float, d_hat0: float, k: float) -> float:
    """m(0) that makes a disturbance observer start from the estimate d_hat0."""
    return d_hat0 - k * y


def dob_output(m: float, y: float, k: float) -> float:
    """Disturbance estimate d_hat = m + k y, eqs. (24)-(26)."""
    return m + k * y


def dob_rate(f: float, g_tau: float, d_hat: float, k: float) -> float:
    """m' = -k (f + g tau + d_hat), eqs. (24)-(26); f is the drift at the estimated velocities."""
    return -k * (f + g_tau + d_hat)
