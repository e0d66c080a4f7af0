"""One episode, described: the task, plant, policy and everything else that makes it what it is.

An :class:`Episode` is frozen and hashable. Every front end builds one (the ``xauv`` commands,
Gymnasium, Python, the Monte Carlo and the reports), the executor runs it
(xauv_mj/experiments/executor.py), results are stored and read back under its name and checked
against its :attr:`~Episode.key`. Everything random in an episode comes from its seed, so an
episode gives the same result wherever and whenever it runs.

>>> Episode("case5", plant="mujoco-6dof").name
'case5_seed0_auto_mujoco-6dof'
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import numbers
import re
from collections.abc import Mapping
from typing import Any

from xauv_mj import tasks
from xauv_mj.control import registry
from xauv_mj.control.fault_detection import DetectorSettings
from xauv_mj.control.paper.trajectory import Sinusoid
from xauv_mj.sensors.presets import SensorPreset, sensor_preset
from xauv_mj.tasks.scenarios import check_time_limit
from xauv_mj.vehicle.currents import CurrentField
from xauv_mj.vehicle.fin_stall import FinStall
from xauv_mj.vehicle.params import VehicleParams

# Task options the Episode holds as fields of its own (their option names are refused in ``options``).
_OWN = {"random": "seed", "time_limit": "duration", "sensors": "sensors", "scenery": "(a build option)"}


def check_seed(seed) -> int | None:
    """``seed`` if it is None or a whole number 0..2**32-1 (NumPy's seed range); else ValueError naming it."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not 0 <= seed < 2**32:
        raise ValueError(f"seed must be None or an integer 0..{2**32 - 1}, got {seed!r}")
    return int(seed)


def _frozen(value):
    """``value`` as a hashable option value: mappings as sorted (key, value) pairs, lists as tuples."""
    if isinstance(value, Mapping):
        return tuple(sorted((k, _frozen(v)) for k, v in value.items()))
    if isinstance(value, (list, tuple)):
        return tuple(_frozen(v) for v in value)
    try:
        hash(value)
    except TypeError:
        raise ValueError(
            f"an episode option must be a number, string, tuple or frozen value, got {value!r}"
        ) from None
    return value


def _options(name: str, options) -> tuple[tuple[str, Any], ...]:
    """``options`` (a mapping or (name, value) pairs) as sorted pairs of frozen values."""
    pairs = options.items() if isinstance(options, Mapping) else options
    try:
        out = {str(k): _frozen(v) for k, v in pairs}
    except (TypeError, ValueError) as e:
        raise ValueError(
            f"{name} must be a mapping of option names to values, got {options!r} ({e})"
        ) from None
    return tuple(sorted(out.items()))


@dataclasses.dataclass(frozen=True)
class Episode:
    """One episode: ``task`` (a name of :data:`xauv_mj.tasks.TASK_NAMES`) on ``plant`` (of
    :data:`xauv_mj.tasks.PLANTS`) flown by ``policy`` (of :data:`xauv_mj.control.registry.NAMES`).

    ``seed`` seeds the task's random state (None: unseeded, Gymnasium's ``reset(seed)`` decides);
    ``duration`` (s) replaces the task's horizon; ``sensors`` (a preset name or SensorPreset)
    the task's default preset; ``options`` are the task's options (faults, conditions, stuck fins:
    :func:`xauv_mj.tasks.options`) and ``policy_options`` the policy's. Bad names or values are a
    ValueError naming them and listing what is accepted.
    """

    task: str
    plant: str = "mujoco"
    policy: str = "auto"
    seed: int | None = 0
    duration: float | None = None
    sensors: Any = None
    options: tuple[tuple[str, Any], ...] = ()
    policy_options: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self):
        tasks.check_plant(self.plant)
        if self.task not in tasks.TASK_NAMES:
            raise ValueError(f"unknown task {self.task!r}; expected one of {list(tasks.TASK_NAMES)}")
        offered = tasks.plant_module(self.plant).SUITE
        if self.task not in offered:
            raise ValueError(
                f"task {self.task!r} is not offered by plant {self.plant!r}; it offers {list(offered)}"
            )
        object.__setattr__(self, "options", _options("options", self.options))
        object.__setattr__(self, "policy_options", _options("policy_options", self.policy_options))
        for k, _ in self.options:
            if k in _OWN:
                raise ValueError(f"the task option {k!r} is the episode's {_OWN[k]}, not one of its options")
        accepted = set(tasks.options(self.plant, self.task)) - set(_OWN)
        tasks.common.check_options(self.task, dict(self.options), accepted)
        registry.check_policy(self.policy, dict(self.policy_options))
        object.__setattr__(self, "seed", check_seed(self.seed))
        if self.duration is not None:
            object.__setattr__(self, "duration", check_time_limit(self.duration))
        if self.sensors is not None:
            sensor_preset(self.sensors)  # ValueError naming an unknown preset

    # identity ----------------------------------------------------------------------------------
    @property
    def name(self) -> str:
        """The file stem of its results: task, every task option, seed, a set duration, policy,
        every policy option, plant (``fin_jam_fin3_seed0_auto_mujoco``)."""
        options = dict(self.options)
        if self.sensors is not None:
            options["sensors"] = self.sensors
        text = "".join(f"_{k}{_name_value(v)}" for k, v in sorted(options.items()))
        text += f"_seed{self.seed}"
        if self.duration is not None:
            text += f"_T{self.duration:g}s"
        text += f"_{self.policy}" + "".join(f"_{k}{_name_value(v)}" for k, v in self.policy_options)
        return f"{self.task}{text}_{self.plant}"

    @property
    def key(self) -> str:
        """Every field, as canonical JSON: what stored results are checked against."""
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))

    def to_dict(self) -> dict[str, Any]:
        """The episode as JSON values (dataclass values as their fields and type name)."""
        return {f.name: _jsonable(getattr(self, f.name)) for f in dataclasses.fields(self)}

    def replace(self, **changes) -> Episode:
        """The same episode with ``changes`` (checked again)."""
        return dataclasses.replace(self, **changes)

    # building ----------------------------------------------------------------------------------
    def task_options(self, **extra) -> dict[str, Any]:
        """The keywords of :func:`xauv_mj.tasks.load` for this episode, ``extra`` (a launch) laid over."""
        out = {k: _thawed(k, v) for k, v in self.options}
        out["random"] = self.seed
        if self.duration is not None:
            out["time_limit"] = self.duration
        if self.sensors is not None:
            out["sensors"] = self.sensors
        return {**out, **extra}

    def environment(self, *, scenery: bool = False, **extra):
        """The dm_control environment of this episode (``scenery``: the scene's surroundings, for
        rendering; the dynamics are the same), with ``extra`` task options (a policy's launch)."""
        return tasks.load(
            self.plant, self.task, task_kwargs={**self.task_options(**extra), "scenery": scenery}
        )

    def build(self, *, scenery: bool = False):
        """(environment, policy): the policy resolved by the registry (``auto``'s choice) and the
        vehicle launched as it needs (rolled over for inverted flight); ``policy.plan`` says which."""
        env = self.environment(scenery=scenery)
        plan = registry.plan(self.policy, env, can_launch=True, **dict(self.policy_options))
        if plan.launch:
            env = self.environment(scenery=scenery, **plan.launch)
        return env, registry.build(plan, env)


def _thawed(name: str, value):
    """An option value as the task takes it: mappings stored as pairs (``fins``) back to a dict."""
    if name == "fins":
        return dict(value)
    return value


# The frozen dataclasses an episode's options may hold, by the name to_dict writes.
_TYPES = {
    c.__name__: c for c in (SensorPreset, VehicleParams, DetectorSettings, CurrentField, FinStall, Sinusoid)
}


def from_dict(data: Mapping[str, Any]) -> Episode:
    """The Episode :meth:`Episode.to_dict` wrote; ValueError if ``data`` is not one."""
    try:
        fields = {f.name: _from_jsonable(data[f.name]) for f in dataclasses.fields(Episode)}
        return Episode(**fields)
    except (KeyError, TypeError) as e:
        raise ValueError(f"not an episode description: {data!r:.200} ({e})") from None


def _from_jsonable(v):
    """The value :func:`_jsonable` wrote: dataclasses rebuilt by their type name."""
    if isinstance(v, Mapping):
        if "__type__" in v:
            cls = _TYPES[v["__type__"]]
            return cls(**{k: _from_jsonable(x) for k, x in v.items() if k != "__type__"})
        return {k: _from_jsonable(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_from_jsonable(x) for x in v]
    if v in ("inf", "-inf", "nan"):
        return float(v)
    return v


def _jsonable(v):
    """``v`` as JSON values: dataclasses as their fields and a ``__type__``, pairs as mappings."""
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return {
            "__type__": type(v).__name__,
            **{f.name: _jsonable(getattr(v, f.name)) for f in dataclasses.fields(v)},
        }
    if isinstance(v, float) and not math.isfinite(v):
        return repr(v)
    if isinstance(v, tuple) and all(
        isinstance(p, tuple) and len(p) == 2 and isinstance(p[0], str) for p in v
    ):
        return {k: _jsonable(x) for k, x in v}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v


def _name_value(v) -> str:
    """``v`` as a file-name-safe word: numbers and words as they read, anything else by a short hash."""
    if isinstance(v, float):
        return f"{v:+g}"
    if isinstance(v, tuple) and v and all(isinstance(p, tuple) and len(p) == 2 for p in v):
        words = [f"{a}{_name_value(float(b))}" for a, b in v if isinstance(b, (int, float))]
        if len(words) == len(v) and all(re.fullmatch(r"[A-Za-z0-9.+-]+", w) for w in words):
            return "_".join(words)
    if v is None or isinstance(v, (bool, int, str)):
        text = str(v)
        if re.fullmatch(r"[A-Za-z0-9.+-]+", text):
            return text
    return "-" + hashlib.sha256(repr(v).encode()).hexdigest()[:8]
