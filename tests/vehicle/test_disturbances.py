"""Disturbance cases 1-3 of Section 4.3 at hand-computed points."""

import math

import pytest

from xauv_mj.vehicle.disturbances import disturbance_case


def test_case1_at_t0():
    assert disturbance_case(1)(0.0, 1.0, 0.0, 0.0) == pytest.approx((0.01, 0.0, 0.01), abs=1e-15)


def test_case2_is_state_dependent():
    d = disturbance_case(2)
    # At t = 0: sin terms vanish, cos terms are 1.
    assert d(0.0, 1.0, 0.5, 0.2) == pytest.approx(
        (0.03 + 0.03 - 0.01, 0.03 + 0.03 * 0.25 - 0.01, 0.03 + 0.03 * 0.04 + 0.01), abs=1e-15
    )


def test_case3_switches_at_75s():
    d = disturbance_case(3)
    before = d(74.999, 1.0, 0.1, 0.0)
    assert before[0] == pytest.approx(0.03 * math.sin(0.1 * 74.999 - 0.1), abs=1e-15)
    after = d(75.0, 1.0, 0.1, 0.0)
    assert after[0] == pytest.approx(0.03 * math.cos(7.5) + 0.04 * math.sin(15.0) + 0.03 - 0.03, abs=1e-15)


def test_none_is_zero():
    assert disturbance_case(0)(3.0, 1.0, 1.0, 1.0) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("bad", [4, -1, "2", None])
def test_unknown_case_names_the_value(bad):
    with pytest.raises(ValueError, match=repr(bad)):
        disturbance_case(bad)
