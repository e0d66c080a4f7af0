"""The paper's named simulation scenarios, Sections 4.2-4.4 and Table 2, as frozen data.

A scenario says what the world does (disturbance case, stuck fins, initial state, horizon) and which
allocation weight xi the paper used with it. Every plant (planar MuJoCo, 6-DOF MuJoCo, the paper's
ODE) runs the same scenarios; the controller learns the stuck fins from the scenario because the
paper assumes the fault is known.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping

from xauv_mj.errors import check_fin_number, check_finite, check_stuck_fins
from xauv_mj.vehicle.currents import CurrentField, check_current
from xauv_mj.vehicle.fin_stall import FinStall, check_stall
from xauv_mj.vehicle.uncertainty import check_level

_DEG = math.pi / 180.0

# Section 4.2: [x, z, theta] = [0 m, 7 m, 0 rad], [u, w, q] = [0.1 m/s, 0 m/s, 0 rad/s].
PAPER_INITIAL_STATE = (0.0, 7.0, 0.0, 0.1, 0.0, 0.0)
_TIME_LIMIT = 150.0  # (Seconds) the span of the paper's figures
STEADY_STATE_START = 50.0  # (Seconds) start of the window for AVE/MAX/STDEV (Figs. 6 and 12)
# (Seconds) the longest horizon, about 116 days: float64 time spaced 1.9e-9 s at 1e7 s still resolves
# a 1 ms physics step; a longer horizon gets a ValueError instead of a clock that stops advancing.
MAX_TIME_LIMIT = 1e7
_MAX_STUCK_ANGLE = 30.0 * _DEG  # rad, the fin range of Table 1

# Fig. 18: stuck angles across the whole fin range [-30, 30] deg; the paper does not print its grid.
SWEEP_ANGLES_DEG = tuple(range(-30, 31, 5))


@dataclasses.dataclass(frozen=True)
class Scenario:
    """One simulation setting of Section 4: disturbance, stuck fins, allocation weight, start, horizon."""

    name: str
    description: str
    disturbance_case: int = 0  # 0 none, 1-3 of Section 4.3
    stuck_fins: tuple[tuple[int, float], ...] = ()  # (fin number 1..4, angle rad), Table 2
    xi: float = 0.5  # allocation weight of eq. (39)
    initial_state: tuple[float, ...] = PAPER_INITIAL_STATE  # [x, z, theta, u, w, q], paper frame
    time_limit: float = _TIME_LIMIT  # s
    steady_state_start: float = STEADY_STATE_START  # s
    randomize_initial_state: bool = False  # perturb the start with the task's random state
    # Real conditions (docs/real_conditions.md): water current, plant uncertainty level (the
    # perturbation is drawn from the task's random state each episode), fin stall.
    current: CurrentField | None = None
    uncertainty: float = 0.0
    fin_stall: FinStall | None = None

    def __post_init__(self):
        for field in ("name", "description"):
            if not isinstance(getattr(self, field), str):
                raise ValueError(f"{field} must be a string, got {getattr(self, field)!r}")
        if type(self.disturbance_case) is not int or self.disturbance_case not in (0, 1, 2, 3):
            raise ValueError(f"disturbance_case must be an integer 0..3, got {self.disturbance_case!r}")
        if not isinstance(self.stuck_fins, tuple):
            raise ValueError(f"stuck_fins must be a tuple of (fin, angle rad) pairs, got {self.stuck_fins!r}")
        check_stuck_fins(self.stuck_fins, _MAX_STUCK_ANGLE)
        _check_real("xi", self.xi)
        if not (0.0 <= self.xi <= 1.0):
            raise ValueError(f"xi must be in [0, 1], got {self.xi!r}")
        if not isinstance(self.initial_state, tuple) or len(self.initial_state) != 6:
            raise ValueError(f"initial_state must be 6 finite numbers, got {self.initial_state!r}")
        for v in self.initial_state:
            _check_real("initial_state", v)
        check_time_limit(self.time_limit)
        _check_real("steady_state_start", self.steady_state_start)
        if self.steady_state_start < 0:
            raise ValueError(f"steady_state_start must be >= 0 s, got {self.steady_state_start!r}")
        if not isinstance(self.randomize_initial_state, bool):
            raise ValueError(
                f"randomize_initial_state must be True or False, got {self.randomize_initial_state!r}"
            )
        object.__setattr__(self, "current", check_current(self.current))
        object.__setattr__(self, "uncertainty", check_level(self.uncertainty))
        object.__setattr__(self, "fin_stall", check_stall(self.fin_stall))

    @property
    def stuck_fin_map(self) -> dict[int, float]:
        """Stuck fins as {fin number 1..4: angle rad}, the form physics and controllers take."""
        return dict(self.stuck_fins)

    def with_time_limit(self, time_limit: float) -> Scenario:
        """The same scenario over another horizon (short runs in tests and the CLI)."""
        return dataclasses.replace(self, time_limit=check_time_limit(time_limit))


def _check_real(name: str, value) -> None:
    """ValueError naming ``name`` unless ``value`` is a finite real number (not a bool, not a string)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    check_finite(name, float(value))


def check_time_limit(time_limit) -> float:
    """``time_limit`` (s) as a float if it is a number in (0, :data:`MAX_TIME_LIMIT`]; else ValueError naming it."""
    _check_real("time_limit", time_limit)
    if not 0.0 < time_limit <= MAX_TIME_LIMIT:
        raise ValueError(f"time_limit must be in (0, {MAX_TIME_LIMIT:g}] s, got {time_limit!r}")
    return float(time_limit)


def _stuck(*pairs_deg: tuple[int, float]) -> tuple[tuple[int, float], ...]:
    return tuple((fin, angle * _DEG) for fin, angle in pairs_deg)


_PAPER = (
    Scenario("nominal", "Section 4.2: sinusoid, no disturbance, no fault"),
    Scenario("case1", "Section 4.3 case 1: time-varying disturbances", disturbance_case=1),
    Scenario(
        "case2", "Section 4.3 case 2: time-varying and state-dependent disturbances", disturbance_case=2
    ),
    Scenario("case3", "Section 4.3 case 3: segmented disturbances switching at 75 s", disturbance_case=3),
    Scenario("case4", "Table 2 case 4: fin 1 stuck at 0 deg, xi = 0.5", stuck_fins=_stuck((1, 0.0))),
    Scenario("case5", "Table 2 case 5: fin 1 stuck at 10 deg, xi = 0.5", stuck_fins=_stuck((1, 10.0))),
    Scenario("case6", "Table 2 case 6: fin 1 stuck at 20 deg, xi = 0.5", stuck_fins=_stuck((1, 20.0))),
    Scenario("case7", "Table 2 case 7: fin 1 stuck at 30 deg, xi = 0.5", stuck_fins=_stuck((1, 30.0))),
    Scenario(
        "case8",
        "Table 2 case 8: fins 1 and 2 stuck at 0 deg, xi = 0.5",
        stuck_fins=_stuck((1, 0.0), (2, 0.0)),
    ),
    Scenario(
        "case8_xi1", "Table 2 case 8 with xi = 1 (Figs. 22-23)", stuck_fins=_stuck((1, 0.0), (2, 0.0)), xi=1.0
    ),
)

SCENARIOS: Mapping[str, Scenario] = {s.name: s for s in _PAPER}


def stuck_sweep(angle_deg: float = 0.0, fin: int = 1) -> Scenario:
    """Fig. 18: one fin stuck at ``angle_deg`` (degrees, within [-30, 30]), xi = 0.5."""
    _check_real("stuck angle (deg)", angle_deg)
    angle_deg = float(angle_deg)
    if not -30.0 <= angle_deg <= 30.0:
        raise ValueError(f"stuck angle must be within [-30, 30] deg, got {angle_deg!r}")
    fin = check_fin_number(fin)
    return Scenario(
        f"stuck_sweep_fin{fin}_{angle_deg:+g}deg",
        f"Fig. 18: fin {fin} stuck at {angle_deg:+g} deg, xi = 0.5",
        stuck_fins=_stuck((fin, angle_deg)),
    )


def stuck_set(fins=(), disturbance: int = 0) -> Scenario:
    """Any set of stuck fins, ``fins`` {fin 1..4: angle deg} (or (fin, deg) pairs), known before
    launch, under disturbance case ``disturbance`` (0-3), xi = 0.5: the 6-DOF trim map's grid."""
    pairs = fins.items() if isinstance(fins, Mapping) else fins
    try:
        stuck = sorted((check_fin_number(f), float(a)) for f, a in pairs)
    except (TypeError, ValueError) as e:
        raise ValueError(f"fins must be {{fin 1..4: angle deg}}, got {fins!r} ({e})") from None
    for fin, angle in stuck:
        _check_real(f"stuck angle of fin {fin} (deg)", angle)
        if not -30.0 <= angle <= 30.0:
            raise ValueError(f"stuck angle of fin {fin} must be within [-30, 30] deg, got {angle!r}")
    text = " ".join(f"{f}:{a:+g}" for f, a in stuck) or "none"
    return Scenario(
        "stuck",
        f"fins {text} deg stuck, disturbance case {disturbance}",
        disturbance_case=disturbance,
        stuck_fins=_stuck(*stuck),
    )


def random_start() -> Scenario:
    """The nominal sinusoid from a start perturbed with the task's seed (a learning-style task)."""
    return Scenario(
        "random_start",
        "nominal sinusoid from a seeded random start (depth +-2 m, pitch +-10 deg, surge 0-1 m/s)",
        randomize_initial_state=True,
    )


def with_conditions(sc: Scenario, *, current=None, uncertainty=None, fin_stall=None) -> Scenario:
    """``sc`` with the real conditions that are given (not None): the option of every task."""
    given = dict(current=current, uncertainty=uncertainty, fin_stall=fin_stall)
    given = {k: v for k, v in given.items() if v is not None}
    return dataclasses.replace(sc, **given) if given else sc


HEAD_CURRENT = (-0.3, 0.0, 0.0)  # m/s, against the path (x_d = t runs forward)
CROSS_CURRENT = (0.0, 0.3, 0.0)  # m/s, across the path toward starboard
UNCERTAIN_LEVEL = 0.2  # +-20 % uniform hydrodynamics (vehicle/uncertainty.py SPREADS)


def head_current() -> Scenario:
    """The nominal sinusoid against a uniform 0.3 m/s current."""
    return Scenario(
        "head_current", "nominal sinusoid against a uniform 0.3 m/s head current", current=HEAD_CURRENT
    )


def cross_current() -> Scenario:
    """The nominal sinusoid in a uniform 0.3 m/s current across the path (6-DOF only)."""
    return Scenario(
        "cross_current",
        "nominal sinusoid in a uniform 0.3 m/s current across the path (6-DOF)",
        current=CROSS_CURRENT,
    )


def uncertain() -> Scenario:
    """The nominal sinusoid on a plant perturbed per the task's seed; the controller keeps the nominal model."""
    return Scenario(
        "uncertain",
        "nominal sinusoid, plant coefficients perturbed from the seed (+-20 % hydrodynamics, docs/real_conditions.md)",
        uncertainty=UNCERTAIN_LEVEL,
    )


def scenario(name: str) -> Scenario:
    """The paper scenario called ``name``; ValueError naming it if there is none."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; expected one of {sorted(SCENARIOS)}") from None
