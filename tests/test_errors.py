"""The shared validators of xauv_mj/errors.py."""

import math

import numpy as np
import pytest

from xauv_mj.errors import all_finite, check_bool, check_positive


def test_check_positive_returns_the_float_and_names_a_bad_value():
    assert check_positive("speed", 1.5) == 1.5
    assert check_positive("speed", 2) == 2.0
    for bad in (0, -1.0, math.nan, math.inf, "fast", None, True):
        with pytest.raises(ValueError, match=r"speed must be a finite number > 0 \(m/s\), got"):
            check_positive("speed", bad, "m/s")


def test_check_bool_returns_the_bool_and_names_anything_else():
    assert check_bool("flag", True) is True
    assert check_bool("flag", np.bool_(False)) is False
    for bad in (0, 1, "yes", None):
        with pytest.raises(ValueError, match=f"flag must be True or False, got {bad!r}"):
            check_bool("flag", bad)


@pytest.mark.parametrize(
    "values",
    [
        np.array([0.1, -2.0, 3e300, -4e-320]),
        np.array([0.1, np.nan, 0.0]),
        np.array([np.inf, 1.0]),
        np.array([[1.0, 2.0], [3.0, -np.inf]]),
        np.array(5.0),
        np.array(np.nan),
        np.zeros(0),
        np.arange(5),
    ],
)
def test_all_finite_is_numpys_isfinite_all(values):
    assert all_finite(values) is bool(np.isfinite(values).all())
