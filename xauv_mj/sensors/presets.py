"""Sensor presets: noise levels and sample rates of each navigation sensor, frozen, with sources.

``ideal`` is the paper's idealisation (every read-out exact, every control step). ``realistic``
takes its numbers from datasheet-grade parts; docs/sensors.md gives the source of each value.
"""

from __future__ import annotations

import dataclasses
import math

from xauv_mj.errors import check_finite

_DEG = math.pi / 180.0


@dataclasses.dataclass(frozen=True)
class SensorPreset:
    """Noise (1-sigma, SI units) and sample rate (Hz; 0 = every control step) of each sensor."""

    name: str
    depth_noise: float = 0.0  # m, pressure sensor
    depth_rate: float = 0.0  # Hz
    attitude_noise: float = 0.0  # rad, AHRS pitch, roll and heading
    attitude_rate: float = 0.0  # Hz
    gyro_noise: float = 0.0  # rad/s, white noise of each rate
    gyro_bias_walk: float = 0.0  # rad/s/sqrt(s), random walk of the gyro bias
    gyro_rate: float = 0.0  # Hz
    fin_noise: float = 0.0  # rad, fin encoder noise
    fin_quantum: float = 0.0  # rad, fin encoder resolution (0: continuous)
    fin_rate: float = 0.0  # Hz
    dvl_noise: float = 0.0  # m/s, DVL body-velocity noise
    dvl_rate: float = 0.0  # Hz
    fix_noise: float = 0.0  # m, acoustic (USBL/LBL) horizontal position fix
    fix_rate: float = 0.0  # Hz
    servo_rate_limit: float = math.inf  # rad/s, fin servo slew rate (inf: none)

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise ValueError(f"sensor preset name must be a string, got {self.name!r}")
        for field in dataclasses.fields(self):
            if field.name == "name":
                continue
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"sensor preset {field.name} must be a number, got {value!r}")
            if field.name != "servo_rate_limit":
                check_finite(f"sensor preset {field.name}", value)
            if not value >= 0.0:
                raise ValueError(f"sensor preset {field.name} must be >= 0, got {value!r}")
        if self.servo_rate_limit == 0.0:
            raise ValueError("sensor preset servo_rate_limit must be > 0 rad/s, got 0.0")

    @property
    def is_ideal(self) -> bool:
        """True when every read-out is exact and the servos have no rate limit (today's behaviour)."""
        return self == dataclasses.replace(IDEAL, name=self.name)


IDEAL = SensorPreset("ideal")

# Sources in docs/sensors.md (one row per value).
REALISTIC = SensorPreset(
    "realistic",
    depth_noise=0.01,
    depth_rate=10.0,
    attitude_noise=0.1 * _DEG,
    attitude_rate=50.0,
    gyro_noise=0.1 * _DEG,
    gyro_bias_walk=1e-5,
    gyro_rate=50.0,
    fin_noise=0.05 * _DEG,
    fin_quantum=2.0 * math.pi / 4096,
    fin_rate=50.0,
    dvl_noise=0.026,
    dvl_rate=5.0,
    fix_noise=0.2,
    fix_rate=1.0,
    servo_rate_limit=30.0 * _DEG,
)

PRESETS = {p.name: p for p in (IDEAL, REALISTIC)}

# The fields that are noise levels (1-sigma); scaled_noise multiplies these and nothing else.
NOISE_FIELDS = (
    "depth_noise",
    "attitude_noise",
    "gyro_noise",
    "gyro_bias_walk",
    "fin_noise",
    "dvl_noise",
    "fix_noise",
)


def scaled_noise(preset, factor: float, servo_rate_limit: float | None = None) -> SensorPreset:
    """``preset`` (a SensorPreset or a name) with every noise level times ``factor`` (>= 0), the same
    sample rates and resolution, and the servos' slew limit replaced where ``servo_rate_limit``
    (rad/s, math.inf: none) is given: a sweep of the noise level."""
    base = sensor_preset(preset)
    check_finite("noise factor", factor)
    if not factor >= 0.0:
        raise ValueError(f"noise factor must be >= 0, got {factor!r}")
    changes = {name: getattr(base, name) * factor for name in NOISE_FIELDS}
    if servo_rate_limit is not None:
        changes["servo_rate_limit"] = servo_rate_limit
    name = f"{base.name} noise x{factor:g}" + (
        "" if servo_rate_limit is None else f" servo {servo_rate_limit:g} rad/s"
    )
    return dataclasses.replace(base, name=name, **changes)


def sensor_preset(preset) -> SensorPreset:
    """``preset`` as a SensorPreset (itself, or the name of one of :data:`PRESETS`); else ValueError."""
    if isinstance(preset, SensorPreset):
        return preset
    if isinstance(preset, str) and preset in PRESETS:
        return PRESETS[preset]
    raise ValueError(f"unknown sensor preset {preset!r}; expected one of {sorted(PRESETS)} or a SensorPreset")
