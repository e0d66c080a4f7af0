"""The task's reward kernel: dm_control's gaussian ``rewards.tolerance`` evaluated on one float.

``rewards.tolerance(x, bounds, margin, sigmoid="gaussian", value_at_margin)`` is the readable
form; :class:`GaussianTolerance` computes the same value with ``math`` on a Python float, where
the readable form makes a dozen numpy calls on 0-d arrays. Every control step of every task
computes the reward, where the readable form is worth more than 5 % of a planar closed-loop
episode (benchmarks/bench_episode.py, A/B with the reward swapped alone; docs/benchmarks.md).
tests/tasks/test_reward_kernel.py holds the two equal to rounding: the few ulps by which numpy's
and libm's exp and log may differ.
"""

from __future__ import annotations

import dataclasses
import math


@dataclasses.dataclass(frozen=True)
class GaussianTolerance:
    """1 from ``lower`` to ``upper``, falling as a gaussian to ``value_at_margin`` at one
    ``margin`` (the bounds' unit) beyond the nearer bound: rewards.tolerance's gaussian sigmoid."""

    lower: float
    upper: float
    margin: float
    value_at_margin: float = 0.1

    def __post_init__(self):
        # rewards.tolerance's checks, with the offending value named; margin 0 (its hard 0/1
        # step, not a gaussian) is refused.
        if not self.lower <= self.upper:
            raise ValueError(f"lower bound {self.lower!r} must be <= upper bound {self.upper!r}")
        if not self.margin > 0.0:
            raise ValueError(f"margin must be > 0, got {self.margin!r}")
        if not 0.0 < self.value_at_margin < 1.0:
            raise ValueError(
                f"value_at_margin must be strictly between 0 and 1, got {self.value_at_margin!r}"
            )

    def __call__(self, x: float) -> float:
        """The tolerance of ``x``, in [0, 1]."""
        if self.lower <= x <= self.upper:
            return 1.0
        distance = (self.lower - x if x < self.lower else x - self.upper) / self.margin
        scaled = distance * math.sqrt(-2.0 * math.log(self.value_at_margin))
        return math.exp(-0.5 * (scaled * scaled))
