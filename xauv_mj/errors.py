"""Typed errors and the input checks shared by every stage."""

from __future__ import annotations

import math

import numpy as np
from dm_control.rl.control import PhysicsError


class DivergenceError(PhysicsError):
    """A simulation left the finite numbers; raised instead of returning NaN."""


def check_finite(name: str, value) -> None:
    """Raise ValueError naming ``name`` and the value if any entry of ``value`` is not finite."""
    if isinstance(value, (int, float)):
        ok = math.isfinite(value)
    else:
        ok = bool(np.all(np.isfinite(np.asarray(value, dtype=float))))
    if not ok:
        raise ValueError(f"{name} must be finite, got {value!r}")
