"""The reproduction's choice of inverted pairs to fly, and the reason it gives for the others."""

from xauv_mj.control.six_dof.modes import LEVEL_ENTRY_DURATION
from xauv_mj.experiments.reproduction.six_dof import _launch, flyable_inverted_pair
from xauv_mj.experiments.reproduction.six_dof_report import _unflown_reason, pairs_errors_figure


def _row(stuck, margin=11.7, sinusoid_margin=8.3, branch="inverted"):
    return {
        "stuck": stuck,
        "speed": 1.0,
        "feasible": True,
        "branch": branch,
        "margin": margin,
        "sinusoid_feasible": sinusoid_margin >= 0.0,
        "sinusoid_margin": sinusoid_margin,
        "sinusoid_phase": 0.0,
    }


def test_the_tied_inverted_pairs_with_a_trim_on_the_path_are_flown():
    assert flyable_inverted_pair(_row({"1": 15.0, "2": -15.0}))  # yaw tied: roll steering
    assert flyable_inverted_pair(_row({"3": 30.0, "4": -15.0}))
    assert flyable_inverted_pair(_row({"1": 15.0, "4": -15.0}))  # pitch tied: the LQG
    assert flyable_inverted_pair(_row({"2": -30.0, "3": 15.0}))
    assert not flyable_inverted_pair(_row({"3": 0.0, "4": -30.0}, 0.7, -2.2))  # none on the descent
    assert not flyable_inverted_pair(_row({"1": 15.0, "2": -15.0}, branch="upright"))
    assert _launch(_row({"1": 15.0, "2": -15.0})) == {"inverted": True}
    assert _launch(_row({"1": 5.0}, 3.7, 0.8)) == {"inverted": True, "level_entry": LEVEL_ENTRY_DURATION}
    assert _launch(_row({"1": 10.0}, 8.7, 5.8)) == {"inverted": True}
    assert _launch(_row({"1": -10.0}, branch="upright")) == {}


def test_each_unflown_pair_is_named_with_its_reason():
    path = _unflown_reason(_row({"3": 0.0, "4": -30.0}, 0.7, -2.24))
    assert "need 2.2 deg beyond the limit" in path
    diagonal = _unflown_reason(_row({"1": 30.0, "3": 0.0}, 10.5, 5.0))
    assert "diagonal" in diagonal


def test_the_pairs_errors_figure_draws_the_flown_pairs(tmp_path):
    """The achieved-error heat map beside the pairs' map: a PNG at the path it returns."""
    runs = [{"stuck": {"1": 15.0, "2": -15.0}, "speed": 1.0, "time_limit": 100.0, "mean": 0.014}]
    path = pairs_errors_figure(tmp_path / "pairs_errors.png", runs)
    assert path.endswith("pairs_errors.png") and (tmp_path / "pairs_errors.png").stat().st_size > 1000
