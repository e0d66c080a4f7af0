"""The conditions of the real-conditions report, as data: one Condition per row, and the sweeps.

A :class:`Condition` is a task on a plant with its options; :data:`CONDITIONS` are the report's
rows, each at one level (the realistic preset, 20 % uncertainty). A :class:`Sweep` runs the same
random start at a row of levels of one quantity, every other quantity ideal, so that the report
can say at which level a controller's failure rate first passes :data:`BREAK_FAILURE_RATE`:

- sensor noise: every noise level of the realistic preset times a factor, its sample rates kept,
  the fin servos unlimited (noise alone);
- fin servo rate: the slew limit of the servos, exact sensors (the servos alone);
- plant uncertainty: the level of :mod:`xauv_mj.vehicle.uncertainty` (docs/real_conditions.md).
"""

from __future__ import annotations

import dataclasses
import math
import re
from typing import Any

from xauv_mj.sensors.presets import IDEAL, REALISTIC, scaled_noise

POLICY_ORDER = ("proposed", "robust", "smc", "pid")  # robust: the noise-robust variant
# The variant is built for noisy sensors and slow servos: it runs where the sensors are not exact.
BASELINES = ("proposed", "smc", "pid")
BREAK_FAILURE_RATE = 0.05  # a controller "breaks" under a condition that fails > 5 % of its episodes


@dataclasses.dataclass(frozen=True)
class Condition:
    """One row of the report: ``task`` on ``plant`` with ``options`` (the episode's task options,
    ``sensors`` among them), flown by each of ``policies``."""

    name: str
    plant: str
    task: str
    options: tuple[tuple[str, Any], ...] = ()
    note: str = ""
    policies: tuple[str, ...] = BASELINES  # the ones it runs, in POLICY_ORDER

    @property
    def folder(self) -> str:
        return re.sub(r"[^a-z0-9]+", "_", self.name.lower()).strip("_")  # "all (20 %, ...)": all_20_...


# Every condition starts from the seeded random start (depth +-2 m, pitch +-10 deg, surge 0-1 m/s),
# so each seed is a different episode even where the condition itself draws nothing.
CONDITIONS: tuple[Condition, ...] = (
    Condition("random start", "mujoco", "random_start", note="the baseline: only the start varies"),
    Condition("uncertainty 20 %", "mujoco", "random_start", (("uncertainty", 0.2),)),
    Condition("head current 0.3 m/s", "mujoco", "random_start", (("current", (-0.3, 0.0, 0.0)),)),
    Condition("fin stall at 13.6 deg", "mujoco", "random_start", (("fin_stall", True),)),
    Condition(
        "all: 20 % + head current + stall",
        "mujoco",
        "random_start",
        (("uncertainty", 0.2), ("current", (-0.3, 0.0, 0.0)), ("fin_stall", True)),
    ),
    Condition(
        "realistic sensors",
        "mujoco",
        "random_start",
        (("sensors", "realistic"),),
        note="noise, gyro bias walk, sample rates, 30 deg/s servos and the fault detector on (docs/sensors.md)",
        policies=POLICY_ORDER,
    ),
    # Ideal sensors: the jam alone, so that its row and the realistic-sensors row separate the two
    # effects; the fault is unannounced, so the detector must find it in every episode.
    Condition(
        "fin 1 jam at a random time",
        "mujoco",
        "fin_jam",
        (("fault_time", "random"),),
        note="nominal sinusoid; ideal sensors; fault time uniform in [30 s, 0.8 T] from the seed",
    ),
    Condition(
        "DVL failure at a random time",
        "mujoco",
        "dvl_failure",
        (("fault_time", "random"),),
        note="nominal sinusoid; realistic sensors; 4 dropouts, then the DVL fails for good",
        policies=POLICY_ORDER,
    ),
)


@dataclasses.dataclass(frozen=True)
class Sweep:
    """One quantity at a row of levels: ``conditions[i]`` runs at ``levels[i]`` (in ``unit``)."""

    name: str
    unit: str
    levels: tuple[float, ...]
    conditions: tuple[Condition, ...]


def _noise(factor: float) -> Condition:
    preset = scaled_noise(REALISTIC, factor, servo_rate_limit=math.inf)
    return Condition(
        f"noise x{factor:g}", "mujoco", "random_start", (("sensors", preset),), policies=POLICY_ORDER
    )


def _servo(rate_deg: float) -> Condition:
    preset = dataclasses.replace(
        IDEAL, name=f"servo {rate_deg:g} deg/s", servo_rate_limit=math.radians(rate_deg)
    )
    return Condition(
        f"servo {rate_deg:g} deg/s",
        "mujoco",
        "random_start",
        (("sensors", preset),),
        policies=POLICY_ORDER,
    )


def _uncertainty(percent: float) -> Condition:
    return Condition(
        f"uncertainty {percent:g} %", "mujoco", "random_start", (("uncertainty", percent / 100.0),)
    )


NOISE_FACTORS = (0.03, 0.1, 0.3, 1.0)  # x the realistic preset's noise (docs/sensors.md)
SERVO_RATES = (120.0, 60.0, 30.0)  # deg/s; the realistic preset's servo is 30
UNCERTAINTY_PERCENT = (5.0, 10.0, 15.0, 20.0, 30.0, 40.0)  # 20: a row of CONDITIONS

SWEEPS: tuple[Sweep, ...] = (
    Sweep("sensor noise (servos unlimited)", "x realistic", NOISE_FACTORS, tuple(map(_noise, NOISE_FACTORS))),
    Sweep("fin servo rate (exact sensors)", "deg/s", SERVO_RATES, tuple(map(_servo, SERVO_RATES))),
    Sweep("plant uncertainty", "%", UNCERTAINTY_PERCENT, tuple(map(_uncertainty, UNCERTAINTY_PERCENT))),
)
# The sweeps' levels that are not already rows of CONDITIONS (those are run once, with its n).
SWEEP_CONDITIONS = tuple(c for s in SWEEPS for c in s.conditions if c not in CONDITIONS)
