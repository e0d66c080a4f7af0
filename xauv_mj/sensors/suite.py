"""The sensor suite: each sensor of a preset sampled at its rate, held between samples, with noise.

It reads the plant through the Physics read-outs every plant shares (inertial_position, attitude,
pitch, pitch_rate, body_velocity, fin_angles), so the MuJoCo and paper plants get the same
sensors. Every random number comes from the random state it is given (the task's).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from xauv_mj.errors import check_finite
from xauv_mj.sensors.fusion import PositionFilter
from xauv_mj.sensors.model_aided import SurgeFilter
from xauv_mj.sensors.presets import SensorPreset
from xauv_mj.vehicle.params import VehicleParams

# (m/s^2)^2/Hz: unmodelled acceleration of the position filter; the vehicle's surge and heave
# accelerations on the paper's sinusoid stay below 0.05 m/s^2 after the start (docs/sensors.md).
_ACCEL_DENSITY = 1e-3
# The model-aided x filter (planar plants, sensors/model_aided.py): (m/s^2)^2/Hz of the surge
# acceleration the model misses, and (m/s^3)^2/Hz of its bias' walk; docs/sensors.md gives the sweep.
_SURGE_ACCEL_DENSITY = 1e-5
_SURGE_BIAS_DENSITY = 1e-7
_THRUST_EFFICIENCY_DENSITY = 1e-4
_EPS = 1e-9  # s, a sample falls due at t >= t_next - _EPS (control times are sums of 0.02 s)


class Hold:
    """Sample-and-hold at ``rate`` Hz (0: every call): ``due(t)`` is True when a new sample is due."""

    def __init__(self, rate: float):
        self.period = 1.0 / rate if rate > 0.0 else 0.0
        self.t_next = -math.inf

    def due(self, t: float) -> bool:
        if t < self.t_next - _EPS:
            return False
        if self.period == 0.0 or self.t_next == -math.inf:
            self.t_next = t + self.period
        else:  # keep the rate exact: the next sample is one period after this one was due
            self.t_next += self.period * max(1, math.floor((t - self.t_next + _EPS) / self.period) + 1)
        return True


def check_outages(outages: Sequence[tuple[float, float]]) -> tuple[tuple[float, float], ...]:
    """DVL outages as ((start s, end s), ...) with start < end; ValueError naming a bad interval."""
    out = []
    for interval in outages:
        try:
            start, end = (float(v) for v in interval)
        except (TypeError, ValueError):
            raise ValueError(f"a DVL outage must be (start s, end s), got {interval!r}") from None
        check_finite("DVL outage start", start)
        if math.isnan(end) or not end > start:
            raise ValueError(f"a DVL outage must end after it starts, got {interval!r}")
        out.append((start, end))
    return tuple(out)


class SensorSuite:
    """The measured observation of a plant under ``preset``."""

    def __init__(
        self,
        preset: SensorPreset,
        random: np.random.RandomState,
        *,
        free: bool,
        dvl_outages=(),
        params: VehicleParams = VehicleParams(),
    ):
        self.preset = preset
        self.free = bool(free)
        self.params = params
        self.reset_state(random, dvl_outages)

    def command(self, thrust: float) -> None:
        """The thrust (N) the vehicle commanded for the next interval: the model-aided position filter's input."""
        check_finite("commanded thrust", thrust)
        self._thrust = min(max(float(thrust), -self.params.thrust_max), self.params.thrust_max)

    def reset_state(self, random: np.random.RandomState, dvl_outages=()) -> None:
        """Start an episode: forget every sample (the next read samples every sensor), draw the
        noise from ``random`` (the task's) and lose the DVL over ``dvl_outages``, (start, end) s."""
        self.random = random
        self.dvl_outages = check_outages(dvl_outages)
        p = self.preset
        self._holds = {
            name: Hold(rate)
            for name, rate in (
                ("depth", p.depth_rate),
                ("attitude", p.attitude_rate),
                ("gyro", p.gyro_rate),
                ("fins", p.fin_rate),
                ("dvl", p.dvl_rate),
                ("fix", p.fix_rate),
            )
        }
        self._held: dict[str, np.ndarray] = {}
        self._new: dict[str, bool] = {}  # whether the last read took a new sample of each sensor
        self._bias = np.zeros(3)  # gyro biases of p, q, r, rad/s
        # x and (free) y from the acoustic fix with the model-aided surge filter, and depth from
        # the pressure sensor, each with the DVL
        horizontal = SurgeFilter(
            self.params, _SURGE_ACCEL_DENSITY, _SURGE_BIAS_DENSITY, _THRUST_EFFICIENCY_DENSITY, free=self.free
        )
        self._filters = [horizontal, PositionFilter(_ACCEL_DENSITY)]
        self._thrust = 0.0
        self._t_prev = None
        self.dvl_valid = False
        self._started = False

    def dvl_available(self, t: float) -> bool:
        """Whether the DVL gives a velocity at time t (outside every outage)."""
        return not any(start <= t < end for start, end in self.dvl_outages)

    def _noise(self, sigma: float, size: int) -> np.ndarray:
        return self.random.normal(0.0, sigma, size) if sigma > 0.0 else np.zeros(size)

    def _sample(self, name: str, t: float, truth, sigma: float) -> np.ndarray:
        """The held value of sensor ``name``: truth() plus noise when a sample is due."""
        self._new[name] = self._holds[name].due(t)
        if self._new[name]:
            value = np.asarray(truth(), dtype=float)
            self._held[name] = value + self._noise(sigma, value.size)
        return self._held[name]

    def read(self, physics) -> dict[str, np.ndarray]:
        """The measured signals at the physics' time (names as the task's observation)."""
        p = self.preset
        t = physics.time()
        h = 0.0 if self._t_prev is None else t - self._t_prev
        if self._t_prev is None or h > 0.0:
            self._bias += self._noise(p.gyro_bias_walk * math.sqrt(h), 3)
        self._t_prev = t
        depth = self._sample("depth", t, lambda: [physics.inertial_position()[2]], p.depth_noise)
        attitude = self._sample("attitude", t, physics.attitude, p.attitude_noise)
        rates = self._sample("gyro", t, lambda: physics.body_velocity()[3:], p.gyro_noise) + self._bias
        fins = self._sample("fins", t, physics.fin_angles, p.fin_noise)
        if p.fin_quantum > 0.0:
            fins = np.round(fins / p.fin_quantum) * p.fin_quantum
        roll, pitch, yaw = (float(a) for a in attitude)
        dvl = self._read_dvl(physics, t)
        fused = self._fuse(physics, h, dvl, float(depth[0]), pitch, yaw, float(rates[1]))
        out = {
            "position": np.array([fused[0], fused[-1]]),
            "pitch": np.array(pitch),
            "pitch_rate": np.array(rates[1]),
            "fin_angles": np.array(fins),
            "dvl_velocity": dvl.copy(),
            "dvl_valid": np.array(float(self.dvl_valid)),
            "pressure_depth": depth.copy(),  # the pressure sensor's own (held) sample, m
        }
        if self.free:
            out.update(
                lateral=np.array(fused[1]),
                heading=np.array(yaw),
                roll=np.array(roll),
                roll_rate=np.array(rates[0]),
                yaw_rate=np.array(rates[2]),
            )
        return out

    def _read_dvl(self, physics, t: float) -> np.ndarray:
        """Body velocities (u, w) or, free, (u, v, w), m/s: the last valid sample, zeros before one."""
        idx = [0, 1, 2] if self.free else [0, 2]
        if not self.dvl_available(t):
            self.dvl_valid = self._new["dvl"] = False
            self._holds["dvl"].t_next = -math.inf  # sample at once when it comes back
            return self._held.get("dvl", np.zeros(len(idx)))
        self.dvl_valid = True
        return self._sample("dvl", t, lambda: physics.body_velocity()[idx], self.preset.dvl_noise)

    def _fuse(self, physics, h: float, dvl, depth: float, pitch: float, yaw: float, q: float) -> list[float]:
        """The filtered position (x, (free) y, depth): the acoustic fix and the pressure sensor,
        each fused with the DVL. Each new sample is fused once (a held one is not new information)."""
        p = self.preset
        fix = None
        if self._holds["fix"].due(physics.time()):
            fix = physics.inertial_position()[:2] + self._noise(p.fix_noise, 2)
        horizontal, vertical = self._filters
        n = horizontal.n
        u, w = dvl[0], dvl[-1]
        v = dvl[1] if self.free else 0.0
        # depth rate from the body velocities (paper eq. (1); free: small roll)
        depth_rate = -u * math.sin(pitch) + w * math.cos(pitch)
        # floors keep the filters proper for exact sensors
        fix_var, depth_var, dvl_var = (
            max(sigma, 1e-6) ** 2 for sigma in (p.fix_noise, p.depth_noise, p.dvl_noise)
        )
        if not self._started:  # the first read samples every sensor
            horizontal.reset(fix[:n], fix_var, u if self.dvl_valid else 0.0, 1.0)
            vertical.reset(depth, depth_var, depth_rate if self.dvl_valid else 0.0, 1.0)
            self._started = True
        else:
            self._predict_surge(h, pitch, yaw, w, v, q)
            vertical.predict(h)
            if self._new["dvl"]:
                horizontal.update(n, u, dvl_var)  # the DVL measures u itself
                vertical.update(1, depth_rate, dvl_var)
            if fix is not None:
                for i in range(n):
                    horizontal.update(i, float(fix[i]), fix_var)
            if self._new["depth"]:
                vertical.update(0, depth, depth_var)
        fused = [horizontal.position, *([horizontal.lateral] if self.free else []), vertical.position]
        check_finite("fused position", fused)
        return fused

    def _predict_surge(
        self, h: float, pitch: float, yaw: float, w_dvl: float, v_dvl: float, q: float
    ) -> None:
        """Advance the horizontal filter with the surge model: the DVL's heave (and sway) speed while
        valid, else the heave speed the depth filter's rate implies (z' = -u sin(theta) + w cos(theta),
        paper eq. (1)) and no sway."""
        surge, depth = self._filters
        implied = (float(depth.x[1]) + surge.surge * math.sin(pitch)) / math.cos(pitch)
        w, v = (w_dvl, v_dvl) if self.dvl_valid else (implied, 0.0)
        surge.predict(h, pitch, w, q, self._thrust, heading=yaw, sway=v)
