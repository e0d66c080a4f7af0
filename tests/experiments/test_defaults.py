"""The default commands give the best the project knows: ``auto``'s targets, measured on 150 s episodes.

Each target is the issue's, on the position error of every front end (3-D on the 6-DOF plant,
lateral deviation included), mean over t >= 50 s: cases 5-7 on the 6-DOF plant within 2 cm
(flown inverted, measured 0.15-0.21 cm), the DVL failure within 15 cm (the noise-robust variant,
measured 12.3 cm), the cross current on the 6-DOF plant within 2 cm (the integral LOS, measured
1.0 cm), and the nominal run on every plant within 1 % of the paper's controller (auto flies it:
the two agree to rounding). docs/reproduction/REPORT.md tabulates the same runs.
"""

import pytest

from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.measures import summary
from xauv_mj.experiments.reproduction.defaults import DEFAULT_RUNS, NOMINAL_TOLERANCE
from xauv_mj.experiments.simulate import simulate

EXPECTED_MODE = {
    "nominal": "proposed",
    "case5": "inverted",
    "case6": "inverted",
    "case7": "inverted",
    "dvl_failure": "robust",
    "cross_current": "proposed",
}


def _row(task, plant, policy="auto"):
    return summary(simulate(Episode(task, plant, policy), record="tracking"))


@pytest.mark.parametrize("task, plant, target", DEFAULT_RUNS)
def test_the_default_policy_meets_its_target(task, plant, target):
    row = _row(task, plant)
    assert row["status"] == "ok" and row["flown"] == EXPECTED_MODE[task]
    if target is None:
        paper = _row(task, plant, "proposed")
        assert row["AVE"] == pytest.approx(paper["AVE"], rel=NOMINAL_TOLERANCE)
    else:
        assert row["AVE"] <= target


def test_the_lateral_deviation_counts_in_the_error_every_front_end_reports():
    """The cross current with the paper's controller and the plain LOS: 1.80 m off the path
    sideways (Delta_h x 0.3, docs/six_dof.md), which the vertical-plane error would hide
    (0.7 cm). 1 %: the settled offset to the hold's own tolerance."""
    row = _row("cross_current", "mujoco-6dof", "proposed")
    assert row["AVE"] == pytest.approx(1.80, rel=0.01)
    assert row["AVE_y"] == pytest.approx(1.80, rel=0.01)
    assert row["AVE_vertical"] < 0.02
