"""Dynamics laws: surge (27)-(33), pitch (34)-(38), and Section 4.1's PID and SMC baselines.

Pure functions of floats. Integrals of the sliding surfaces and the anti-windup state are kept
by the caller (:mod:`xauv_mj.control.paper.controllers`).

Readings (docs/errata_control.md):
- s(0) in (28) and (35) is the initial tracking error z(0), so s(t=0) = 0 (erratum 8).
- The anti-windup state varsigma of (33) is in newtons; (42) implies the surge dynamics see
  + g_u varsigma, i.e. the commanded thrust is X_T of (31) plus varsigma (erratum 7).
"""

from __future__ import annotations

import math


def saturate(x: float, limit: float) -> float:
    """sat(x) of eq. (32): x clipped to [-limit, limit]."""
    return min(max(x, -limit), limit)


def sliding_surface(z: float, integral: float, c: float, s0: float, lam: float, t: float) -> float:
    """s = z + c * integral - s(0) exp(-lam t), eqs. (28) and (35) (integral of tanh z) and 4.1 (of z)."""
    return z + c * integral - s0 * math.exp(-lam * t)


def terminal_sliding_law(
    s: float,
    z: float,
    f: float,
    y_d_dot: float,
    d_hat: float,
    s0: float,
    t: float,
    g: float,
    c: float,
    lam: float,
    mu: float,
    sigma: float,
    r: float,
) -> float:
    """The input of eqs. (31) / (38):

    (1/g) [-mu s - sigma |s|^r tanh(s) - f + y_d' - c tanh(z) - lam s(0) exp(-lam t) - d_hat].
    """
    reach = -mu * s - sigma * abs(s) ** r * math.tanh(s)
    return (reach - f + y_d_dot - c * math.tanh(z) - lam * s0 * math.exp(-lam * t) - d_hat) / g


def smc_law(
    s: float,
    z: float,
    f: float,
    y_d_dot: float,
    d_hat: float,
    s0: float,
    t: float,
    g: float,
    c: float,
    lam: float,
    mu: float,
    sigma: float,
) -> float:
    """Section 4.1's SMC input: (1/g) [-mu s - sigma sign(s) - f + y_d' - c z - lam s(0) exp(-lam t) - d_hat]."""
    sign = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
    return (-mu * s - sigma * sign - f + y_d_dot - c * z - lam * s0 * math.exp(-lam * t) - d_hat) / g


def pid_law(z: float, integral: float, z_dot: float, kp: float, ki: float, kd: float) -> float:
    """Conventional PID on a velocity error z = y - y_d: -(kp z + ki int z + kd z')."""
    return -(kp * z + ki * integral + kd * z_dot)


def anti_windup_rate(
    varsigma: float, dX: float, s_u: float, g_u: float, k: float, dead_zone: float, inner: str = "printed"
) -> float:
    """varsigma' of eq. (33), N/s; dX = sat(X_T) - X_T, ``dead_zone`` the radius vartheta (N).

    Outside the dead zone |varsigma| >= vartheta:
      -k varsigma - (|g_u s_u dX| + dX^2/2) varsigma / |varsigma|^2 + dX.
    Inside: 0 as printed (``inner="printed"``), or -k varsigma + dX (``inner="leaky"``), the
    regular part alone, which lets the state leave zero.
    """
    if abs(varsigma) >= dead_zone:
        a = abs(g_u * s_u * dX) + 0.5 * dX * dX
        return -k * varsigma - a / varsigma + dX
    if inner == "printed":
        return 0.0
    return -k * varsigma + dX


def anti_windup_step(
    varsigma: float,
    h: float,
    dX: float,
    s_u: float,
    g_u: float,
    k: float,
    dead_zone: float,
    inner: str = "printed",
    substeps: int = 20,
) -> float:
    """Advance varsigma by h seconds with dX and s_u held (explicit Euler in substeps).

    The singular term a/varsigma is stiff next to the dead zone; a substep that would carry
    varsigma across zero puts it at 0 (inside the dead zone) instead.
    """
    if dX == 0.0 and abs(varsigma) < dead_zone:
        return varsigma  # inside the dead zone with nothing to compensate: (33) is at rest
    hs = h / substeps
    v = varsigma
    for _ in range(substeps):
        nv = v + hs * anti_windup_rate(v, dX, s_u, g_u, k, dead_zone, inner)
        if v != 0.0 and nv * v < 0.0 and abs(v) >= dead_zone:
            nv = 0.0
        v = nv
    return v
