"""Actuator faults that happen during a run, and the fin servos' slew-rate limit.

Fault kinds (what the physics does from the fault time on):

- ``jam``: the fin stops at whatever angle it has (it becomes a stuck fin of the physics);
- ``runaway``: the fin's servo drives it to a hard-over angle, ``value`` = +1 or -1 times the fin
  limit, whatever the command; it stays there;
- ``loss``: the fin keeps the fraction ``value`` in [0, 1) of its lift (a broken or fouled fin);
  it still turns as commanded, so its encoder reads nothing wrong;
- ``thrust_loss``: the thruster delivers the fraction ``value`` in [0, 1) of the commanded thrust.

The controller is not told: a detector must find a fin fault (xauv_mj/control/fault_detection.py).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from xauv_mj.errors import check_fin_number, check_finite

FAULT_KINDS = ("jam", "runaway", "loss", "thrust_loss")


@dataclasses.dataclass(frozen=True)
class Fault:
    """One actuator fault: its kind, time (s), fin number 1..4 and value (see the module doc)."""

    kind: str
    time: float
    fin: int = 1
    value: float = 1.0

    def __post_init__(self):
        if self.kind not in FAULT_KINDS:
            raise ValueError(f"unknown fault type {self.kind!r}; expected one of {list(FAULT_KINDS)}")
        check_fault_time(self.time)
        check_fin_number(self.fin)
        check_finite("fault value", self.value)
        if self.kind == "runaway" and self.value not in (1.0, -1.0):
            raise ValueError(f"a runaway's value is the hard-over side, +1 or -1, got {self.value!r}")
        if self.kind in ("loss", "thrust_loss") and not 0.0 <= self.value < 1.0:
            what = "the thrust" if self.kind == "thrust_loss" else "the fin's lift"
            raise ValueError(f"a {self.kind} keeps a fraction in [0, 1) of {what}, got {self.value!r}")

    def check_within(self, time_limit: float) -> None:
        """ValueError naming the fault time if it is not inside the episode [0, time_limit)."""
        check_fault_time(self.time, time_limit)


def check_fault_time(time, time_limit: float = math.inf) -> float:
    """``time`` (s) as a float if it is a number in [0, time_limit); else ValueError naming it."""
    if isinstance(time, bool) or not isinstance(time, (int, float)):
        raise ValueError(f"fault time must be a number (s), got {time!r}")
    check_finite("fault time", time)
    if not 0.0 <= time < time_limit:
        raise ValueError(f"fault time {time!r} s is outside the episode [0, {time_limit!r}) s")
    return float(time)


class ActuatorFaults:
    """Applies the servo rate limit and the faults to each action before the physics sees it."""

    def __init__(self, faults=(), *, servo_rate_limit: float = math.inf, fin_max: float, timestep: float):
        self.servo_rate_limit = float(servo_rate_limit)
        self.timestep = float(timestep)  # s, how long each command is held (the control timestep)
        self.fin_max = float(fin_max)
        self.reset(faults)

    def reset(self, faults=()) -> None:
        """Start an episode with the ``faults`` it strikes."""
        self.faults = tuple(faults)
        self._fins = None  # the rate-limited fin commands of the last step, rad
        self.active: list[Fault] = []

    def apply(self, action: np.ndarray, physics) -> np.ndarray:
        """The action the actuators receive at the physics' time: faults, then the slew limit."""
        t = physics.time()
        for fault in self.faults:
            if fault not in self.active and t >= fault.time:
                self.active.append(fault)
                if fault.kind == "jam":
                    stuck = physics.stuck_fins()
                    # the servo may overshoot the limit by a hair; the hinge stops at the limit
                    angle = float(physics.fin_angles()[fault.fin - 1])
                    stuck[fault.fin] = min(max(angle, -self.fin_max), self.fin_max)
                    physics.set_stuck_fins(stuck)
                elif fault.kind == "loss":
                    physics.set_fin_effectiveness({**physics.fin_effectiveness(), fault.fin: fault.value})
        out = np.array(action, dtype=float)
        out[1:] = np.clip(out[1:], -self.fin_max, self.fin_max)
        for fault in self.active:
            if fault.kind == "runaway":
                out[fault.fin] = fault.value * self.fin_max
            elif fault.kind == "thrust_loss":
                out[0] *= fault.value
        if math.isfinite(self.servo_rate_limit):
            if self._fins is None:
                self._fins = np.asarray(physics.fin_angles(), dtype=float)
            step = self.servo_rate_limit * self.timestep  # the servo's slew over one held command
            out[1:] = np.clip(out[1:], self._fins - step, self._fins + step)
            self._fins = out[1:].copy()
        return out
