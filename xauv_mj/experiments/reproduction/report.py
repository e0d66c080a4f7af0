"""The reproduction report (REPORT.md): tables, the claims of Section 4 with verdicts, plant differences.

Every number in the report is computed here from the episode logs; nothing is typed in.
"""

from __future__ import annotations

import math
import os
import pathlib
from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from xauv_mj.control.paper.controllers import CONTROLLERS
from xauv_mj.experiments.files import atomic_write_text
from xauv_mj.experiments.logs import steady_state_statistics
from xauv_mj.experiments.reproduction.claims import claims, effort, transient_iae
from xauv_mj.experiments.reproduction.scenarios import PLANTS, Run
from xauv_mj.tasks.scenarios import STEADY_STATE_START, Scenario

Log = Mapping[str, np.ndarray]
PLANT_SHORT = {"paper": "ODE", "mujoco": "planar", "mujoco-6dof": "6-DOF"}
_TRACKS = 0.05  # (Meters) an errata reading "tracks" below this steady-state mean error


def _table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    def cells(r: Sequence[str]) -> str:
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |"  # a bare | splits the cell

    return "\n".join([cells(header), "|" + "---|" * len(header)] + [cells(r) for r in rows])


def _cm(x: float) -> str:
    return f"{100.0 * x:.3f}"


def plant_differences(
    results: Mapping[str, Log], scenarios: Mapping[str, Scenario], plants: Sequence[str] = PLANTS
) -> list[dict[str, float | str]]:
    """Per scenario: steady-state mean error on every plant and the largest gap to the paper ODE."""
    rows = []
    for role, sc in scenarios.items():
        logs = {p: results[Run(sc, "proposed", p).key] for p in plants}
        ref = logs["paper"]
        row: dict[str, float | str] = {"scenario": role}
        for p, lg in logs.items():
            row[f"AVE {p}"] = steady_state_statistics(lg)["AVE"]
            if p != "paper":
                n = min(len(lg["t"]), len(ref["t"]))
                dx = np.hypot(lg["x"][:n] - ref["x"][:n], lg["z"][:n] - ref["z"][:n])
                row[f"max |pos - paper| {p}"] = float(dx.max())
            lag = np.asarray(lg["fins_cmd"]) - np.asarray(lg["fins"])
            row[f"servo lag rms {p}"] = float(np.sqrt(np.mean(lag * lag)))
            row[f"max |roll| {p}"] = float(np.max(np.abs(lg["roll"])))
            row[f"max |yaw| {p}"] = float(np.max(np.abs(np.unwrap(lg["yaw"]))))
            row[f"max |y| {p}"] = float(np.max(np.abs(lg["y"])))
        rows.append(row)
    return rows


def explain_differences(diffs: Sequence[Mapping[str, float | str]], plants: Sequence[str]) -> list[str]:
    """Sentences that name the cause of each visible plant difference, with its size."""
    by = {d["scenario"]: d for d in diffs}
    out = []
    nom = by.get("nominal")
    if nom is not None and "mujoco" in plants:
        out.append(
            f"- Servo lag and rigid-body coupling: MuJoCo's fins are bodies on position servos; their RMS "
            f"lag behind the command is {math.degrees(float(nom['servo lag rms mujoco'])):.2f} deg in the "
            f"nominal run (the paper ODE applies the command at once). Together with the rigid-body "
            f"coupling m z_g (u_dot, q_dot) that eq. (2) omits (erratum 9) it moves the planar trajectory "
            f"by at most {float(nom['max |pos - paper| mujoco']):.3f} m from the paper ODE's during the "
            f"saturated start; in steady state the mean errors differ by "
            f"{100 * abs(float(nom['AVE mujoco']) - float(nom['AVE paper'])):.3f} cm."
        )
    if "mujoco-6dof" in plants:
        out += _explain_6dof(diffs)
    return out


def _explain_6dof(diffs: Sequence[Mapping[str, float | str]]) -> list[str]:
    worst = max(diffs, key=lambda d: float(d["max |roll| mujoco-6dof"]))
    out = [
        f"- 6-DOF coupling: the propeller's roll torque and any stuck or asymmetric fin produce roll "
        f"and yaw that the paper's vertical-plane allocator ignores; on the 6-DOF plant a heading and "
        f"roll hold with a 3-axis allocator (beyond the paper) counters them. Largest roll "
        f"{math.degrees(float(worst['max |roll| mujoco-6dof'])):.1f} deg (scenario {worst['scenario']}), "
        f"with yaw {math.degrees(float(worst['max |yaw| mujoco-6dof'])):.1f} deg and lateral excursion "
        f"{float(worst['max |y| mujoco-6dof']):.3f} m."
    ]
    failed = [d for d in diffs if float(d["AVE mujoco-6dof"]) > 0.1]
    if failed:
        listed = ", ".join(f"{d['scenario']} {float(d['AVE mujoco-6dof']):.2f} m" for d in failed)
        out.append(
            f"- Stuck fins in 6 DOF: with one fin stuck the three others must hold heading and roll "
            f"as well as pitch; with the yaw-first priority of the hold, some stuck angles leave too "
            f"little pitch authority and depth is lost (steady-state mean error on the 6-DOF plant: "
            f"{listed}), while the paper ODE, which has no yaw or roll to hold, tracks all of them."
        )
    return out


class _Report:
    """The sections of REPORT.md, each from the results of one reproduction."""

    def __init__(self, results: Mapping[str, Log], scenarios: Mapping[str, Scenario], plants: Sequence[str]):
        self.results, self.scenarios, self.plants = results, scenarios, plants

    def log(self, role: str, controller: str = "proposed", plant: str = "paper", lateral_hold=None) -> Log:
        return self.results[Run(self.scenarios[role], controller, plant, lateral_hold).key]

    def header(self, meta: Mapping[str, str]) -> list[str]:
        md = ["# Reproduction of Xia et al. (2020), Section 4", ""]
        md += [f"- {k}: {v}" for k, v in meta.items()]
        return md + [
            "",
            "Every number below is computed by `xauv reproduce` from the runs it made; nothing is typed in.",
            "Position error is the Euclidean distance to the reference point; steady state is t >= "
            f"{STEADY_STATE_START:.0f} s.",
            "",
        ]

    def claims(self) -> list[str]:
        md = ["## Claims of Section 4 (paper ODE plant)", ""]
        cl = claims(self.results, self.scenarios, "paper")
        verdicts = [(c.section, c.text, c.measure, c.value, _verdict(c.confirmed)) for c in cl]
        md.append(_table(("section", "claim", "deciding measure", "measured", "verdict"), verdicts))
        md += [
            "",
            f"{sum(c.confirmed for c in cl)} of {len(cl)} claims confirmed on the paper's own model.",
            "",
        ]
        for plant in self.plants[1:]:
            other = claims(self.results, self.scenarios, plant)
            failed = "; ".join(c.text for c in other if not c.confirmed)
            md.append(
                f"On {plant}: {sum(c.confirmed for c in other)} of {len(other)} confirmed"
                + (f" (not confirmed: {failed})." if failed else ".")
            )
        return md + [""]

    def controllers(self) -> list[str]:
        rows = []
        for plant in self.plants:
            for c in CONTROLLERS:
                lg = self.log("nominal", c, plant)
                ss, ef = steady_state_statistics(lg), effort(lg)
                rows.append(
                    (plant, c, _cm(ss["AVE"]), _cm(ss["MAX"]), _cm(ss["STDEV"]), f"{transient_iae(lg):.2f}")
                    + (f"{ef['fin_effort']:.4f}", f"{ef['thrust_energy']:.1f}")
                )
        head = ("plant", "controller", "AVE (cm)", "MAX (cm)", "STDEV (cm)", "IAE t<=50 s (m s)")
        head += ("fin effort (rad^2 s)", "thrust energy (J)")
        return ["## Controllers, nominal run (Figs. 4-9)", "", _table(head, rows)]

    def scenario_table(self) -> list[str]:
        rows = []
        for role, sc in self.scenarios.items():
            for plant in self.plants:
                lg = self.log(role, plant=plant)
                ss, ef = steady_state_statistics(lg), effort(lg)
                rows.append(
                    (role, plant, f"{sc.xi:.2f}", _cm(ss["AVE"]), _cm(ss["MAX"]), _cm(ss["STDEV"]))
                    + (f"{ef['fin_effort']:.4f}", f"{ef['thrust_energy']:.1f}")
                )
        head = ("scenario", "plant", "xi", "AVE (cm)", "MAX (cm)", "STDEV (cm)")
        head += ("fin effort (rad^2 s)", "thrust energy (J)")
        return ["", "## Scenarios with the proposed controller (Figs. 10-23)", "", _table(head, rows)]

    def xi_tradeoff(self) -> list[str]:
        rows = []
        for role in (k for k in self.scenarios if k.startswith("xi")):
            ss = steady_state_statistics(self.log(role))
            rows.append(
                (role[2:], _cm(ss["AVE"]), _cm(ss["MAX"]), f"{effort(self.log(role))['fin_effort']:.4f}")
            )
        head = ("xi", "AVE (cm)", "MAX (cm)", "fin effort (rad^2 s)")
        return ["", "## The xi trade-off on case 8", "", _table(head, rows)]

    def plants_section(self) -> list[str]:
        diffs = plant_differences(self.results, self.scenarios, self.plants)
        cols = [
            ("AVE (cm)", "AVE {}", 100.0, PLANTS),
            ("max gap to paper ODE (cm)", "max |pos - paper| {}", 100.0, PLANTS[1:]),
            ("RMS servo lag (deg)", "servo lag rms {}", math.degrees(1.0), PLANTS[1:]),
            ("max roll (deg)", "max |roll| {}", math.degrees(1.0), PLANTS[2:]),
            ("max yaw (deg)", "max |yaw| {}", math.degrees(1.0), PLANTS[2:]),
            ("max lateral y (m)", "max |y| {}", 1.0, PLANTS[2:]),
        ]
        header, keys = ["scenario"], []
        for title, pattern, scale, which in cols:
            for p in (p for p in which if p in self.plants):
                header.append(f"{title}, {PLANT_SHORT[p]}")
                keys.append((pattern.format(p), scale))
        rows = [[str(d["scenario"])] + [f"{scale * float(d[k]):.3g}" for k, scale in keys] for d in diffs]
        md = ["", "## Paper model against rigid-body physics", "", _table(header, rows), ""]
        md += [
            "Plants: ODE = the paper's eqs. (1)-(4); planar = MuJoCo rigid body with the paper's 3 DOF, "
            "articulated fins on servos; 6-DOF = MuJoCo free body with the lateral coefficients and the heading "
            "and roll hold. What the differences come from:",
            "",
        ]
        return md + explain_differences(diffs, self.plants) + self.without_hold()

    def without_hold(self) -> list[str]:
        if "mujoco-6dof" not in self.plants:
            return []
        rows = []
        for role in ("nominal", "case5"):
            lg = self.log(role, plant="mujoco-6dof", lateral_hold=False)
            rows.append(
                (role, _cm(steady_state_statistics(lg)["AVE"]))
                + (f"{math.degrees(np.max(np.abs(np.unwrap(lg['yaw'])))):.1f}",)
                + (f"{math.degrees(np.max(np.abs(lg['roll']))):.1f}", f"{np.max(np.abs(lg['y'])):.2f}")
            )
        head = ("scenario", "AVE (cm)", "max |yaw| (deg)", "max |roll| (deg)", "max |y| (m)")
        return [
            "",
            "Without the hold (the paper's controller alone on the 6-DOF plant):",
            "",
            _table(head, rows),
        ]


def _verdict(confirmed: bool) -> str:
    return "confirmed" if confirmed else "NOT confirmed"


def errata_table(errata: Sequence[Mapping[str, float | str | None]]) -> list[str]:
    """The errata section from :func:`~xauv_mj.experiments.reproduction.scenarios.errata_effects`."""
    if not errata:
        return []
    rows = []
    for e in errata:
        if e["diverged"] is not None:
            rows.append((e["reading"], "-", "-", f"diverged ({e['diverged']})"))
            continue
        outcome = "tracks" if e["AVE"] < _TRACKS else f"fails: final error {e['final_error']:.2f} m"
        rows.append((e["reading"], _cm(e["AVE"]), _cm(e["MAX"]), outcome))
    return [
        "",
        "## Errata, measured on the closed loop (paper ODE)",
        "",
        "The degrees rows test a reading of Section 4.4: the paper's case-8 contrast between xi = 0.5 "
        "and xi = 1 appears when the fin angles enter the cost (39) in degrees, which also spoils "
        "the nominal run.",
        "",
        _table(("reading", "AVE (cm)", "MAX (cm)", "outcome"), rows),
    ]


def write_report(
    path: pathlib.Path,
    results: Mapping[str, Log],
    scenarios: Mapping[str, Scenario],
    figures: Sequence[str],
    meta: Mapping[str, str],
    plants: Sequence[str] = PLANTS,
    errata: Sequence[Mapping[str, float | str | None]] = (),
    extra: Sequence[str] = (),
) -> str:
    """Write the reproduction report to ``path`` and return its text; ``extra`` lines (the 6-DOF
    fault section) come before the figures."""
    r = _Report(results, scenarios, plants)
    md = r.header(meta) + r.claims() + r.controllers() + r.scenario_table() + r.xi_tradeoff()
    md += r.plants_section() + errata_table(errata) + list(extra)
    md += ["", "## Figures", ""]
    md += [f"![{pathlib.Path(f).stem}]({os.path.relpath(f, path.parent)})" for f in figures]
    text = "\n".join(md) + "\n"
    atomic_write_text(path, text)
    return text
