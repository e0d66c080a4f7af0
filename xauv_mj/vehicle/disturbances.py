"""Environmental disturbances d_u, d_w, d_q of Section 4.3 (cases 1-3), as accelerations.

A disturbance is a callable ``d(t, u, w, q) -> (d_u, d_w, d_q)`` in m/s^2, m/s^2 and rad/s^2: the
d-terms of eq. (3). A plant turns them into forces D = d (m - X_udot), d (m - Z_wdot) and a moment
d (I_yy - M_qdot), so both plants see the same accelerations.
"""

from __future__ import annotations

import math
from collections.abc import Callable

Disturbance = Callable[[float, float, float, float], tuple[float, float, float]]


def no_disturbance(t: float, u: float, w: float, q: float) -> tuple[float, float, float]:
    """The nominal case of Section 4.2: no disturbance."""
    return 0.0, 0.0, 0.0


def case1(t: float, u: float, w: float, q: float) -> tuple[float, float, float]:
    """Case 1: time-varying disturbances."""
    return (
        0.01 * math.sin(0.1 * t) + 0.01,
        0.01 * math.cos(0.1 * t) - 0.01,
        0.01 * math.sin(0.2 * t) + 0.01,
    )


def case2(t: float, u: float, w: float, q: float) -> tuple[float, float, float]:
    """Case 2: time-varying and state-dependent disturbances."""
    s1, c2 = math.sin(0.1 * t), math.cos(0.2 * t)
    return (
        0.03 * s1 + 0.03 * c2 + 0.03 * u * u - 0.01,
        0.03 * s1 + 0.03 * c2 + 0.03 * w * w - 0.01,
        0.03 * math.cos(0.1 * t) + 0.03 * math.sin(0.2 * t) + 0.03 * q * q + 0.01,
    )


def case3(t: float, u: float, w: float, q: float) -> tuple[float, float, float]:
    """Case 3: segmented disturbances that switch at t = 75 s."""
    if t < 75.0:
        return (
            0.03 * math.sin(0.1 * t - 0.1),
            0.03 * math.sin(0.1 * t - 0.2),
            0.03 * math.cos(0.1 * t + 0.1),
        )
    return (
        0.03 * u * math.cos(0.1 * t) + 0.04 * math.sin(0.2 * t) + 0.03 * u * u - 0.03,
        0.04 * w * math.sin(0.1 * t) + 0.03 * math.cos(0.1 * t) - 0.03 * w * w - 0.03,
        0.03 * q * math.cos(0.1 * t) + 0.04 * math.sin(0.2 * t) - 0.03 * q * q + 0.03,
    )


CASES: dict[int, Disturbance] = {0: no_disturbance, 1: case1, 2: case2, 3: case3}


def disturbance_case(case: int) -> Disturbance:
    """The disturbance of Section 4.3's case 1, 2 or 3 (0: none)."""
    try:
        return CASES[case]
    except (KeyError, TypeError):
        raise ValueError(f"unknown disturbance case {case!r}; expected one of {sorted(CASES)}") from None
