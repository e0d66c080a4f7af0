"""Inverted flight entered level: the single fin with the least launch margin holds inverted."""

import math

import numpy as np

from xauv_mj.control.paper.trajectory import Sinusoid
from xauv_mj.control.six_dof.inverted_flight import (
    LEVEL_ENTRY_DURATION,
    InvertedFlightPolicy,
    entry_path,
    inverted_launch,
)
from xauv_mj.experiments import simulate as runner
from xauv_mj.tasks import mujoco_6dof
from xauv_mj.tasks.common import make_environment
from xauv_mj.tasks.scenarios import Scenario

DEG = math.pi / 180


def _run(time_limit, level_entry):
    scenario = Scenario("fin1_+5", "fin 1 at +5 deg", stuck_fins=((1, 5 * DEG),), time_limit=time_limit)
    path = entry_path(Sinusoid(), scenario.initial_state[1], level=level_entry) if level_entry else None
    scenario, roll = inverted_launch(scenario, 1.0, trajectory=path)
    env = make_environment(scenario, mujoco_6dof.make_physics, free=True, random=0, initial_roll=roll)
    return runner.run_episode(env, InvertedFlightPolicy.for_environment(env, level_entry=level_entry))


def test_fin1_at_5_deg_entered_level_holds_inverted_through_the_descent():
    """Fin 1 at +5 deg has only an inverted trim at 1 m/s, with 0.4 deg of margin on the sinusoid's
    5.7 deg descent at t = 0 and none beyond about 6.5 deg. Launched there on the smooth entry it
    falls back upright within 7 s (below); launched level and entered level over 60 s it stays
    inverted (|roll| > 170 deg) through the next steepest descent (omega t = 2 pi, 62.8 s) and
    tracks within the issue's 2 cm over 50-70 s (measured over 50-100 s: 5.1 mm, docs/six_dof.md)."""
    log = _run(70.0, LEVEL_ENTRY_DURATION)
    assert np.min(np.abs(log["roll"])) > 170 * DEG
    steady = log["t"] >= 50.0 - 1e-9
    error = np.sqrt(log["e_x"] ** 2 + log["e_z"] ** 2 + log["y"] ** 2)[steady]
    assert error.mean() < 0.02 and np.abs(log["y"][steady]).max() < 0.2


def test_fin1_at_5_deg_on_the_smooth_entry_falls_back():
    log = _run(8.0, None)
    assert np.min(np.abs(log["roll"])) < 90 * DEG
