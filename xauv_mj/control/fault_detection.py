"""Fin fault detection and isolation from what Assumption 3 lets the controller read.

Each fin's residual is its measured (encoder) angle minus the angle a healthy servo would have
reached from the commands sent: the commands slew-limited at the servo's rated speed, then the
servo's second-order response (models/xauv.xml: omega_n = 60 rad/s, zeta = 0.99; an infinite
frequency for the paper plant's ideal fins). A residual above ``threshold`` in at least
``fraction`` of the samples of the last ``persistence`` seconds flags that fin (isolation is per
fin: every fin has its own encoder); the fraction rather than an unbroken run, because a
chattering command (SMC) sweeps the expected angle across a jammed fin's angle again and again. The stuck angle is
the mean measured angle over the persistence window; while the fin still moves (a runaway on its
way to the hard-over) the estimate follows it, and every change larger than ``update_step`` is
handed to the allocator again.

Why these defaults (measured, docs/sensors.md): the realistic encoder's noise
(0.05 deg) and resolution (0.09 deg) and the servo's lag behind the slew-limited command (below
1 deg at 30 deg/s) stay far below 1.5 deg; a command step on a plant without slew limit (the
ideal preset) leaves a residual for at most a few control steps, well inside 0.3 s.
"""

from __future__ import annotations

import collections
import dataclasses
import functools
import math

import numpy as np
import scipy.linalg

from xauv_mj.errors import N_FINS, check_finite

_DEG = math.pi / 180.0


@functools.lru_cache(maxsize=16)
def _servo_transition(w: float, zeta: float, h: float) -> np.ndarray:
    """exp(A h) of x'' = w^2 (target - x) - 2 zeta w x' with the target held, on (x, x', target)."""
    a = np.array([[0.0, 1.0, 0.0], [-w * w, -2.0 * zeta * w, w * w], [0.0, 0.0, 0.0]])
    return scipy.linalg.expm(a * h)


@dataclasses.dataclass(frozen=True)
class DetectorSettings:
    """Thresholds of the fin fault detector and the model of a healthy servo."""

    threshold: float = 1.5 * _DEG  # rad, residual that counts as abnormal
    persistence: float = 0.5  # s, the window the residual is judged over
    fraction: float = 0.8  # share of the window's samples that must be abnormal
    servo_rate_limit: float = math.inf  # rad/s, the servo's rated slew speed (inf: none)
    servo_frequency: float = 60.0  # rad/s, omega_n of models/xauv.xml's fin servo (inf: ideal fins)
    servo_damping: float = 0.99  # zeta of the same servo
    update_step: float = 0.25 * _DEG  # rad, re-hand a moving fin's estimate after this change

    def __post_init__(self):
        for name in ("threshold", "persistence", "fraction", "servo_damping", "update_step"):
            value = getattr(self, name)
            check_finite(f"detector {name}", value)
            if value < 0.0:
                raise ValueError(f"detector {name} must be >= 0, got {value!r}")
        if not 0.0 < self.fraction <= 1.0:
            raise ValueError(f"detector fraction must be in (0, 1], got {self.fraction!r}")
        for name in ("servo_rate_limit", "servo_frequency"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"detector {name} must be > 0, got {getattr(self, name)!r}")


class FinFaultDetector:
    """Flags fins whose encoder disagrees with the healthy-servo model; estimates their stuck angle."""

    def __init__(self, settings: DetectorSettings = DetectorSettings(), fin_max: float = math.inf):
        if not isinstance(settings, DetectorSettings):
            raise ValueError(f"settings must be a DetectorSettings, got {settings!r}")
        self.settings = settings
        self.fin_max = float(fin_max)  # rad: estimates are put inside the fin range
        self.reset(0.0, np.zeros(N_FINS))

    def reset(self, t: float, measured) -> None:
        """Start at time t with the servos at rest at their ``measured`` angles and no fault."""
        self._t = float(t)
        self._limited = np.array(measured, dtype=float)  # slew-limited command
        self.expected = self._limited.copy()  # healthy servo angle
        self._rate = np.zeros(N_FINS)  # healthy servo angular rate
        self._window: list[collections.deque] = [collections.deque() for _ in range(N_FINS)]
        self.faults: dict[int, float] = {}  # fin number 1..4: estimated stuck angle, rad
        self.detection_times: dict[int, float] = {}
        self.residual = np.zeros(N_FINS)

    def _servo(self, commanded, h: float) -> None:
        """Advance the healthy-servo model over h with ``commanded`` held (exact for the hold)."""
        s = self.settings
        step = s.servo_rate_limit * h
        self._limited = np.clip(
            np.asarray(commanded, dtype=float), self._limited - step, self._limited + step
        )
        if math.isinf(s.servo_frequency):
            self.expected = self._limited.copy()
            return
        phi = _servo_transition(s.servo_frequency, s.servo_damping, h)
        state = np.stack([self.expected, self._rate, self._limited])  # (3, fins)
        self.expected, self._rate = phi[:2] @ state

    def update(self, t: float, commanded, measured) -> bool:
        """Take the measurement at t after ``commanded`` was held since the last one; True when the
        set of faults or an estimate changed (the allocator must be told)."""
        h = t - self._t
        self._t = t
        measured = np.asarray(measured, dtype=float)
        if h > 0.0:
            self._servo(commanded, h)
        self.residual = measured - self.expected
        changed = False
        for i in range(N_FINS):
            changed |= self._update_fin(i, t, float(measured[i]))
        return changed

    def _update_fin(self, i: int, t: float, angle: float) -> bool:
        s = self.settings
        fin = i + 1
        window = self._window[i]
        window.append((t, abs(self.residual[i]) > s.threshold, angle))
        while window and window[0][0] < t - s.persistence - 1e-9:
            window.popleft()
        if fin in self.faults:  # follow a fin that still moves (a runaway on its way)
            estimate = self._estimate(window, recent=True)
            if abs(estimate - self.faults[fin]) > s.update_step:
                self.faults[fin] = estimate
                return True
            return False
        full = t - window[0][0] >= s.persistence - 1e-9
        abnormal = sum(flag for _, flag, _ in window)
        if not full or abnormal < s.fraction * len(window):
            return False
        self.faults[fin] = self._estimate(window, recent=False)
        self.detection_times[fin] = t
        return True

    def _estimate(self, window, recent: bool) -> float:
        """The stuck angle: the mean measured angle of the abnormal samples (the last fifth of the
        window while the fin is followed), inside the fin range."""
        samples = [a for _, flag, a in window if flag or recent]
        if recent:
            samples = samples[-max(1, len(samples) // 5) :]
        return float(np.clip(np.mean(samples), -self.fin_max, self.fin_max))
