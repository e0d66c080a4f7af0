"""The noise-robust option: eq. (14)'s smoothed pole, the slewed fin commands, the realistic target."""

import math

import numpy as np
import pytest

from xauv_mj import tasks
from xauv_mj.control import noise_robust, registry
from xauv_mj.control.noise_robust import (
    FIN_SLEW_LIMIT,
    noise_robust_lateral_gains,
)
from xauv_mj.control.paper import guidance
from xauv_mj.control.paper.controllers import CONTROLLERS, ControlOptions
from xauv_mj.control.six_dof.lateral import LateralGains
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.simulate import simulate
from xauv_mj.sensors.presets import REALISTIC

_DEG = math.pi / 180.0


def test_f_regularized_is_the_printed_quotient_away_from_its_pole():
    v_e, eps = 0.3, 0.01
    for v_los in (0.0, 0.5, -0.4):  # |e| >= 0.2 = 20 eps: within (eps/e)^2 = 0.25 % of the printed f
        assert guidance.f_regularized(v_e, v_los, eps) == pytest.approx(
            guidance.f_printed(v_e, v_los), rel=(eps / (v_e - v_los)) ** 2 * 1.01
        )
    assert guidance.f_regularized(v_e, v_e, eps) == 0.0  # continuous through the printed 0 branch
    # Bounded by |sin v_e| / (2 eps), reached at e = +-eps.
    peak = guidance.f_regularized(v_e, v_e - eps, eps)
    assert peak == pytest.approx(math.sin(v_e) / (2 * eps), rel=1e-12)
    grid = np.linspace(-1.0, 1.0, 2001)
    assert max(abs(guidance.f_regularized(v_e, v_e - e, eps)) for e in grid) <= peak * (1 + 1e-12)


@pytest.mark.parametrize(
    "kwargs,message",
    [
        (dict(fin_slew_limit=0.0), "fin_slew_limit must be > 0"),
        (dict(fin_slew_limit=-1.0), "fin_slew_limit must be > 0"),
        (dict(f_reg=0.0), "f_reg must be > 0"),
        (dict(f_los="smooth"), "f_los must be one of"),
    ],
)
def test_bad_noise_robust_options_are_refused_by_name(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ControlOptions(**kwargs)


def _realistic_run(time_limit, plant="mujoco"):
    return simulate(Episode("nominal", plant, "robust", 0, time_limit, "realistic")).log


def test_the_variant_meets_the_realistic_target_with_servo_feasible_commands():
    """Planar plant, realistic preset, seed 0: docs/sensors.md measures 0.065 m mean error
    after 50 s (x 5.2 cm, z 2.8 cm) against PID's 1.47 m; the bound 0.15 m leaves room for another
    platform's rounding while staying 4x below the 0.6 m = 3 x the acoustic fix's noise. Depth is
    held to the issue's target itself, 3 x the pressure sensor's 1 cm (seeds 0-2: 2.0-2.8 cm)."""
    log = _realistic_run(120.0)
    t = log["t"]
    steady = t >= 50.0
    assert log["error"][steady].mean() < 0.15
    assert np.abs(log["e_z"][steady]).mean() < 3 * REALISTIC.depth_noise
    # The commands themselves never ask more than the servo's 30 deg/s (the slew inside the law).
    rate = np.abs(np.diff(log["fins_cmd"], axis=0)) / np.diff(t)[:, None]
    assert rate.max() <= FIN_SLEW_LIMIT * (1 + 1e-9)


def test_the_registry_serves_the_variant_as_robust_beside_the_paper_controllers():
    env = tasks.load("mujoco", "nominal", task_kwargs={"time_limit": 1.0})
    policy = registry.make_policy("robust", env)
    assert policy.name == "proposed"
    assert policy.controller.options == noise_robust.noise_robust_options()
    assert policy.controller.gains == noise_robust.noise_robust_gains()
    assert {"robust", *CONTROLLERS} <= set(registry.NAMES)
    with pytest.raises(ValueError, match="'lqr'"):
        registry.make_policy("lqr", env)


def test_the_variant_damps_roll_less_and_holds_depth_on_the_6dof_plant():
    """The hold's roll damping ratio 0.3 instead of its design 0.7: k_p = 2 zeta omega_0 J_x scales
    by 3/7. Realistic preset, seed 0, after 50 s: docs/sensors.md measures 0.053 m
    mean error and 2.3 cm depth (with zeta 0.7 and the former constant-velocity x, y filter:
    0.100 m and 7.9 cm, the fins at the rate limit 56 % of the time); the depth bound 5 cm sits
    between the two, the mean-error bound is the planar one."""
    assert noise_robust_lateral_gains().k_p == pytest.approx(LateralGains().k_p * 0.3 / 0.7, rel=1e-12)
    log = _realistic_run(120.0, "mujoco-6dof")
    steady = log["t"] >= 50.0
    assert log["error"][steady].mean() < 0.15
    assert np.abs(log["e_z"][steady]).mean() < 0.05
