"""The episodes the reproduction needs: Sections 4.2-4.4 on every plant, the sweeps, the errata readings.

Each :class:`Run` is one episode of the task suite driven by the runner's episode loop; the errata
readings are runs of :func:`xauv_mj.experiments.runner.run` on the paper plant with other
:class:`~xauv_mj.vehicle.params.VehicleParams` readings and
:class:`~xauv_mj.control.paper.controllers.ControlOptions`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from concurrent import futures
from typing import Any

import numpy as np

from xauv_mj import tasks
from xauv_mj.control.paper.controllers import CONTROLLERS, ControlOptions
from xauv_mj.control.policy import ControllerPolicy
from xauv_mj.errors import DivergenceError
from xauv_mj.experiments import runner
from xauv_mj.experiments.logs import BASE_COLUMNS, FIN_COLUMNS
from xauv_mj.tasks.common import make_environment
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
        """A file-name-safe identity of the run."""
        s = self.scenario
        name = s.name.replace("+", "p").replace("-", "m")
        hold = "" if self.lateral_hold is None else ("_lathold" if self.lateral_hold else "_latnone")
        return f"{self.plant}_{self.controller}_{name}_xi{s.xi:.2f}_T{s.time_limit:.0f}{hold}"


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


def episode(run: Run) -> dict[str, np.ndarray]:
    """Run one episode of ``run`` with the runner's episode loop and return its log as plain arrays."""
    module = tasks.plant_module(run.plant)
    env = make_environment(run.scenario, module.make_physics, free=run.plant == "mujoco-6dof", random=0)
    policy_kwargs = {} if run.lateral_hold is None else {"lateral_hold": run.lateral_hold}
    policy = ControllerPolicy.for_environment(env, run.controller, **policy_kwargs)
    log = dict(runner.run_episode(env, policy))
    for name in _HORIZONTAL:
        log.setdefault(name, np.zeros_like(log["t"]))
    check_episode_log(run, log)
    return log


def check_episode_log(run: Run, log: dict[str, np.ndarray]) -> None:
    """ValueError saying what is wrong unless ``log`` is a whole, finite log of ``run``.

    Whole: every column of :data:`~xauv_mj.experiments.logs.BASE_COLUMNS`, the fin angles and the
    horizontal columns, each with one row per control step of ``run``'s horizon; finite: every value.
    """
    rows = runner.episode_rows(run.scenario.time_limit, tasks.CONTROL_TIMESTEP)
    missing = [c for c in (*BASE_COLUMNS, *FIN_COLUMNS, *_HORIZONTAL) if c not in log]
    if missing:
        raise ValueError(f"the log of {run.key} lacks the column(s) {missing}")
    for name, value in log.items():
        value = np.asarray(value)
        if value.shape[:1] != (rows,) or (name in FIN_COLUMNS and value.shape != (rows, 4)):
            raise ValueError(f"column {name!r} of {run.key} has shape {value.shape}, expected {rows} rows")
        if not np.issubdtype(value.dtype, np.number) or not np.all(np.isfinite(value)):
            raise ValueError(f"column {name!r} of {run.key} holds non-finite or non-numeric values")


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


def errata_effects(time_limit: float, jobs: int = 1) -> list[dict[str, float | str | None]]:
    """Every reading of :data:`ERRATA_READINGS` on the paper plant: its statistics, or why it diverged.

    Each entry has ``reading``, ``AVE`` and ``MAX`` (m, steady state), ``final_error`` (m) and
    ``diverged`` (the error message, or None). The readings run in ``jobs`` processes: one after
    the other they cost 19 s of a cold reproduction with the second core idle.
    """
    if jobs <= 1:
        return [_errata_row(r, time_limit) for r in ERRATA_READINGS]
    with futures.ProcessPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(_errata_row, ERRATA_READINGS, [time_limit] * len(ERRATA_READINGS)))


def _errata_row(r: Reading, time_limit: float) -> dict[str, float | str | None]:
    """One reading's row of :func:`errata_effects`."""
    row: dict[str, float | str | None] = dict(reading=r.label, AVE=None, MAX=None, final_error=None)
    try:
        res = runner.run(
            r.task,
            "proposed",
            "paper",
            time_limit=time_limit,
            params=r.params,
            control_options=r.control_options,
        )
    except DivergenceError as exc:
        return {**row, "diverged": str(exc)}
    final = float(res.log["error"][-1])
    return {
        **row,
        "AVE": res.statistics["AVE"],
        "MAX": res.statistics["MAX"],
        "final_error": final,
        "diverged": None,
    }


def check_errata(rows: Any) -> None:
    """ValueError saying what is wrong unless ``rows`` is a whole, finite :func:`errata_effects` result."""
    labels = [r.label for r in ERRATA_READINGS]
    if (
        not isinstance(rows, list)
        or [r.get("reading") if isinstance(r, dict) else None for r in rows] != labels
    ):
        raise ValueError(f"the errata rows are not one per reading of ERRATA_READINGS: {rows!r:.200}")
    for row in rows:
        numbers = [row.get(k) for k in ("AVE", "MAX", "final_error")]
        if isinstance(row.get("diverged"), str):
            ok = all(v is None for v in numbers)
        else:
            ok = row.get("diverged", "") is None and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in numbers
            )
        if not ok:
            raise ValueError(f"the errata row {row!r} is neither finite statistics nor a divergence")
