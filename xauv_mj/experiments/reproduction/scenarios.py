"""The episodes the reproduction needs: Sections 4.2-4.4 on every plant, the sweeps, the errata readings.

Each :class:`Run` is one scenario of the paper on one plant with one controller, and
:attr:`Run.episode` its :class:`~xauv_mj.experiments.episode.Episode`, which the executor runs and
stores; the errata readings are episodes on the paper plant with other
:class:`~xauv_mj.vehicle.params.VehicleParams` readings and
:class:`~xauv_mj.control.paper.controllers.ControlOptions` fields as policy options.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from xauv_mj import tasks
from xauv_mj.control.paper.controllers import CONTROLLERS, ControlOptions
from xauv_mj.experiments import executor
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.logs import steady_state_statistics
from xauv_mj.experiments.measures import Measure
from xauv_mj.tasks.scenarios import SWEEP_ANGLES_DEG, Scenario, scenario, stuck_sweep
from xauv_mj.vehicle.params import VehicleParams

# The reference first: differences are taken to it.
PLANTS = ("paper", *(p for p in tasks.PLANTS if p != "paper"))
XI_SWEEP = tuple(round(0.1 * k, 1) for k in range(1, 11))  # 0.1 .. 1.0 on case 8
# --quick keeps every figure and claim but samples the sweeps coarsely and stops soon after the
# steady-state window opens, so that the whole pipeline runs inside the test suite.
QUICK_SWEEP_ANGLES_DEG = (-30, 0, 30)
QUICK_XI_SWEEP = (0.1, 0.5, 1.0)
QUICK_TIME_LIMIT = 60.0  # s, just past the steady-state start: enough for finite statistics
_HORIZONTAL = ("y", "roll", "yaw")  # logged only by the 6-DOF plant; zero by construction elsewhere


@dataclasses.dataclass(frozen=True)
class Run:
    """One episode: a scenario of the paper on one plant with one controller."""

    scenario: Scenario
    controller: str = "proposed"
    plant: str = "paper"
    # 6-DOF only: None takes the policy's default (the heading and roll hold, beyond the paper);
    # False is the paper's vertical-plane controller alone.
    lateral_hold: bool | None = None

    @property
    def key(self) -> str:
        """The run's identity: its episode's name."""
        return self.episode.name

    @property
    def episode(self) -> Episode:
        """The episode of this run: the scenario's task (``stuck_sweep`` with its angle, ``case8``
        with its xi) on the plant, flown by the controller (without the hold: ``lateral_hold``)."""
        s = self.scenario
        task, options = _task_of(s)
        duration = None if s.time_limit == tasks.SCENARIOS["nominal"].time_limit else s.time_limit
        hold = {} if self.lateral_hold is None else {"lateral_hold": self.lateral_hold}
        return Episode(task, self.plant, self.controller, 0, duration, options=options, policy_options=hold)


def _task_of(s: Scenario) -> tuple[str, dict]:
    """The task and options of a scenario of :func:`paper_scenarios`."""
    if s.name in tasks.SCENARIOS:
        return s.name, {}
    if s.name.startswith("stuck_sweep"):
        ((fin, angle),) = s.stuck_fins
        return "stuck_sweep", {"angle_deg": round(math.degrees(angle), 9), "fin": fin}
    if s.name.startswith("case8_xi"):
        return "case8", {"xi": s.xi}
    raise ValueError(f"scenario {s.name!r} is not one of the reproduction's")


def xi_case8(xi: float) -> Scenario:
    """Table 2's case 8 (fins 1 and 2 stuck at 0 deg) with allocation weight xi."""
    return dataclasses.replace(scenario("case8"), name=f"case8_xi{xi:.2f}", xi=float(xi))


def paper_scenarios(quick: bool = False) -> dict[str, Scenario]:
    """The scenarios of Sections 4.2-4.4 by role, plus the stuck-angle and xi sweeps."""
    out = dict(tasks.SCENARIOS)  # Sections 4.2-4.4 and Table 2, by name
    angles, xis = (QUICK_SWEEP_ANGLES_DEG, QUICK_XI_SWEEP) if quick else (SWEEP_ANGLES_DEG, XI_SWEEP)
    out.update({f"sweep{a:+d}": stuck_sweep(a) for a in angles})
    out.update({f"xi{xi:.1f}": xi_case8(xi) for xi in xis})
    if quick:
        out = {k: v.with_time_limit(QUICK_TIME_LIMIT) for k, v in out.items()}
    return out


def sweep_angles(scenarios: Mapping[str, Scenario]) -> list[int]:
    """The stuck angles (deg) of the sweep scenarios present."""
    return sorted(int(k[5:]) for k in scenarios if k.startswith("sweep"))


def paper_runs(scenarios: Mapping[str, Scenario], plants: Sequence[str] = PLANTS) -> list[Run]:
    """Every episode the reproduction needs, without duplicates."""
    runs: list[Run] = []
    for plant in plants:
        runs += [Run(scenarios["nominal"], c, plant) for c in CONTROLLERS if c != "proposed"]
        runs += [Run(s, "proposed", plant) for s in scenarios.values()]
        if plant == "mujoco-6dof":
            runs += [Run(scenarios[k], "proposed", plant, lateral_hold=False) for k in ("nominal", "case5")]
    unique: dict[str, Run] = {}
    for r in runs:
        unique.setdefault(r.key, r)
    return list(unique.values())


def with_horizontal(log) -> dict[str, np.ndarray]:
    """A stored log as the report reads it: plain arrays, the 6-DOF plant's y, roll and yaw zero
    on the vertical-plane plants (there they are zero by construction)."""
    out = dict(log)
    for name in _HORIZONTAL:
        out.setdefault(name, np.zeros_like(out["t"]))
    return out


@dataclasses.dataclass(frozen=True)
class Reading:
    """One printed or alternative reading of the paper, run as the nominal (or a case-8) closed loop."""

    label: str
    task: str = "nominal"
    params: VehicleParams = VehicleParams()
    control_options: ControlOptions = ControlOptions()


_DEG_COST = ControlOptions(allocation_units="deg")
ERRATA_READINGS = (
    Reading("default (corrected E1, E2; printed E5)"),
    Reading("E1 printed: x_b = -0.611 m", params=dataclasses.replace(VehicleParams(), x_b=-0.611)),
    Reading("E2 printed: f_q parentheses", params=dataclasses.replace(VehicleParams(), fq_as_printed=True)),
    Reading("E5 corrected cross-term f", control_options=ControlOptions(f_los="corrected")),
    Reading("E7 no varsigma in the surge law", control_options=ControlOptions(varsigma_coupling="none")),
    Reading("E8 s(0) = 0 instead of z(0)", control_options=ControlOptions(s0="zero")),
    Reading("case 8, xi = 0.5, delta in radians in (39) (default)", "case8"),
    Reading("case 8, xi = 1, delta in radians in (39)", "case8_xi1"),
    Reading("case 8, xi = 0.5, delta in degrees in (39) (unit slip)", "case8", control_options=_DEG_COST),
    Reading("case 8, xi = 1, delta in degrees in (39) (unit slip)", "case8_xi1", control_options=_DEG_COST),
    Reading("nominal, delta in degrees in (39) (unit slip)", control_options=_DEG_COST),
)


def reading_episode(r: Reading, time_limit: float) -> Episode:
    """The episode of reading ``r`` over ``time_limit`` (s): the paper plant simulates its
    VehicleParams, the proposed controller is designed with them and takes its ControlOptions."""
    changed = {
        f.name: getattr(r.control_options, f.name)
        for f in dataclasses.fields(ControlOptions)
        if getattr(r.control_options, f.name) != getattr(ControlOptions(), f.name)
    }
    options = {} if r.params == VehicleParams() else {"params": r.params}
    return Episode(r.task, "paper", "proposed", 0, time_limit, options=options, policy_options=changed)


def errata_numbers(outcome) -> dict[str, float | str | None]:
    """One reading's statistics: ``AVE`` and ``MAX`` (m, steady state) and ``final_error`` (m), or
    why it diverged (``diverged``, the message; None otherwise)."""
    if outcome.status != "ok":
        return dict(AVE=None, MAX=None, final_error=None, diverged=outcome.message.splitlines()[0])
    stats = steady_state_statistics(outcome.tracking, outcome.task.scenario.steady_state_start)
    final = float(outcome.tracking["error"][-1])
    return dict(AVE=stats["AVE"], MAX=stats["MAX"], final_error=final, diverged=None)


def errata_effects(store, time_limit: float, jobs: int = 1) -> list[dict[str, float | str | None]]:
    """Every reading of :data:`ERRATA_READINGS` on the paper plant, one row each (``reading`` and
    :func:`errata_numbers`), run in ``jobs`` processes and kept in the folder ``store``."""
    episodes = [reading_episode(r, time_limit) for r in ERRATA_READINGS]
    results = executor.execute(episodes, measure=ERRATA, store=store, jobs=jobs)
    return [{"reading": r.label, **res.value} for r, res in zip(ERRATA_READINGS, results)]


def check_errata(rows: Any) -> None:
    """ValueError saying what is wrong unless ``rows`` is a whole, finite :func:`errata_effects` result."""
    labels = [r.label for r in ERRATA_READINGS]
    if (
        not isinstance(rows, list)
        or [r.get("reading") if isinstance(r, dict) else None for r in rows] != labels
    ):
        raise ValueError(f"the errata rows are not one per reading of ERRATA_READINGS: {rows!r:.200}")
    for row in rows:
        check_errata_numbers(row)


def check_errata_numbers(row: Any) -> None:
    """ValueError unless ``row`` is one reading's :func:`errata_numbers`: finite statistics, or a divergence."""
    if not isinstance(row, dict):
        raise ValueError(f"an errata result is a mapping, got {row!r:.200}")
    numbers = [row.get(k) for k in ("AVE", "MAX", "final_error")]
    if isinstance(row.get("diverged"), str):
        ok = all(v is None for v in numbers)
    else:
        ok = row.get("diverged", "") is None and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in numbers
        )
    if not ok:
        raise ValueError(f"the errata row {row!r} is neither finite statistics nor a divergence")


ERRATA = Measure("errata", errata_numbers, check_errata_numbers)
