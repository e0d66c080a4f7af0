"""Typed errors and the input checks shared by every stage (the one definition of each)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np
from dm_control.rl.control import PhysicsError

N_FINS = 4  # fins are numbered 1..4 at every interface (Table 2)
# An action is [thrust (N), fin1..fin4 (rad)]: the actuators of the MJCF, in its order.
ACTION_NAMES = ("thrust", "fin1", "fin2", "fin3", "fin4")


class DivergenceError(PhysicsError):
    """A simulation left the finite numbers; raised instead of returning NaN."""


def all_finite(values: np.ndarray) -> bool:
    """True if every entry of the float array ``values`` is finite (np.isfinite(values).all())."""
    # On Python floats, not numpy's form: these checks of the few entries of a measurement or an
    # action run in every control step, where numpy's per-call cost is worth more than 5 % of a
    # planar closed-loop episode (benchmarks/bench_episode.py; docs/benchmarks.md).
    return all(map(math.isfinite, values.ravel().tolist()))


def check_finite(name: str, value) -> None:
    """Raise ValueError naming ``name`` and the value if any entry of ``value`` is not finite."""
    if isinstance(value, (int, float)):
        ok = math.isfinite(value)
    else:
        ok = all_finite(np.asarray(value, dtype=float))
    if not ok:
        raise ValueError(f"{name} must be finite, got {value!r}")


def check_bool(name: str, value) -> bool:
    """``value`` if it is True or False (not 0, 1 or "yes"); else ValueError naming ``name`` and it."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_positive(name: str, value, unit: str = "") -> float:
    """``value`` as a float if it is a finite number > 0; else ValueError naming ``name`` and it."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if isinstance(value, bool) or not (math.isfinite(number) and number > 0.0):
        raise ValueError(f"{name} must be a finite number > 0{unit and f' ({unit})'}, got {value!r}")
    return number


def check_fin_number(fin) -> int:
    """``fin`` as an int if it is a whole number 1..4 (not a bool, not 1.5); else ValueError naming it."""
    if isinstance(fin, bool) or not isinstance(fin, (int, np.integer)) or not 1 <= int(fin) <= N_FINS:
        raise ValueError(f"fin number must be an integer 1..{N_FINS}, got {fin!r}")
    return int(fin)


def check_stuck_fins(
    stuck_fins: Mapping[int, float] | Iterable[tuple[int, float]] | None, fin_max: float
) -> dict[int, float]:
    """Validated stuck fins {fin number 1..4: angle rad}, from a mapping or (fin, angle) pairs.

    ValueError names a fin that is not 1..4, a fin given twice, or an angle that is not a finite
    number within +-``fin_max`` (rad). Angles within 1e-12 rad beyond the limit (rounding of a
    conversion from degrees) are put on it.
    """
    if stuck_fins is None:
        return {}
    pairs = stuck_fins.items() if isinstance(stuck_fins, Mapping) else stuck_fins
    out: dict[int, float] = {}
    try:
        items = [(fin, angle) for fin, angle in pairs]
    except (TypeError, ValueError):
        raise ValueError(
            f"stuck fins must map fin number 1..4 to an angle in rad, got {stuck_fins!r}"
        ) from None
    for fin, angle in items:
        k = check_fin_number(fin)
        if k in out:
            raise ValueError(f"fin {k} is stuck twice in {stuck_fins!r}")
        try:
            a = float(angle)
        except (TypeError, ValueError):
            raise ValueError(f"stuck angle of fin {k} must be a number (rad), got {angle!r}") from None
        if not (math.isfinite(a) and abs(a) <= fin_max + 1e-12):
            raise ValueError(f"stuck angle of fin {k} is {angle!r} rad, beyond the limit +-{fin_max:.6g} rad")
        out[k] = min(max(a, -fin_max), fin_max)
    return out


def check_fin_effectiveness(effectiveness: Mapping[int, float] | None) -> tuple[float, ...] | None:
    """Per-fin lift factors (fins 1..4, default 1) from {fin number: factor in [0, 1]}; None if all 1.

    ValueError names a fin that is not 1..4 or a factor that is not a number in [0, 1].
    """
    if not effectiveness:
        return None
    if not isinstance(effectiveness, Mapping):
        raise ValueError(f"fin effectiveness must map fin number 1..4 to a factor, got {effectiveness!r}")
    out = [1.0] * N_FINS
    for fin, factor in effectiveness.items():
        k = check_fin_number(fin)
        if isinstance(factor, bool) or not isinstance(factor, (int, float)) or not 0.0 <= factor <= 1.0:
            raise ValueError(f"effectiveness of fin {k} must be a number in [0, 1], got {factor!r}")
        out[k - 1] = float(factor)
    return None if out == [1.0] * N_FINS else tuple(out)


def check_action(action) -> np.ndarray:
    """``action`` as a float array [thrust, fin1..fin4] of shape (5,); ValueError naming a bad entry."""
    try:
        a = np.asarray(action, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"action must be 5 numbers [thrust, fin1..fin4], got {action!r}") from None
    if a.shape != (len(ACTION_NAMES),):
        raise ValueError(f"action must have shape (5,) [thrust, fin1..fin4], got shape {a.shape}: {action!r}")
    if not all_finite(a):
        i = int(np.argmin(np.isfinite(a)))
        raise ValueError(f"action {ACTION_NAMES[i]} must be finite, got {a[i]!r} in {a.tolist()!r}")
    return a
