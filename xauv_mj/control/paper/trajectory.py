"""Desired vertical-plane trajectories with analytic derivatives, eqs. (5)-(9).

A trajectory is a point P(t) = (x_d(t), z_d(t)) in the inertial frame (x forward, z down, m).
Each class gives the point and its first and second time derivatives in closed form; the
quantities of Section 2.2 follow from them:

    U_d     = sqrt(x_d'^2 + z_d'^2)                        speed of P, m/s
    v_d     = atan2(-z_d', x_d')                           path angle (paper: arctan(-z_d'/x_d')), rad
    v_d_dot = (z_d' x_d'' - x_d' z_d'') / U_d^2            rad/s
    kappa   = v_d_dot / U_d                                curvature, 1/m

``evaluate(t)`` returns all of them as floats (what the controller reads); ``reference(t)``
returns only (x_d, z_d) for observations. Every trajectory checks its fields when it is built and
the time when it is asked, so a NaN or infinity is a ValueError at the boundary, naming it.
"""

from __future__ import annotations

import abc
import dataclasses
import math
import numbers
from collections.abc import Callable
from typing import NamedTuple


class PathPoint(NamedTuple):
    """The desired point and the Frenet-Serret quantities of eqs. (5)-(9) at one time."""

    x_d: float  # m
    z_d: float  # m, positive down
    x_d_dot: float  # m/s
    z_d_dot: float  # m/s
    x_d_ddot: float  # m/s^2
    z_d_ddot: float  # m/s^2
    U_d: float  # m/s
    v_d: float  # rad
    v_d_dot: float  # rad/s
    kappa: float  # 1/m


def path_point(x: float, z: float, xd: float, zd: float, xdd: float, zdd: float) -> PathPoint:
    """Frenet-Serret quantities (U_d, v_d, v_d_dot, kappa) of a point with its derivatives."""
    u2 = xd * xd + zd * zd
    if not u2 > 0.0:
        raise ValueError(f"trajectory speed U_d must be positive, got x_d' = {xd!r}, z_d' = {zd!r}")
    U = math.sqrt(u2)
    vdd = (zd * xdd - xd * zdd) / u2
    return PathPoint(x, z, xd, zd, xdd, zdd, U, math.atan2(-zd, xd), vdd, vdd / U)


def _check_time(t: float) -> float:
    """t (s) if it is a finite number, else ValueError naming it."""
    try:
        finite = math.isfinite(t)
    except TypeError:
        finite = False
    if not finite:
        raise ValueError(f"trajectory time t must be a finite number (s), got {t!r}")
    return t


def _check_fields(trajectory, positive: tuple[str, ...] = ()) -> None:
    """ValueError naming a field of the dataclass ``trajectory`` that is not a finite number,
    or one of ``positive`` that is not > 0."""
    cls = type(trajectory).__name__
    for field in dataclasses.fields(trajectory):
        value = getattr(trajectory, field.name)
        if not (isinstance(value, numbers.Real) and math.isfinite(value)):
            raise ValueError(f"{cls}.{field.name} must be a finite number, got {value!r}")
        if field.name in positive and not value > 0.0:
            raise ValueError(f"{cls}.{field.name} must be positive, got {value!r}")


class Trajectory(abc.ABC):
    """Base class: subclasses implement ``derivatives(t)`` -> (x, z, x', z', x'', z'')."""

    @abc.abstractmethod
    def derivatives(self, t: float) -> tuple[float, float, float, float, float, float]:
        """Desired position (m), velocity (m/s) and acceleration (m/s^2) at time t."""

    def evaluate(self, t: float) -> PathPoint:
        """Point, derivatives, U_d, v_d, v_d_dot and kappa at time t, eqs. (5)-(9)."""
        return path_point(*self.derivatives(_check_time(t)))

    def reference(self, t: float) -> tuple[float, float]:
        """The desired position (x_d, z_d) at time t, m."""
        x, z, *_ = self.derivatives(_check_time(t))
        return x, z


@dataclasses.dataclass(frozen=True)
class Sinusoid(Trajectory):
    """Section 4.2's path: x_d = speed t, z_d = depth + amplitude sin(omega t); defaults as printed."""

    speed: float = 1.0  # m/s
    depth: float = 10.0  # m
    amplitude: float = 1.0  # m
    omega: float = 0.1  # rad/s

    def __post_init__(self):
        _check_fields(self, positive=("speed",))

    def derivatives(self, t):
        a, w = self.amplitude, self.omega
        s, c = math.sin(w * t), math.cos(w * t)
        return (self.speed * t, self.depth + a * s, self.speed, a * w * c, 0.0, -a * w * w * s)


@dataclasses.dataclass(frozen=True)
class StraightLine(Trajectory):
    """Constant-velocity line from (x0, z0) at angle gamma below the horizontal (rad), speed U."""

    x0: float = 0.0  # m
    z0: float = 10.0  # m
    speed: float = 1.0  # m/s
    gamma: float = 0.0  # rad, positive = descending (z grows)

    def __post_init__(self):
        _check_fields(self, positive=("speed",))

    def derivatives(self, t):
        vx, vz = self.speed * math.cos(self.gamma), self.speed * math.sin(self.gamma)
        return (self.x0 + vx * t, self.z0 + vz * t, vx, vz, 0.0, 0.0)


@dataclasses.dataclass(frozen=True)
class DepthChange(Trajectory):
    """Level flight that changes depth from z0 to z1, smoothly (quintic smoothstep) over [t0, t0+T]."""

    z0: float = 10.0  # m
    z1: float = 15.0  # m
    t0: float = 20.0  # s, start of the change
    duration: float = 40.0  # s
    speed: float = 1.0  # m/s, horizontal

    def __post_init__(self):
        _check_fields(self, positive=("duration", "speed"))

    def derivatives(self, t):
        h, h1, h2 = _smoothstep(t - self.t0, self.duration)
        dz = self.z1 - self.z0
        return (self.speed * t, self.z0 + dz * h, self.speed, dz * h1, 0.0, dz * h2)


def _smoothstep(t: float, T: float) -> tuple[float, float, float]:
    """The quintic smoothstep h = 10s^3 - 15s^4 + 6s^5, s = t / T clipped to [0, 1], and its first
    and second time derivatives: zero slope and curvature at both ends."""
    s = t / T
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    h = s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
    return h, 30.0 * s * s * (1.0 - s) ** 2 / T, 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (T * T)


@dataclasses.dataclass(frozen=True)
class Entry(Trajectory):
    """A path entered from depth z0: ``path`` offset by z0 - z_path(0) at t = 0, the offset fading out
    with the quintic smoothstep over ``duration`` (s); the path itself afterwards."""

    path: Trajectory
    z0: float = 7.0  # m, depth at t = 0
    duration: float = 40.0  # s

    def __post_init__(self):
        if not isinstance(self.path, Trajectory):
            raise ValueError(f"{type(self).__name__}.path must be a Trajectory, got {self.path!r}")
        for name in ("z0", "duration"):
            value = getattr(self, name)
            if not (isinstance(value, numbers.Real) and math.isfinite(value)) or (
                name == "duration" and value <= 0
            ):
                raise ValueError(
                    f"{type(self).__name__}.{name} must be a finite number{' > 0' * (name == 'duration')}, got {value!r}"
                )

    def derivatives(self, t):
        x, z, xd, zd, xdd, zdd = self.path.derivatives(t)
        h, h1, h2 = _smoothstep(t, self.duration)
        offset = self.z0 - self.path.derivatives(0.0)[1]
        return (x, z + offset * (1.0 - h), xd, zd - offset * h1, xdd, zdd - offset * h2)


@dataclasses.dataclass(frozen=True)
class LevelEntry(Trajectory):
    """A path entered level from depth z0: z = (1 - h) z0 + h z_path with the quintic smoothstep h
    over ``duration`` (s), so the entry starts level at z0 whatever the path's slope there (the
    path itself afterwards; x is the path's throughout)."""

    path: Trajectory
    z0: float = 7.0  # m, depth at t = 0
    duration: float = 60.0  # s

    __post_init__ = Entry.__post_init__

    def derivatives(self, t):
        x, z, xd, zd, xdd, zdd = self.path.derivatives(t)
        h, h1, h2 = _smoothstep(t, self.duration)
        gap = z - self.z0
        return (x, self.z0 + h * gap, xd, h * zd + h1 * gap, xdd, h * zdd + 2.0 * h1 * zd + h2 * gap)


@dataclasses.dataclass(frozen=True)
class Parametric(Trajectory):
    """A user-defined trajectory: each of the six callables maps t (s) to a float.

    The derivatives must be analytic (supplied by the user); they are not checked against
    finite differences at run time.
    """

    x: Callable[[float], float]
    z: Callable[[float], float]
    x_dot: Callable[[float], float]
    z_dot: Callable[[float], float]
    x_ddot: Callable[[float], float]
    z_ddot: Callable[[float], float]

    def __post_init__(self):
        for field in dataclasses.fields(self):
            if not callable(getattr(self, field.name)):
                raise ValueError(
                    f"Parametric.{field.name} must be callable, got {getattr(self, field.name)!r}"
                )

    def derivatives(self, t):
        values = []
        for field in dataclasses.fields(self):
            value = float(getattr(self, field.name)(t))
            if not math.isfinite(value):
                raise ValueError(f"Parametric.{field.name}({t!r}) is {value!r}, not a finite number")
            values.append(value)
        return tuple(values)


def path_speed(trajectory: Trajectory | None = None) -> float:
    """The path's horizontal speed at t = 0 (m/s), the speed of its straight-and-level trim;
    None: the tasks' default path, Section 4.2's sinusoid."""
    if trajectory is None:
        trajectory = Sinusoid()
    return float(trajectory.evaluate(0.0).x_d_dot)
