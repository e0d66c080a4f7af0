"""The reproduction's section "The default policy": what ``auto`` flies on the default commands.

``xauv run TASK`` flies ``auto`` (xauv_mj/control/registry.py): the mode the project's own
measurements show best for what the task tells the vehicle. This section runs the default
commands of docs/policies.md, each beside the paper's controller on the same episode, and says
whether each target holds: the 3-D position error (lateral deviation included), mean over
t >= 50 s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from xauv_mj import tasks
from xauv_mj.experiments import executor
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.measures import SUMMARY
from xauv_mj.experiments.reproduction.scenarios import QUICK_TIME_LIMIT

# (task, plant, target): the mean error auto must meet (m), or None where it must stay within
# NOMINAL_TOLERANCE of the paper's controller (the nominal runs, where auto flies it).
DEFAULT_RUNS = (
    ("nominal", "paper", None),
    ("nominal", "mujoco", None),
    ("nominal", "mujoco-6dof", None),
    ("case5", "mujoco-6dof", 0.02),
    ("case6", "mujoco-6dof", 0.02),
    ("case7", "mujoco-6dof", 0.02),
    ("dvl_failure", "mujoco", 0.15),
    ("cross_current", "mujoco-6dof", 0.02),
)
NOMINAL_TOLERANCE = 0.01  # relative: auto's AVE within 1 % of the paper's controller's


def default_episodes(
    plants: Sequence[str], quick: bool = False
) -> list[tuple[Episode, Episode, float | None]]:
    """(auto's episode, the paper controller's, the target) of every default run on ``plants``."""
    duration = QUICK_TIME_LIMIT if quick else None
    out = []
    for task, plant, target in DEFAULT_RUNS:
        if plant not in plants:
            continue
        # the quick horizon ends where the fault tasks' fault would strike: at half of it instead
        options = (
            {"fault_time": QUICK_TIME_LIMIT / 2}
            if quick and "fault_time" in tasks.options(plant, task)
            else {}
        )
        pair = [
            Episode(task, plant, policy, duration=duration, options=options)
            for policy in ("auto", "proposed")
        ]
        out.append((*pair, target))
    return out


def default_rows(store, plants: Sequence[str], jobs: int = 1, quick: bool = False) -> list[dict[str, Any]]:
    """One row per default run: auto's SUMMARY and the paper controller's, and the verdict."""
    triples = default_episodes(plants, quick)
    episodes = [e for auto, paper, _ in triples for e in (auto, paper)]
    values = [r.value for r in executor.execute(episodes, measure=SUMMARY, store=store, jobs=jobs)]
    rows = []
    for k, (auto, _, target) in enumerate(triples):
        mine, paper = values[2 * k], values[2 * k + 1]
        if target is None:
            met = abs(mine["AVE"] - paper["AVE"]) <= NOMINAL_TOLERANCE * paper["AVE"]
        else:
            met = mine["AVE"] <= target
        rows.append(
            {
                "task": auto.task,
                "plant": auto.plant,
                "target": target,
                "auto": mine,
                "paper": paper,
                "met": met,
            }
        )
    return rows


def _cm(v) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{100 * v:.2f}"


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The section as Markdown."""
    lines = [
        "## The default policy (auto)",
        "",
        "What `xauv run TASK --plant P` flies by default (`auto`, xauv_mj/control/registry.py; docs/policies.md),",
        "beside the paper's controller (`--policy proposed`) on the same episode. Errors: the 3-D position",
        "error (lateral deviation included), cm, t >= 50 s. Target: auto's mean error, or (nominal) within",
        f"{100 * NOMINAL_TOLERANCE:.0f} % of the paper's controller's.",
        "",
        "| task | plant | auto flies | auto AVE | auto MAX | auto lateral | proposed AVE | target | met |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        a, p = r["auto"], r["paper"]
        target = "within 1 % of proposed" if r["target"] is None else f"<= {_cm(r['target'])}"
        lines.append(
            f"| {r['task']} | {r['plant']} | {a['flown']} | {_cm(a.get('AVE'))} | {_cm(a.get('MAX'))} "
            f"| {_cm(a.get('AVE_y'))} | {_cm(p.get('AVE'))} | {target} | {'yes' if r['met'] else '**no**'} |"
        )
    return "\n".join(lines) + "\n"
