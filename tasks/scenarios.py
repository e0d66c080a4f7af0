"""The paper's named simulation scenarios, Sections 4.2-4.4 and Table 2, as frozen data.

A scenario says what the world does (disturbance case, stuck fins, initial state, horizon) and which
allocation weight xi the paper used with it. Every plant (planar MuJoCo, 6-DOF MuJoCo, the paper's
ODE) runs the same scenarios; the controller learns the stuck fins from the scenario because the
paper assumes the fault is known.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

_DEG = math.pi / 180.0

# Section 4.2: [x, z, theta] = [0 m, 7 m, 0 rad], [u, w, q] = [0.1 m/s, 0 m/s, 0 rad/s].
PAPER_INITIAL_STATE = (0.0, 7.0, 0.0, 0.1, 0.0, 0.0)
_TIME_LIMIT = 150.0  # (Seconds) the span of the paper's figures
STEADY_STATE_START = 50.0  # (Seconds) start of the window for AVE/MAX/STDEV (Figs. 6 and 12)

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

    def __post_init__(self):
        if self.disturbance_case not in (0, 1, 2, 3):
            raise ValueError(f"disturbance_case must be 0..3, got {self.disturbance_case!r}")
        seen = set()
        for fin, angle in self.stuck_fins:
            if fin not in (1, 2, 3, 4) or fin in seen:
                raise ValueError(f"stuck fin numbers must be distinct in 1..4, got {self.stuck_fins!r}")
            if not (math.isfinite(angle) and abs(angle) <= 30.0 * _DEG + 1e-12):
                raise ValueError(f"stuck angle of fin {fin} must be within +-30 deg, got {angle!r} rad")
            seen.add(fin)
        if not (0.0 <= self.xi <= 1.0):
            raise ValueError(f"xi must be in [0, 1], got {self.xi!r}")
        if len(self.initial_state) != 6 or not all(math.isfinite(v) for v in self.initial_state):
            raise ValueError(f"initial_state must be 6 finite numbers, got {self.initial_state!r}")
        if not (self.time_limit > 0 and math.isfinite(self.time_limit)):
            raise ValueError(f"time_limit must be positive and finite, got {self.time_limit!r}")

    @property
    def stuck_fin_map(self) -> dict[int, float]:
        """Stuck fins as {fin number 1..4: angle rad}, the form physics and controllers take."""
        return dict(self.stuck_fins)

    def with_time_limit(self, time_limit: float) -> Scenario:
        """The same scenario over another horizon (short runs in tests and the CLI)."""
        return dataclasses.replace(self, time_limit=float(time_limit))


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
    angle_deg = float(angle_deg)
    if not (math.isfinite(angle_deg) and -30.0 <= angle_deg <= 30.0):
        raise ValueError(f"stuck angle must be within [-30, 30] deg, got {angle_deg!r}")
    return Scenario(
        f"stuck_sweep_fin{fin}_{angle_deg:+g}deg",
        f"Fig. 18: fin {fin} stuck at {angle_deg:+g} deg, xi = 0.5",
        stuck_fins=_stuck((int(fin), angle_deg)),
    )


def random_start() -> Scenario:
    """The nominal sinusoid from a start perturbed with the task's seed (a learning-style task)."""
    return Scenario(
        "random_start",
        "nominal sinusoid from a seeded random start (depth +-2 m, pitch +-10 deg, surge 0-1 m/s)",
        randomize_initial_state=True,
    )


def scenario(name: str) -> Scenario:
    """The paper scenario called ``name``; ValueError naming it if there is none."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; expected one of {sorted(SCENARIOS)}") from None
