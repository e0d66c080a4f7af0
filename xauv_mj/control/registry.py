"""Every policy by name: ``make_policy(name, env, **options)``, the one way every front end builds one.

=============== ==============================================================================
name            what flies
=============== ==============================================================================
auto            the default: the mode the project's measurements show best for what the task
                tells the vehicle (:func:`choose`, docs/policies.md)
proposed        Section 3's controller (:mod:`xauv_mj.control.paper.controllers`); on the 6-DOF
pid, smc        plant with the heading and roll hold (:mod:`xauv_mj.control.six_dof.lateral`)
robust          the noise-robust variant of the proposed controller (:mod:`xauv_mj.control.noise_robust`)
trim_schedule   6-DOF: references and allocator centre from the stuck fins' trim
                (:mod:`xauv_mj.control.six_dof.trim_references`)
inverted        6-DOF: inverted flight on the inverted trim, launched rolled over
                (:mod:`xauv_mj.control.six_dof.inverted_flight`, :mod:`~xauv_mj.control.six_dof.tied_pitch`)
speed_bursts    6-DOF: surging along the path where no trim exists at its speed
                (:mod:`xauv_mj.control.six_dof.speed_bursts`)
=============== ==============================================================================

The explicit names are exactly the laws they name, with today's defaults: the paper's
reproduction runs them. Options are keywords, checked by name: the fields of
:class:`~xauv_mj.control.paper.controllers.ControlOptions` and
:class:`~xauv_mj.control.six_dof.lateral.LateralGains` (``ilos_gain=1.0``, ``f_los="corrected"``),
and each policy's own (:data:`POLICIES`). A policy that must be launched rolled over asks for it
with :func:`launch_options`: the task options of its launch, which an environment built with them
satisfies (xauv_mj/experiments/episode.py does so).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Mapping
from typing import Any

from xauv_mj.control.noise_robust import noise_robust_gains, noise_robust_lateral_gains, noise_robust_options
from xauv_mj.control.paper.controllers import CONTROLLERS, ControlOptions, make_controller
from xauv_mj.control.paper.trajectory import path_speed
from xauv_mj.control.policy import ControllerPolicy, task_of
from xauv_mj.control.six_dof import inverted_flight, modes
from xauv_mj.control.six_dof.lateral import LateralGains
from xauv_mj.control.six_dof.speed_bursts import speed_burst_policy
from xauv_mj.control.six_dof.tied_pitch import TiedPitchPolicy, pitch_tied

_CONTROL_FIELDS = tuple(f.name for f in dataclasses.fields(ControlOptions))
_LATERAL_FIELDS = tuple(f.name for f in dataclasses.fields(LateralGains))
# ControllerPolicy's own options (docstring of xauv_mj/control/policy.py); None: its default rule.
_POLICY_OPTIONS = {
    "lateral_hold": None,
    "axis_weights": None,
    "demand_limit": 2.0,
    "fault_detection": None,
    "use_dvl": None,
}
ILOS_GAIN = 1.0  # 1/s, the integral LOS of auto on the 6-DOF plant (docs/policies.md)
# 1/s, the DVL correction of the ESOs when auto flies the noise-robust variant (ControlOptions's
# default, 0.2, is the variant's own). Measured, 16 seeds of the planar plant each (docs/policies.md):
# the DVL failure at 60 s, at a random time, and a random start with the realistic preset lose
# less with 0.05 (p90 of AVE 12.8 / 17.8 / 8.7 cm against 15.8 / 17.4 / 12.7, medians alike): a
# weaker correction rides through the DVL's dropouts instead of steering by the samples around them.
AUTO_DVL_GAIN = 0.05


def _laws_options() -> dict[str, Any]:
    """The options of the paper's laws: ControlOptions and LateralGains fields, the policy's own."""
    return {**dict.fromkeys(_CONTROL_FIELDS + _LATERAL_FIELDS), **_POLICY_OPTIONS}


@dataclasses.dataclass(frozen=True)
class PolicyEntry:
    """One name of the registry: what it is, its options (and defaults), the plants it flies."""

    name: str
    description: str
    options: Mapping[str, Any]
    build: Callable[..., Any]
    free_only: bool = False


def _split(
    options: Mapping[str, Any], base_options: ControlOptions | None, base_lateral: LateralGains | None
):
    """(ControlOptions or None, LateralGains or None, ControllerPolicy keywords) of flat ``options``
    laid over the bases; options left at None take ControllerPolicy's defaults."""
    given = {k: v for k, v in options.items() if v is not None}
    control = {k: given.pop(k) for k in list(given) if k in _CONTROL_FIELDS}
    lateral = {k: given.pop(k) for k in list(given) if k in _LATERAL_FIELDS}
    if control:
        base_options = dataclasses.replace(base_options or ControlOptions(), **control)
    if lateral:
        base_lateral = dataclasses.replace(base_lateral or LateralGains(), **lateral)
    return base_options, base_lateral, given


def _paper_laws(
    env, controller: str, *, gains=None, control=None, lateral=None, **options
) -> ControllerPolicy:
    """A controller of :data:`~xauv_mj.control.paper.controllers.CONTROLLERS` on ``env``."""
    control, lateral, kwargs = _split(options, control, lateral)
    if gains is not None:
        kwargs["controller_factory"] = functools.partial(make_controller, gains=gains)
    if control is not None:
        kwargs["options"] = control
    if lateral is not None:
        kwargs["lateral_gains"] = lateral
    kwargs.setdefault("params", env.task.params)
    return ControllerPolicy.for_environment(env, controller, **kwargs)


def _robust(env, **options) -> ControllerPolicy:
    return _paper_laws(
        env,
        "proposed",
        gains=noise_robust_gains(),
        control=noise_robust_options(),
        lateral=noise_robust_lateral_gains(),
        **options,
    )


def _trim_schedule(env, controller="proposed", **options) -> ControllerPolicy:
    return _paper_laws(env, controller, trim_schedule=True, **options)


def _speed_bursts(env, controller="proposed", delta_speed=modes.BURSTS[0], period=modes.BURSTS[1]):
    return speed_burst_policy(env, delta_speed, period, controller=controller, params=env.task.params)


def _inverted(env, controller="proposed", level_entry=None, **options):
    """Inverted flight on ``env`` launched rolled over (:func:`launch_options`)."""
    if abs(env.task.initial_roll) <= inverted_flight.ROLLED_OVER:
        raise ValueError(
            "policy 'inverted' flies a vehicle launched rolled over onto its inverted trim: build the "
            "environment with the task options of launch_options('inverted', env), or run it as an "
            "Episode (xauv_mj.experiments.episode), which does"
        )
    if pitch_tied(env.task.scenario.stuck_fin_map):
        return TiedPitchPolicy.for_environment(env, level_entry=level_entry, params=env.task.params)
    kept = {k: v for k, v in options.items() if v is not None}
    return inverted_flight.InvertedFlightPolicy.for_environment(
        env, controller, level_entry=level_entry, params=env.task.params, **kept
    )


_DESCRIPTIONS = {
    "proposed": "Section 3's controller: ESOs, LOS, DOBs, terminal sliding modes, allocation (39)",
    "pid": "Section 4.1's PID baseline",
    "smc": "Section 4.1's SMC baseline",
}
_INVERTED_OPTIONS = {
    "controller": "proposed",
    "level_entry": None,
    "entry_duration": None,
    "trim_start": None,
}
_INVERTED_OPTIONS.update(roll_steering=None, path_schedule=None)

POLICIES: Mapping[str, PolicyEntry] = {
    e.name: e
    for e in (
        PolicyEntry("auto", "the best mode the project knows for the task (docs/policies.md)", {}, None),
        *(
            PolicyEntry(c, _DESCRIPTIONS[c], _laws_options(), functools.partial(_paper_laws, controller=c))
            for c in CONTROLLERS
        ),
        PolicyEntry(
            "robust", "the noise-robust variant of the proposed controller", _laws_options(), _robust
        ),
        PolicyEntry(
            "trim_schedule",
            "6-DOF: references and allocator centre from the stuck fins' trim",
            {"controller": "proposed", **_laws_options()},
            _trim_schedule,
            free_only=True,
        ),
        PolicyEntry(
            "inverted",
            "6-DOF: inverted flight, launched rolled over onto the inverted trim",
            _INVERTED_OPTIONS,
            _inverted,
            True,
        ),
        PolicyEntry(
            "speed_bursts",
            "6-DOF: speed bursts along the path where no trim exists at its speed",
            {"controller": "proposed", "delta_speed": modes.BURSTS[0], "period": modes.BURSTS[1]},
            _speed_bursts,
            free_only=True,
        ),
    )
}
NAMES = tuple(POLICIES)


def check_policy(name: str, options: Mapping[str, Any] | None = None) -> PolicyEntry:
    """The registry's entry of ``name``; ValueError naming an unknown name or option and listing
    what is accepted."""
    if not isinstance(name, str) or name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; expected one of {list(NAMES)}")
    entry = POLICIES[name]
    unknown = sorted(set(options or {}) - set(entry.options))
    if unknown:
        accepted = sorted(entry.options) or "no options"
        raise ValueError(f"policy {name!r} takes no option(s) {unknown}; it accepts {accepted}")
    return entry


@dataclasses.dataclass(frozen=True)
class Plan:
    """What a policy name resolves to on a task: the policy that flies, its options, the task
    options of its launch (empty: the task's own) and why (auto's reason, one line)."""

    policy: str
    options: Mapping[str, Any]
    launch: Mapping[str, Any]
    reason: str

    def describe(self) -> str:
        """One line: the policy, its options and the reason."""
        opts = ", ".join(f"{k}={v!r}" for k, v in sorted(self.options.items()))
        return f"{self.policy}" + (f" ({opts})" if opts else "") + (f": {self.reason}" if self.reason else "")


def choose(env, *, can_launch: bool = True) -> Plan:
    """auto: the mode for what ``env``'s task tells the vehicle (docs/policies.md).

    - sensors that are not exact: ``robust`` (the paper's laws lose the path under the realistic
      preset; the variant holds it) with the weaker DVL correction :data:`AUTO_DVL_GAIN`, and
      the integral LOS on the 6-DOF plant;
    - the 6-DOF plant with fins stuck at launch (announced): the trim map's mode
      (:func:`~xauv_mj.control.six_dof.modes.choose_mode`), launched rolled over where that is
      inverted flight and ``can_launch`` (else the best mode from the task's own launch);
    - the 6-DOF plant otherwise: ``proposed`` with the integral LOS (no steady offset in a
      current across the path);
    - the planar and paper plants: ``proposed``.
    """
    task = env.task
    free = bool(getattr(task, "free", False))
    ilos = {"ilos_gain": ILOS_GAIN} if free else {}
    if not task.sensors.is_ideal:
        robust = {**ilos, "dvl_gain": AUTO_DVL_GAIN}
        return Plan("robust", robust, {}, f"sensors {task.sensors.name!r} are not exact")
    stuck = task.scenario.stuck_fin_map
    if free and stuck:
        launched = abs(task.initial_roll) > inverted_flight.ROLLED_OVER
        mode = modes.choose_mode(stuck, task.trajectory, can_invert=can_launch or launched)
        launch = launch_options("inverted", env, **mode.options) if mode.inverted and not launched else {}
        return Plan(mode.policy, dict(mode.options), launch, mode.reason)
    if free:
        return Plan("proposed", ilos, {}, "6-DOF plant: the integral LOS holds the path in a cross current")
    return Plan("proposed", {}, {}, "the paper's controller")


def plan(name: str, env, *, can_launch: bool = True, **options) -> Plan:
    """What ``name`` with ``options`` flies on ``env`` (``auto`` resolved by :func:`choose`), and the
    launch it needs; ValueError naming an unknown name or option, or a plant it cannot fly."""
    entry = check_policy(name, options)
    task_of(env)  # ValueError naming anything but an environment of the suite
    if name == "auto":
        return choose(env, can_launch=can_launch)
    if entry.free_only and not getattr(env.task, "free", False):
        raise ValueError(f"policy {name!r} flies the 6-DOF plant only (plant 'mujoco-6dof')")
    launch = {}
    if name == "inverted" and abs(env.task.initial_roll) <= inverted_flight.ROLLED_OVER:
        launch = launch_options(name, env, **options)
    return Plan(name, dict(options), launch, "")


def launch_options(name: str, env, **options) -> dict[str, Any]:
    """The task options that launch ``env``'s vehicle as policy ``name`` needs: for ``inverted``
    rolled over onto the inverted trim at the path's angle at t = 0 (level where it enters level),
    at the path's speed with the trim's attitude (:func:`~xauv_mj.control.six_dof.inverted_flight.inverted_launch`);
    {} for every other policy. ValueError naming the map's reason where there is no inverted trim."""
    check_policy(name, options)
    if name != "inverted":
        return {}
    task = env.task
    path = task.trajectory
    level = options.get("level_entry")
    if level is not None:
        path = inverted_flight.entry_path(path, task.scenario.initial_state[1], level=level)
    scenario, roll = inverted_flight.inverted_launch(task.scenario, path_speed(path), trajectory=path)
    return {"initial_state": scenario.initial_state, "initial_roll": roll}


def make_policy(name: str, env, **options):
    """The policy ``name`` (a key of :data:`POLICIES`) with ``options`` for ``env``; ``auto``
    picks from the task's own launch (an Episode may launch it otherwise: xauv_mj/experiments/episode.py).

    ValueError naming an unknown name or option (and listing what is accepted), a plant the
    policy does not fly, or a launch it needs that ``env`` does not have.
    """
    return build(plan(name, env, can_launch=False, **options), env)


def build(p: Plan, env):
    """The policy of plan ``p`` on ``env`` (launched as ``p.launch`` says)."""
    entry = check_policy(p.policy, p.options)
    policy = entry.build(env, **p.options)
    policy.plan = p
    return policy


def detector(policy):
    """The fin fault detector a registry policy runs, or None."""
    for p in (policy, getattr(policy, "inner", None), getattr(policy, "outer", None)):
        found = getattr(p, "detector", None)
        if found is not None:
            return found
    return None


__all__ = [
    "NAMES",
    "POLICIES",
    "Plan",
    "build",
    "check_policy",
    "choose",
    "launch_options",
    "make_policy",
    "plan",
]
