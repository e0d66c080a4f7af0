"""Trajectories: analytic derivatives, U_d, v_d, v_d_dot and kappa (eqs. 5-9)."""

import math

import numpy as np
import pytest

from xauv_mj.control.paper.trajectory import (
    DepthChange,
    Entry,
    LevelEntry,
    Parametric,
    Sinusoid,
    StraightLine,
    path_point,
)


def _circle(R=20.0, w=0.05):
    # a circle of radius R run at speed R w, starting level and curving downward
    return Parametric(
        x=lambda t: R * math.sin(w * t),
        z=lambda t: R * (1.0 - math.cos(w * t)),
        x_dot=lambda t: R * w * math.cos(w * t),
        z_dot=lambda t: R * w * math.sin(w * t),
        x_ddot=lambda t: -R * w * w * math.sin(w * t),
        z_ddot=lambda t: R * w * w * math.cos(w * t),
    )


TRAJECTORIES = [
    Sinusoid(),
    StraightLine(gamma=0.2),
    DepthChange(),
    _circle(),
    Entry(Sinusoid(), 7.0, 40.0),
    LevelEntry(Sinusoid(), 7.0, 60.0),
]


def test_sinusoid_is_the_papers():
    tr = Sinusoid()
    for t in (0.0, 3.0, 47.5, 150.0):
        x, z = tr.reference(t)
        assert x == pytest.approx(t, abs=1e-12)
        assert z == pytest.approx(10.0 + math.sin(0.1 * t), abs=1e-12)
    p = tr.evaluate(0.0)
    # x_d' = 1, z_d' = 0.1: U_d = sqrt(1.01), v_d = atan(-0.1)
    assert p.U_d == pytest.approx(math.sqrt(1.01), rel=1e-12)
    assert p.v_d == pytest.approx(math.atan(-0.1), rel=1e-12)


def test_sinusoid_curvature_closed_form():
    # graph z(x) = 10 + sin(0.1 x): with our sign kappa = -z''/(1 + z'^2)^(3/2)
    tr = Sinusoid()
    for t in np.linspace(0, 150, 31):
        p = tr.evaluate(float(t))
        zp, zpp = 0.1 * math.cos(0.1 * t), -0.01 * math.sin(0.1 * t)
        assert p.kappa == pytest.approx(-zpp / (1 + zp * zp) ** 1.5, abs=1e-14)
        assert p.v_d_dot == pytest.approx(p.kappa * p.U_d, rel=1e-12)


@pytest.mark.parametrize("tr", TRAJECTORIES, ids=lambda t: type(t).__name__)
def test_derivatives_match_finite_differences(tr):
    # central differences with h = 1e-4 s are accurate to ~h^2 |x'''| < 1e-7 for these paths
    h = 1e-4
    for t in np.linspace(1.0, 120.0, 25):
        t = float(t)
        d = tr.derivatives(t)
        dp, dm = tr.derivatives(t + h), tr.derivatives(t - h)
        for i in range(4):
            assert d[i + 2] == pytest.approx((dp[i] - dm[i]) / (2 * h), abs=1e-6)
        p, pm, pn = tr.evaluate(t), tr.evaluate(t - h), tr.evaluate(t + h)
        assert p.v_d_dot == pytest.approx((pn.v_d - pm.v_d) / (2 * h), abs=1e-6)


def test_straight_line():
    tr = StraightLine(x0=1.0, z0=5.0, speed=2.0, gamma=0.3)
    p = tr.evaluate(4.0)
    assert (p.x_d, p.z_d) == pytest.approx((1 + 8 * math.cos(0.3), 5 + 8 * math.sin(0.3)), abs=1e-12)
    assert p.U_d == pytest.approx(2.0, rel=1e-12)
    assert p.v_d == pytest.approx(-0.3, abs=1e-12)  # descending path: negative path angle
    assert p.kappa == 0.0


def test_depth_change_is_smooth_and_reaches_target():
    tr = DepthChange(z0=10.0, z1=15.0, t0=20.0, duration=40.0)
    assert tr.reference(0.0)[1] == 10.0
    assert tr.reference(20.0)[1] == pytest.approx(10.0, abs=1e-12)
    assert tr.reference(40.0)[1] == pytest.approx(12.5, abs=1e-12)  # smoothstep symmetric about its midpoint
    assert tr.reference(60.0)[1] == pytest.approx(15.0, abs=1e-12)
    for t in (20.0, 60.0):  # slope and curvature vanish at both ends (quintic smoothstep)
        d = tr.derivatives(t)
        assert d[3] == pytest.approx(0.0, abs=1e-12)
        assert d[5] == pytest.approx(0.0, abs=1e-12)
    # peak vertical speed of the quintic: 15/8 * dz / T
    assert tr.derivatives(40.0)[3] == pytest.approx(15 / 8 * 5 / 40, rel=1e-12)


def test_parametric_circle_curvature():
    R = 20.0
    tr = _circle(R=R)
    for t in (0.0, 10.0, 30.0):
        p = tr.evaluate(t)
        assert abs(p.kappa) == pytest.approx(1.0 / R, rel=1e-12)
        assert p.U_d == pytest.approx(R * 0.05, rel=1e-12)


def test_zero_speed_is_rejected():
    with pytest.raises(ValueError, match="U_d"):
        path_point(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="speed"):
        StraightLine(speed=0.0)
    with pytest.raises(ValueError, match="duration"):
        DepthChange(duration=-1.0)


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: Sinusoid(speed=math.nan), "Sinusoid.speed"),
        (lambda: Sinusoid(omega=math.inf), "Sinusoid.omega"),
        (lambda: Sinusoid(depth="10"), "Sinusoid.depth"),
        (lambda: StraightLine(x0=math.nan), "StraightLine.x0"),
        (lambda: StraightLine(gamma=math.inf), "StraightLine.gamma"),
        (lambda: DepthChange(z1=math.nan), "DepthChange.z1"),
        (lambda: DepthChange(duration=-1.0), "DepthChange.duration"),
        (lambda: Parametric(*([math.sin] * 5), 1.0), "Parametric.z_ddot"),
    ],
)
def test_bad_fields_are_named_when_the_trajectory_is_built(make, field):
    # before: Sinusoid(speed=nan) built, Sinusoid(omega=inf) failed later with "math domain
    # error", StraightLine(x0=nan) only inside the allocator
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        make()


@pytest.mark.parametrize("t", [math.nan, math.inf, None])
def test_bad_time_is_named(t):
    tr = Sinusoid()
    with pytest.raises(ValueError, match="trajectory time t"):
        tr.reference(t)
    with pytest.raises(ValueError, match="trajectory time t"):
        tr.evaluate(t)


def test_parametric_non_finite_value_is_named():
    tr = Parametric(lambda t: t, math.cos, lambda t: 1.0, math.sin, lambda t: 0.0, lambda t: math.nan)
    with pytest.raises(ValueError, match=r"Parametric\.z_ddot"):
        tr.evaluate(1.0)


def test_entry_starts_at_its_depth_and_is_the_path_after_its_duration():
    """Entry from 7 m onto the sinusoid over 40 s: 7 m at t = 0 with the path's slope, the path
    exactly from 40 s on (the smoothstep is 1 there, its derivatives 0)."""
    path = Sinusoid()
    entry = Entry(path, z0=7.0, duration=40.0)
    assert entry.reference(0.0) == (0.0, 7.0)
    assert entry.derivatives(0.0)[3] == path.derivatives(0.0)[3]
    for t in (40.0, 55.0, 150.0):
        assert entry.derivatives(t) == path.derivatives(t)
    assert 7.0 < entry.reference(20.0)[1] < path.reference(20.0)[1]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(path="sinusoid"), "Entry.path"),
        (dict(path=Sinusoid(), z0=math.nan), "Entry.z0"),
        (dict(path=Sinusoid(), duration=0.0), "Entry.duration"),
    ],
)
def test_entry_names_bad_fields(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Entry(**kwargs)


def test_level_entry_starts_level_at_its_depth_and_is_the_path_after_its_duration():
    """LevelEntry from 7 m onto the sinusoid over 60 s: 7 m and level at t = 0 (the sinusoid
    descends at 0.1 m/s there), the path exactly from 60 s on; its steepest descent over the
    entry, 5.48 deg (on a 0.05 s grid, to 0.01 deg), is below the sinusoid's own atan(0.1) = 5.71."""
    path = Sinusoid()
    entry = LevelEntry(path, z0=7.0, duration=60.0)
    assert entry.reference(0.0) == (0.0, 7.0) and entry.derivatives(0.0)[3] == 0.0
    for t in (60.0, 75.0, 150.0):
        assert entry.derivatives(t) == path.derivatives(t)
    steepest = max(math.atan2(entry.derivatives(t)[3], 1.0) for t in np.arange(0.0, 60.0, 0.05))
    assert math.degrees(steepest) == pytest.approx(5.48, abs=0.01) and steepest < math.atan(0.1)
    with pytest.raises(ValueError, match="LevelEntry.duration"):
        LevelEntry(path, duration=-1.0)
