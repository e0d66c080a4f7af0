"""The reward kernel against its readable form, dm_control's gaussian rewards.tolerance."""

import math

import numpy as np
import pytest
from dm_control.utils import rewards

from xauv_mj.tasks.reward_kernel import GaussianTolerance
from xauv_mj.vehicle.params import HullGeometry


@pytest.mark.parametrize("bounds", [(0.0, 0.05), (-1.0, 2.0), (0.3, 0.3)])
# The task's own margin (one hull length) and value, then others.
@pytest.mark.parametrize("margin, value_at_margin", [(HullGeometry().length, 0.1), (0.2, 0.5), (10.0, 1e-6)])
def test_kernel_equals_rewards_tolerance(bounds, margin, value_at_margin):
    kernel = GaussianTolerance(*bounds, margin=margin, value_at_margin=value_at_margin)
    rng = np.random.default_rng(0)
    xs = np.concatenate(
        [
            rng.uniform(bounds[0] - 5 * margin, bounds[1] + 5 * margin, 500),
            [bounds[0], bounds[1], bounds[0] - margin, bounds[1] + margin, math.nextafter(bounds[1], 9.0)],
        ]
    )
    for x in xs.tolist():
        expected = rewards.tolerance(
            x, bounds=bounds, margin=margin, sigmoid="gaussian", value_at_margin=value_at_margin
        )
        # The same operations, but numpy's exp, log and sqrt may differ from libm's in the last bit
        # (eps = 2.2e-16): a relative error eps in the exponent a = -0.5 (d scale)^2 becomes
        # |a| eps in exp(a), which is at most eps / e absolutely. Two ulps of slack for each.
        exponent = math.log(expected) if expected > 0.0 else -745.0
        assert kernel(x) == pytest.approx(expected, rel=4.5e-16 * (1.0 + abs(exponent)), abs=1e-300)
        assert abs(kernel(x) - expected) <= 4.5e-16


def test_kernel_follows_rewards_tolerance_at_infinite_and_nan_errors():
    kernel = GaussianTolerance(0.0, 0.05, margin=1.6, value_at_margin=0.1)
    for x in (math.inf, -math.inf):
        assert kernel(x) == 0.0 == rewards.tolerance(x, bounds=(0.0, 0.05), margin=1.6)
    assert math.isnan(kernel(math.nan)) and math.isnan(
        rewards.tolerance(math.nan, bounds=(0.0, 0.05), margin=1.6)
    )
    unbounded = GaussianTolerance(0.0, math.inf, margin=1.6)
    assert unbounded(1e300) == 1.0 == rewards.tolerance(1e300, bounds=(0.0, math.inf), margin=1.6)


def test_kernel_gives_its_value_at_one_margin_and_one_inside():
    kernel = GaussianTolerance(0.0, 0.05, margin=1.6, value_at_margin=0.1)
    assert kernel(0.0) == kernel(0.05) == 1.0
    assert kernel(0.05 + 1.6) == pytest.approx(0.1, rel=1e-15)
    assert kernel(-1.6) == pytest.approx(0.1, rel=1e-15)


@pytest.mark.parametrize(
    "kwargs, named",
    [
        (dict(lower=1.0, upper=0.0, margin=1.0), "1.0"),
        (dict(lower=0.0, upper=1.0, margin=0.0), "margin"),
        (dict(lower=0.0, upper=1.0, margin=1.0, value_at_margin=1.0), "value_at_margin"),
        (dict(lower=0.0, upper=1.0, margin=math.nan), "nan"),
    ],
)
def test_bad_parameters_are_named(kwargs, named):
    with pytest.raises(ValueError, match=named):
        GaussianTolerance(**kwargs)
