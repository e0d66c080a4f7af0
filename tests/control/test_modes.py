"""The 6-DOF flight modes read off the trim map, and auto's choice and launch from them.

Known answers from the map (docs/six_dof.md): fin 2 at -5 deg has an upright trim at 1 m/s; case 5
(fin 1 at +10 deg) has only an inverted one, with 5.8 deg of margin along the sinusoid; fin 1 at
+5 deg only an inverted one with 0.8 deg there, below the 5 deg that the smooth entry needs, so it
is entered level; fins 1 at -30 and 3 at +30 deg have no trim at all, and none at 1.4 m/s either.
"""

import math

import pytest

from xauv_mj import tasks
from xauv_mj.control import registry
from xauv_mj.control.paper.trajectory import Sinusoid
from xauv_mj.control.six_dof import modes

_DEG = math.pi / 180.0


def _mode(stuck_deg, **kwargs):
    return modes.choose_mode({f: a * _DEG for f, a in stuck_deg.items()}, Sinusoid(), **kwargs)


def test_an_upright_trim_is_flown_upright_on_the_trim_schedule():
    mode = _mode({2: -5.0})
    assert (mode.policy, dict(mode.options), mode.inverted) == ("trim_schedule", {}, False)


def test_only_an_inverted_trim_is_flown_inverted_entered_level_where_the_path_leaves_little_margin():
    case5 = _mode({1: 10.0})
    assert (case5.policy, dict(case5.options), case5.inverted) == ("inverted", {}, True)
    assert "5.8 deg of margin" in case5.reason
    thin = _mode({1: 5.0})
    assert dict(thin.options) == {"level_entry": modes.LEVEL_ENTRY_DURATION}
    # launched upright, the inverted trim cannot be flown: case 5 has an upright trim at 1.4 m/s
    upright = _mode({1: 10.0}, can_invert=False)
    assert upright.policy == "speed_bursts" and not upright.inverted


def test_no_trim_at_all_degrades_to_the_plain_hold_and_says_why():
    mode = _mode({1: -30.0, 3: 30.0})
    assert mode.policy == "trim_schedule" and mode.reason.startswith("degraded: no upright trim")


def test_auto_launches_the_level_entry_on_the_level_trim():
    """With the level entry the path's angle at t = 0 is 0: the launch is the level inverted trim
    (its pitch), not the 5.7 deg descent's, so the policy flies the path it was launched onto."""
    env = tasks.load("mujoco-6dof", "stuck", task_kwargs={"fins": {1: 5.0}, "time_limit": 1.0})
    plan = registry.choose(env)
    assert plan.policy == "inverted" and plan.options == {"level_entry": modes.LEVEL_ENTRY_DURATION}
    level = registry.launch_options("inverted", env, level_entry=modes.LEVEL_ENTRY_DURATION)
    smooth = registry.launch_options("inverted", env)
    assert plan.launch == level
    assert level["initial_state"][2] != pytest.approx(smooth["initial_state"][2], abs=1e-3)
    assert abs(level["initial_roll"]) > math.pi / 2
