"""Parameters: Table 1 as printed, the errata defaults, and the X-fin geometry against Table 1."""

import dataclasses
import math

import numpy as np
import pytest

from xauv_mj.vehicle.params import FinGeometry, HullGeometry, VehicleParams


def test_defaults_apply_errata_and_printed_reading_is_reachable():
    p, printed = VehicleParams(), VehicleParams.as_printed()
    assert p.x_b == 0.0 and not p.fq_as_printed
    assert printed.x_b == -0.611 and printed.fq_as_printed


def test_params_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        VehicleParams().m = 1.0  # type: ignore[misc]


def test_derived_inertias_match_table_1():
    p = VehicleParams()
    # Exact sums of Table 1 entries; only floating-point rounding separates them.
    assert p.m_u == pytest.approx(31.41, abs=1e-12)
    assert p.m_w == pytest.approx(65.98, abs=1e-12)
    assert p.I_q == pytest.approx(8.33, abs=1e-12)


def test_fin_geometry_reproduces_table_1_fin_coefficients():
    """k u^2 delta sigma t at (x_hinge, r e_r) gives Table 1's Z and M rows, signs - + - +."""
    p, g = VehicleParams(), FinGeometry()
    z = np.array([g.k_lift * g.tangent(i)[2] for i in range(4)])
    m = -g.x_hinge * z  # M = z F_x - x F_z with F_x = 0
    # Table 1 prints four or five significant figures; 4.82 cos 45 = 3.40825 rounds to 3.4083.
    np.testing.assert_allclose(z, p.Z_fins, atol=1e-4)
    np.testing.assert_allclose(m, p.M_fins, atol=1e-3)


@pytest.mark.parametrize(
    "mode, zero_axes",
    [
        ((-1, 1, -1, 1), ("Y", "K", "N")),  # heave + pitch only
        ((1, 1, 1, 1), ("Z", "K", "M")),  # sway + yaw only
        ((1, 1, -1, -1), ("Y", "Z", "M", "N")),  # roll only
        ((1, -1, -1, 1), ("Y", "Z", "K", "M", "N")),  # no net force or moment
    ],
)
def test_fin_modes_of_vehicle_notes(mode, zero_axes):
    g = FinGeometry()
    wrench = np.zeros(6)  # X Y Z K M N
    for i, s in enumerate(mode):
        f = g.k_lift * s * g.tangent(i)
        r = np.array([g.x_hinge, 0.0, 0.0]) + g.r_cp * g.radial(i)
        wrench[:3] += f
        wrench[3:] += np.cross(r, f)
    names = "XYZKMN"
    for axis in zero_axes:
        assert wrench[names.index(axis)] == pytest.approx(0.0, abs=1e-12)
    if len(zero_axes) < 6 - 1:  # every mode but the drag-only one produces a wrench
        assert np.max(np.abs(wrench)) > 1.0


def test_hull_profile_is_remus_sized():
    h = HullGeometry()
    assert h.length == pytest.approx(1.3327, abs=1e-4)  # Prestero: 1.33 m
    s = np.linspace(0.0, h.length, 400)
    r = h.radius(s)
    assert r.max() == pytest.approx(h.d / 2, abs=1e-12)
    assert r[0] < 0.05 and r[-1] < 0.02  # nose tip and tail end are narrow
    # Volume of revolution near the 0.0315 m^3 of docs/vehicle.md (the 2% covers the profile sampling).
    vol = np.trapezoid(math.pi * r**2, s)
    assert vol == pytest.approx(0.0315, rel=0.03)
