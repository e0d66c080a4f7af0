"""Frenet-Serret tracking errors (5)-(6), LOS guidance (12) and the kinematic law (13)-(15).

Everything here is a pure function of floats; the one piece of memory the kinematic law needs
(alpha at the previous step, for the difference quotient of eq. (15)) is kept by the caller,
:mod:`xauv_mj.control.paper.controllers`.

Readings of the printed equations (docs/errata.md, docs/errata_control.md):
- alpha = atan2(w_hat, u_hat) from the *estimated* velocities (erratum 4; the printed
  arctan(w_tilde/u_tilde) uses the unknown estimation errors).
- f(v_e, v_LOS) of eq. (14) exists in two forms (erratum 5): the printed sin(v_e)/(v_e - v_LOS)
  (default, ``f_printed``) and the backstepping cross term u_hat (sin v_e - sin v_LOS)/(v_e - v_LOS)
  (``f_corrected``).
"""

from __future__ import annotations

import math


def wrap_angle(a: float) -> float:
    """The angle a wrapped to [-pi, pi), rad."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def frenet_errors(x: float, z: float, x_d: float, z_d: float, v_d: float) -> tuple[float, float]:
    """Along-track and cross-track errors (x_e, z_e) in the Frenet-Serret frame, eqs. (5)-(6), m."""
    ex, ez = x - x_d, z - z_d
    c, s = math.cos(v_d), math.sin(v_d)
    return c * ex - s * ez, s * ex + c * ez


def error_rates(
    u: float, w: float, theta: float, v_d: float, U_d: float, kappa: float, x_e: float, z_e: float
) -> tuple[float, float]:
    """Time derivatives (x_e', z_e') of the Frenet-Serret errors, eqs. (7)-(8), m/s."""
    c, s = math.cos(theta - v_d), math.sin(theta - v_d)
    return u * c + w * s - U_d * (1.0 + kappa * z_e), -u * s + w * c + kappa * U_d * x_e


def los_angle(z_e: float, lookahead: float) -> float:
    """LOS guidance angle v_LOS = arctan(z_e / Delta), eq. (12), rad; ``lookahead`` is Delta (m)."""
    return math.atan(z_e / lookahead)


def los_rate(z_e: float, z_e_dot: float, lookahead: float) -> float:
    """Time derivative of eq. (12), Delta z_e' / (Delta^2 + z_e^2), rad/s."""
    return lookahead * z_e_dot / (lookahead * lookahead + z_e * z_e)


def f_printed(v_e: float, v_los: float, tol: float = 1e-3) -> float:
    """The printed f of eq. (14): sin(v_e)/(v_e - v_LOS), and 0 when v_e = v_LOS.

    The printed function is unbounded as v_e -> v_LOS. In floating point the equality branch is
    taken for |v_e - v_LOS| < ``tol`` (rad); outside that band the printed quotient is returned
    unchanged, so the meaning is kept and the magnitude is capped at |sin v_e| / tol.
    """
    e = v_e - v_los
    if abs(e) < tol:
        return 0.0
    return math.sin(v_e) / e


def f_regularized(v_e: float, v_los: float, eps: float) -> float:
    """Eq. (14)'s f with its pole smoothed: sin(v_e) e / (e^2 + eps^2), e = v_e - v_LOS (rad).

    Equal to the printed quotient to within (eps/e)^2 for |e| >> eps, continuous through e = 0
    (where it is 0, the printed branch) and bounded by |sin v_e| / (2 eps); the noise-robust option.
    """
    e = v_e - v_los
    return math.sin(v_e) * e / (e * e + eps * eps)


def f_corrected(v_e: float, v_los: float, u_hat: float) -> float:
    """Backstepping cross term u_hat (sin v_e - sin v_LOS)/(v_e - v_LOS), erratum 5.

    Computed as u_hat cos((v_e + v_LOS)/2) sinc((v_e - v_LOS)/2), which is exact and smooth at
    equality (where it tends to u_hat cos v_LOS).
    """
    h = 0.5 * (v_e - v_los)
    sinc = 1.0 - h * h / 6.0 if abs(h) < 1e-4 else math.sin(h) / h
    return u_hat * math.cos(0.5 * (v_e + v_los)) * sinc


def desired_surge(x_e: float, U_d: float, alpha: float, v_e: float, k2: float) -> float:
    """Desired surge velocity u_d = (-k2 x_e + U_d) cos(alpha)/cos(v_e), eq. (13), m/s."""
    return (-k2 * x_e + U_d) * math.cos(alpha) / math.cos(v_e)


def desired_pitch_rate(
    alpha_dot: float,
    kappa: float,
    U_d: float,
    v_los_dot: float,
    v_e: float,
    v_los: float,
    z_e: float,
    f: float,
    alpha: float,
    k3: float,
) -> float:
    """Desired pitch rate q_d of eq. (13), rad/s; ``f`` is the value of eq. (14) or its correction."""
    return alpha_dot + kappa * U_d + v_los_dot - k3 * (v_e - v_los) + z_e * f / math.cos(alpha)
