"""Water currents: a steady field in the inertial frame, constant plus a depth profile.

The hydrodynamics use the velocity relative to the water, nu_r = nu - nu_c, where nu_c is the
current's velocity in body axes (docs/currents.md). With the field V_c(z) (paper inertial frame:
x forward, y starboard, z down), the body-frame derivative of nu_c that the added mass needs is

    d/dt nu_c = -omega x nu_c + R^T V_c'(z) z_dot,

the first term from the body's rotation, the second (the shear) from the vehicle crossing the
depth profile. A uniform field has no shear, and then the motion relative to the water is the
motion without current (tests/vehicle/test_currents.py).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from xauv_mj.errors import check_finite

# m/s: no ocean current runs faster (the fastest tidal races reach about 5 m/s); a larger value
# is a mistake (a unit, a typo) that the hydrodynamics would turn into overflowing loads.
MAX_CURRENT = 10.0


def _check_speed(name: str, v: np.ndarray) -> None:
    check_finite(name, v)
    if math.hypot(*v) > MAX_CURRENT:
        raise ValueError(
            f"{name} must be at most {MAX_CURRENT:g} m/s, got {tuple(float(x) for x in v)!r} m/s"
        )


@dataclasses.dataclass(frozen=True)
class CurrentField:
    """A steady current, m/s in the paper's inertial frame: ``velocity`` plus a depth profile.

    ``profile`` is a tuple of (depth m, (vx, vy, vz) m/s) knots added to ``velocity``, linear
    between knots and held beyond the first and the last; empty means a uniform current.
    """

    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    profile: tuple[tuple[float, tuple[float, float, float]], ...] = ()

    def __post_init__(self):
        v = np.asarray(self.velocity, dtype=float)
        if v.shape != (3,):
            raise ValueError(f"current velocity must be (vx, vy, vz) m/s, got {self.velocity!r}")
        _check_speed("current velocity", v)
        object.__setattr__(self, "velocity", tuple(float(x) for x in v))
        knots = []
        for knot in self.profile:
            try:
                depth, vel = knot
                vel = np.asarray(vel, dtype=float)
                depth = float(depth)
            except (TypeError, ValueError):
                raise ValueError(
                    f"current profile knot must be (depth, (vx, vy, vz)), got {knot!r}"
                ) from None
            if vel.shape != (3,):
                raise ValueError(f"current profile velocity must be (vx, vy, vz) m/s, got {knot!r}")
            check_finite("current profile depth", depth)
            _check_speed("current profile velocity", vel)
            knots.append((depth, tuple(float(x) for x in vel)))
        depths = [d for d, _ in knots]
        if any(b <= a for a, b in zip(depths, depths[1:])):
            raise ValueError(f"current profile depths must increase, got {depths!r}")
        object.__setattr__(self, "profile", tuple(knots))

    @property
    def uniform(self) -> bool:
        """True without a depth profile (no shear)."""
        return not self.profile

    @property
    def zero(self) -> bool:
        """True if the water is still everywhere."""
        return self.uniform and not any(self.velocity)

    def at(self, depth: float) -> tuple[np.ndarray, np.ndarray]:
        """(V_c, dV_c/dz) at ``depth`` (m), inertial frame, m/s and 1/s."""
        v = np.array(self.velocity)
        if not self.profile:
            return v, np.zeros(3)
        depths = np.array([d for d, _ in self.profile])
        table = np.array([k for _, k in self.profile])
        v = v + np.array([np.interp(depth, depths, table[:, j]) for j in range(3)])
        i = int(np.searchsorted(depths, depth, side="right"))
        if i == 0 or i == len(depths):
            return v, np.zeros(3)
        return v, (table[i] - table[i - 1]) / (depths[i] - depths[i - 1])


def check_current(current) -> CurrentField | None:
    """``current`` as a CurrentField (a 3-vector is a uniform one); None or a zero current gives None."""
    if current is None:
        return None
    if not isinstance(current, CurrentField):
        current = CurrentField(velocity=current)
    return None if current.zero else current


def check_planar_current(current: CurrentField | None) -> CurrentField | None:
    """ValueError if ``current`` has a sideways (y) component, which a vertical-plane plant cannot feel."""
    if current is None:
        return None
    ys = [current.velocity[1]] + [v[1] for _, v in current.profile]
    if any(ys):
        raise ValueError(f"a vertical-plane plant takes no sideways current, got vy = {ys!r} m/s")
    return current
