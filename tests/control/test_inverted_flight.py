"""Inverted flight: the observation in the virtual frame, the launch, and case 7 flown inverted."""

import collections
import dataclasses
import math

import numpy as np
import pytest

from xauv_mj.control import registry
from xauv_mj.control.paper.controllers import ControlOptions
from xauv_mj.control.policy import ControllerPolicy
from xauv_mj.control.six_dof.inverted_flight import (
    InvertedFlightPolicy,
    inverted_launch,
    virtual_observation,
)
from xauv_mj.experiments import simulate as runner
from xauv_mj.tasks import mujoco_6dof
from xauv_mj.tasks.common import make_environment
from xauv_mj.tasks.scenarios import SCENARIOS

DEG = math.pi / 180


def test_the_observation_in_the_virtual_frame():
    """Roll pi - 0.1 is virtual roll -0.1; q and r change sign; fins swap 1 <-> 3, 2 <-> 4 reversed;
    position, pitch, p and the lateral deviation are unchanged."""
    obs = collections.OrderedDict(
        time=np.array(1.0),
        position=np.array([1.0, 7.0]),
        pitch=np.array(-0.08),
        pitch_rate=np.array(0.02),
        fin_angles=np.array([0.1, 0.2, 0.3, 0.4]),
        lateral=np.array(0.5),
        heading=np.array(0.01),
        roll=np.array(math.pi - 0.1),
        roll_rate=np.array(0.03),
        yaw_rate=np.array(0.04),
    )
    v = virtual_observation(obs)
    assert float(v["roll"]) == pytest.approx(-0.1, abs=1e-12)
    assert float(v["pitch_rate"]) == -0.02 and float(v["yaw_rate"]) == -0.04
    np.testing.assert_array_equal(v["fin_angles"], [-0.3, -0.4, -0.1, -0.2])
    for key in ("position", "pitch", "lateral", "heading", "roll_rate", "time"):
        np.testing.assert_array_equal(v[key], obs[key])


def test_case7_is_launched_at_its_inverted_trim_on_the_path():
    """At the inverted trim of the sinusoid's 5.71 deg descent at t = 0 (atan 0.1), with its angle
    of attack: theta = gamma - alpha nose-down, w = U sin(alpha)."""
    scenario, roll = inverted_launch(SCENARIOS["case7"], 1.0)
    x, z, theta, u, w, q = scenario.initial_state
    assert (x, z, q) == (0.0, 7.0, 0.0)  # the paper's position
    assert theta == pytest.approx(-9.76 * DEG, abs=0.01 * DEG)
    assert math.atan2(w, u) == pytest.approx(4.04 * DEG, abs=0.01 * DEG)
    assert math.hypot(u, w) == pytest.approx(1.0, abs=1e-12)  # the path speed
    assert roll == pytest.approx(-175.78 * DEG, abs=0.01 * DEG)
    with pytest.raises(ValueError, match="no inverted launch.*fin limit binds"):
        inverted_launch(dataclasses.replace(SCENARIOS["case7"], stuck_fins=((1, -30 * DEG),)), 1.0)


def _env(name, time_limit, **kwargs):
    return make_environment(
        SCENARIOS[name], mujoco_6dof.make_physics, free=True, random=0, time_limit=time_limit, **kwargs
    )


def test_auto_flies_inverted_from_a_start_rolled_over_and_upright_otherwise():
    # Case 7 has no upright trim at 1 m/s: rolled over at launch, auto flies it inverted; launched
    # upright (the environment as given), it flies the best upright mode (no trim at 1.4 m/s: the
    # trim-scheduled hold), and the inverted policy itself asks for the launch it needs.
    assert isinstance(
        registry.make_policy("auto", _env("case7", 1.0, initial_roll=math.pi)), InvertedFlightPolicy
    )
    upright = registry.make_policy("auto", _env("case7", 1.0))
    assert isinstance(upright, ControllerPolicy) and upright.plan.policy == "trim_schedule"
    with pytest.raises(ValueError, match="launched rolled over"):
        registry.make_policy("inverted", _env("case7", 1.0))


def test_options_are_a_mapping_whose_fields_win_over_the_launch():
    env = _env("case7", 1.0, initial_roll=math.pi)
    policy = InvertedFlightPolicy.for_environment(env, options={"u_hat0": 0.25})
    options = policy.inner.controller.options
    assert options.u_hat0 == 0.25  # given
    assert options.w_hat0 == -SCENARIOS["case7"].initial_state[4]  # the launch's, in the virtual frame
    with pytest.raises(ValueError, match="mapping of ControlOptions fields"):
        InvertedFlightPolicy.for_environment(env, options=ControlOptions())


@pytest.mark.parametrize("name", ["case5", "case7"])
def test_flown_inverted_tracks_the_sinusoid(name):
    """Fin 1 stuck at +10 / +30 deg has no upright trim at 1 m/s (the upright error grows to 7.5 /
    50.9 m at 150 s). Launched rolled over at the inverted trim of the path's angle, it stays
    inverted (|roll| > 170 deg) and, over 50-60 s, tracks within the issue's 2 cm mean and 20 cm
    lateral (measured over 50-150 s: docs/six_dof.md). Case 5, 8.7 deg of margin,
    fell back upright within 5 s before the launch and the hold started at the trim."""
    scenario, roll = inverted_launch(SCENARIOS[name].with_time_limit(60.0), 1.0)
    env = make_environment(scenario, mujoco_6dof.make_physics, free=True, random=0, initial_roll=roll)
    log = runner.run_episode(env, InvertedFlightPolicy.for_environment(env))
    assert np.min(np.abs(log["roll"])) > 170 * DEG
    steady = log["t"] >= 50.0 - 1e-9
    error = np.sqrt(log["e_x"] ** 2 + log["e_z"] ** 2 + log["y"] ** 2)[steady]
    assert error.mean() < 0.02 and np.abs(log["y"][steady]).max() < 0.2
