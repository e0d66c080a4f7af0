"""Periodic speed bursts along the path: graceful degradation where no trim exists (beyond the paper).

Where a stuck set has no trim at the path's speed but has one faster (case 5, fin 1 at +10 deg:
none at 1 m/s, one from 1.2 m/s, docs/six_dof.md), the controller can fly the same
depth profile while surging back and forth along the path:

    x_b(t) = x_d(t) + (dU / Omega) sin(Omega t),   z_b(t) = z_d(t),

so that its speed swings between U - dU and U + dU while the mean progress stays the path's. In
the fast half of each period the fins have the margin of a faster trim and win back the depth the
slow half loses. The task still measures the error against the path itself, so the along-path
swing dU / Omega counts in full. The paper's laws are unchanged: only the reference they track.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from xauv_mj.control.paper.trajectory import Sinusoid, Trajectory
from xauv_mj.control.policy import ControllerPolicy
from xauv_mj.errors import check_finite


@dataclasses.dataclass(frozen=True)
class SpeedBursts(Trajectory):
    """``path`` with its along-path position swung by (dU / Omega) sin(Omega t), Omega = 2 pi / period."""

    path: Trajectory
    delta_speed: float = 0.4  # m/s, dU: the speed swing's amplitude
    period: float = 20.0  # s

    def __post_init__(self):
        if not isinstance(self.path, Trajectory):
            raise ValueError(f"SpeedBursts.path must be a Trajectory, got {self.path!r}")
        check_finite("SpeedBursts.delta_speed (m/s)", self.delta_speed)
        check_finite("SpeedBursts.period (s)", self.period)
        if not self.period > 0.0:
            raise ValueError(f"SpeedBursts.period must be positive, got {self.period!r}")

    def derivatives(self, t):
        x, z, xd, zd, xdd, zdd = self.path.derivatives(t)
        w = 2.0 * math.pi / self.period
        s, c = math.sin(w * t), math.cos(w * t)
        a = self.delta_speed / w
        return (x + a * s, z, xd + self.delta_speed * c, zd, xdd - self.delta_speed * w * s, zdd)


def speed_burst_policy(
    env, delta_speed: float = 0.4, period: float = 20.0, **kwargs: Any
) -> ControllerPolicy:
    """The trim-scheduled controller of ``env`` (``controller`` keyword, default proposed) tracking
    :class:`SpeedBursts` of the task's path; ``kwargs`` go to
    :meth:`~xauv_mj.control.policy.ControllerPolicy.for_environment`. The trim references are
    those of the burst's top speed (the path's speed at t = 0 plus ``delta_speed``)."""
    path = SpeedBursts(env.task.trajectory or Sinusoid(), delta_speed, period)
    kwargs.setdefault("trim_schedule", True)
    return ControllerPolicy.for_environment(
        env, kwargs.pop("controller", "proposed"), trajectory=path, **kwargs
    )
