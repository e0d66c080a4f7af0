"""Reproduction of the paper's Section 4 and the comparison of its model with rigid-body physics.

``reproduce(out_dir, jobs, quick)`` runs every scenario of Sections 4.2-4.4 on three plants (the
paper's ODE, MuJoCo planar, MuJoCo 6-DOF), in parallel processes, caching each episode by its
specification and the code version; then it draws the figures and writes a report whose tables
and claim verdicts are computed from the runs.
"""

from __future__ import annotations

import concurrent.futures as futures
import dataclasses
import hashlib
import json
import math
import os
import pathlib
import time
from collections.abc import Callable, Iterable, Mapping, Sequence

import numpy as np

from xauv_mj.experiments.runner import CONTROLLERS, steady_state_statistics
from xauv_mj.tasks.scenarios import SWEEP_ANGLES_DEG, Scenario, scenario, stuck_sweep

Log = Mapping[str, np.ndarray]

PLANTS = ("paper", "mujoco", "mujoco-6dof")  # the reference first: differences are taken to it
PLANT_SHORT = {"paper": "ODE", "mujoco": "planar", "mujoco-6dof": "6-DOF"}
XI_SWEEP = tuple(round(0.1 * k, 1) for k in range(1, 11))  # 0.1 .. 1.0 on case 8
# --quick keeps every figure and claim but samples the sweeps coarsely and stops soon after the
# steady-state window opens, so that the whole pipeline runs inside the test suite.
QUICK_SWEEP_ANGLES_DEG = (-30, 0, 30)
QUICK_XI_SWEEP = (0.1, 0.5, 1.0)
STEADY_STATE_START = scenario("nominal").steady_state_start  # s, Figs. 6 and 12
T_FINAL_QUICK = 60.0  # s, just past the steady-state start: enough for finite statistics


@dataclasses.dataclass(frozen=True)
class Run:
    """One episode: a scenario of the paper on one plant with one controller."""

    scenario: Scenario
    controller: str = "proposed"
    plant: str = "paper"
    # 6-DOF only: None takes the policy's default (the heading and roll hold, beyond the paper);
    # "none" is the paper's vertical-plane controller alone.
    lateral: str | None = None

    @property
    def key(self) -> str:
        """A file-name-safe identity of the run."""
        s = self.scenario
        name = s.name.replace("+", "p").replace("-", "m")
        lateral = f"_lat{self.lateral}" if self.lateral else ""
        return f"{self.plant}_{self.controller}_{name}_xi{s.xi:.2f}_T{s.time_limit:.0f}{lateral}"


def xi_case8(xi: float) -> Scenario:
    """Table 2's case 8 (fins 1 and 2 stuck at 0 deg) with allocation weight xi."""
    return dataclasses.replace(scenario("case8"), name=f"case8_xi{xi:.2f}", xi=float(xi))


def paper_scenarios(quick: bool = False) -> dict[str, Scenario]:
    """The scenarios of Sections 4.2-4.4 by role, plus the stuck-angle and xi sweeps."""
    out = {
        name: scenario(name)
        for name in (
            "nominal",
            "case1",
            "case2",
            "case3",
            "case4",
            "case5",
            "case6",
            "case7",
            "case8",
            "case8_xi1",
        )
    }
    angles, xis = (QUICK_SWEEP_ANGLES_DEG, QUICK_XI_SWEEP) if quick else (SWEEP_ANGLES_DEG, XI_SWEEP)
    out.update({f"sweep{a:+d}": stuck_sweep(a) for a in angles})
    out.update({f"xi{xi:.1f}": xi_case8(xi) for xi in xis})
    if quick:
        out = {k: v.with_time_limit(T_FINAL_QUICK) for k, v in out.items()}
    return out


def sweep_angles(scenarios: Mapping[str, Scenario]) -> list[int]:
    """The stuck angles (deg) of the sweep scenarios present."""
    return sorted(int(k[5:]) for k in scenarios if k.startswith("sweep"))


def paper_runs(scenarios: Mapping[str, Scenario], plants: Sequence[str] = PLANTS) -> list[Run]:
    """Every episode the reproduction needs, without duplicates."""
    runs: list[Run] = []
    for plant in plants:
        runs += [Run(scenarios["nominal"], c, plant) for c in CONTROLLERS[1:]]
        runs += [Run(s, "proposed", plant) for s in scenarios.values()]
        if plant == "mujoco-6dof":
            runs += [Run(scenarios[k], "proposed", plant, lateral="none") for k in ("nominal", "case5")]
    seen: dict[str, Run] = {}
    for r in runs:
        seen.setdefault(r.key, r)
    return list(seen.values())


# --- Numbers computed from one log -------------------------------------------------------------


def steady_state(log: Log) -> dict[str, float]:
    """AVE, MAX and STDEV of the position error over the steady-state window (Figs. 6, 12), m."""
    stats = steady_state_statistics(log, STEADY_STATE_START)
    if not stats["samples"]:
        raise ValueError(f"the run ends before the steady-state window starts at {STEADY_STATE_START} s")
    return stats


def effort(log: Log) -> dict[str, float]:
    """Fin effort (integral of delta^T delta dt, rad^2 s) and thrust energy (integral |X_T u| dt, J)."""
    t = np.asarray(log["t"])
    fins = np.asarray(log["fins"])
    fin_effort = float(np.trapezoid(np.sum(fins * fins, axis=1), t))
    energy = float(np.trapezoid(np.abs(np.asarray(log["thrust"]) * np.asarray(log["u"])), t))
    return {"fin_effort": fin_effort, "thrust_energy": energy}


def total_variation(x: np.ndarray, t: np.ndarray, start: float = STEADY_STATE_START) -> float:
    """Mean absolute rate of change over the steady-state window: a chattering index (units/s)."""
    sel = t >= start
    x, t = np.asarray(x)[sel], np.asarray(t)[sel]
    if x.ndim == 1:
        x = x[:, None]
    return float(np.sum(np.abs(np.diff(x, axis=0))) / max(t[-1] - t[0], 1e-9))


def transient_iae(log: Log, end: float = STEADY_STATE_START) -> float:
    """Integral of the absolute position error over the transient, m s."""
    t = np.asarray(log["t"])
    sel = t <= end
    return float(np.trapezoid(np.asarray(log["error"])[sel], t[sel]))


def rms_after(a: np.ndarray, b: np.ndarray, t: np.ndarray, start: float = STEADY_STATE_START) -> float:
    """RMS of a - b for t >= start."""
    sel = np.asarray(t) >= start
    d = np.asarray(a)[sel] - np.asarray(b)[sel]
    return float(np.sqrt(np.mean(d * d)))


# --- Claims of Section 4 -----------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Claim:
    """One statement of the paper's Section 4, with the number that decides it."""

    section: str
    text: str
    measure: str
    value: str
    confirmed: bool


def claims(
    results: Mapping[str, Log], scenarios: Mapping[str, Scenario], plant: str = "paper"
) -> list[Claim]:
    """Every claim of Section 4, each decided from the runs on one plant."""

    def log(role: str, controller: str = "proposed") -> Log:
        return results[Run(scenarios[role], controller, plant).key]

    nominal = {c: log("nominal", c) for c in CONTROLLERS}
    ss = {c: steady_state(nominal[c]) for c in CONTROLLERS}
    out: list[Claim] = []

    worst = max(ss[c]["AVE"] for c in CONTROLLERS)
    start = float(nominal["proposed"]["error"][0])
    out.append(
        Claim(
            "4.2",
            "All three controllers regulate the AUV to the desired trajectory.",
            "largest steady-state mean error of the three < 10% of the initial offset",
            f"{100 * worst:.2f} cm of {100 * start:.0f} cm",
            worst < 0.1 * start,
        )
    )
    iae = {c: transient_iae(nominal[c]) for c in CONTROLLERS}
    best = min(iae, key=iae.get)
    out.append(
        Claim(
            "4.2",
            "The proposed controller shows the best transient performance.",
            "smallest integral of |error| over t <= 50 s",
            ", ".join(f"{c} {iae[c]:.2f} m s" for c in CONTROLLERS),
            best == "proposed",
        )
    )
    for stat in ("AVE", "MAX", "STDEV"):
        smallest = min(CONTROLLERS, key=lambda c: ss[c][stat])
        out.append(
            Claim(
                "4.2",
                f"The proposed controller has the smallest steady-state {stat} error.",
                f"steady-state {stat} of the position error, t >= 50 s",
                ", ".join(f"{c} {100 * ss[c][stat]:.3f} cm" for c in CONTROLLERS),
                smallest == "proposed",
            )
        )
    tv = {c: total_variation(nominal[c]["fins_cmd"], nominal[c]["t"]) for c in ("proposed", "smc")}
    out.append(
        Claim(
            "4.2",
            "Compared with SMC the proposed controller is free of chattering.",
            "mean |d delta_cmd/dt| summed over fins, t >= 50 s (rad/s)",
            f"proposed {tv['proposed']:.4f}, smc {tv['smc']:.4f}",
            tv["proposed"] < tv["smc"],
        )
    )
    p = nominal["proposed"]
    thr = float(np.max(np.abs(p["thrust"])))
    fin = float(np.max(np.abs(p["fins_cmd"])))
    fin_measured = float(np.max(np.abs(p["fins"])))
    out.append(
        Claim(
            "4.2",
            "The control inputs stay within their valid range.",
            "max |X_T| <= 6.48 N and max |delta command| <= 30 deg",
            f"{thr:.3f} N, {math.degrees(fin):.3f} deg (measured fin angle {math.degrees(fin_measured):.3f} deg)",
            thr <= 6.48 + 1e-9 and fin <= math.radians(30.0) + 1e-9,
        )
    )
    eu = rms_after(p["u_hat"], p["u"], p["t"])
    ew = rms_after(p["w_hat"], p["w"], p["t"])
    out.append(
        Claim(
            "4.2",
            "The ESOs estimate u and w with small errors.",
            "RMS estimate error for t >= 50 s < 0.01 m/s",
            f"u {1000 * eu:.3f} mm/s, w {1000 * ew:.3f} mm/s",
            max(eu, ew) < 0.01,
        )
    )

    dist = {k: log(f"case{k}") for k in (1, 2, 3)}
    dss = {k: steady_state(dist[k]) for k in dist}
    out.append(
        Claim(
            "4.3",
            "Under disturbance cases 1-3 the controller still tracks well.",
            "largest steady-state mean error < 0.02 m",
            ", ".join(f"case {k} {100 * dss[k]['AVE']:.3f} cm" for k in dss),
            max(d["AVE"] for d in dss.values()) < 0.02,
        )
    )
    out.append(
        Claim(
            "4.3",
            "Tracking accuracy degrades as the disturbance becomes more complicated.",
            "steady-state mean error grows from case 1 to 2 to 3",
            " < ".join(f"{100 * dss[k]['AVE']:.3f}" for k in (1, 2, 3)) + " cm",
            dss[1]["AVE"] < dss[2]["AVE"] < dss[3]["AVE"],
        )
    )
    dob = {
        k: max(rms_after(dist[k][n + "_hat"], dist[k][n], dist[k]["t"]) for n in ("d_u", "d_q")) for k in dist
    }
    out.append(
        Claim(
            "4.3",
            "The disturbance observers estimate the disturbances with small errors.",
            "RMS of (d_hat - d) for d_u and d_q, t >= 50 s, < 20% of the disturbance's RMS",
            ", ".join(f"case {k} {dob[k]:.4f}" for k in dob),
            all(
                dob[k]
                < 0.2 * max(rms_after(dist[k][n], 0 * dist[k][n], dist[k]["t"]) for n in ("d_u", "d_q"))
                for k in dob
            ),
        )
    )

    cases = {c: log(f"case{c}") for c in (4, 5, 6, 7)}
    css = {c: steady_state(cases[c])["AVE"] for c in cases}
    out.append(
        Claim(
            "4.4",
            "With one fin stuck (cases 4-7) the controller still tracks well.",
            "largest steady-state mean error < 0.02 m",
            ", ".join(f"case {c} {100 * v:.3f} cm" for c, v in css.items()),
            max(css.values()) < 0.02,
        )
    )
    angles = sweep_angles(scenarios)
    sweep_ss = [steady_state(log(f"sweep{a:+d}"))["AVE"] for a in angles]
    out.append(
        Claim(
            "4.4",
            "Over stuck angles in [-30, 30] deg tracking errors stay small.",
            f"largest steady-state mean error over {len(angles)} angles < 0.02 m",
            f"{100 * max(sweep_ss):.3f} cm at {angles[int(np.argmax(sweep_ss))]:+d} deg",
            max(sweep_ss) < 0.02,
        )
    )
    tv_nom = total_variation(p["fins"], p["t"], start=0.0)
    tv_stuck = min(total_variation(cases[c]["fins"], cases[c]["t"], start=0.0) for c in cases)
    out.append(
        Claim(
            "4.4",
            "With a stuck fin the other fins move more than in the nominal run.",
            "mean |d delta/dt| over the run, smallest of cases 4-7 vs nominal (rad/s)",
            f"{tv_stuck:.4f} vs {tv_nom:.4f}",
            tv_stuck > tv_nom,
        )
    )
    c8 = {0.5: log("case8"), 1.0: log("case8_xi1")}
    c8ss = {xi: steady_state(c8[xi])["AVE"] for xi in c8}
    out.append(
        Claim(
            "4.4",
            "Two stuck fins (case 8, xi = 0.5) degrade tracking compared with cases 4-7.",
            "steady-state mean error of case 8 > the largest of cases 4-7",
            f"{100 * c8ss[0.5]:.3f} cm vs {100 * max(css.values()):.3f} cm",
            c8ss[0.5] > max(css.values()),
        )
    )
    out.append(
        Claim(
            "4.4",
            "xi = 1 greatly improves case 8 over xi = 0.5.",
            "steady-state mean error at xi = 1 below half of that at xi = 0.5",
            f"{100 * c8ss[1.0]:.3f} cm vs {100 * c8ss[0.5]:.3f} cm",
            c8ss[1.0] < 0.5 * c8ss[0.5],
        )
    )
    e8 = {xi: effort(c8[xi])["fin_effort"] for xi in c8}
    out.append(
        Claim(
            "4.4",
            "xi = 1 moves the fins harder and costs more energy.",
            "fin effort integral delta^T delta dt, xi = 1 vs xi = 0.5",
            f"{e8[1.0]:.3f} vs {e8[0.5]:.3f} rad^2 s",
            e8[1.0] > e8[0.5],
        )
    )
    return out


# --- Running, caching, parallelism --------------------------------------------------------------


def code_version() -> str:
    """A hash of the package's source, tasks and models: cached episodes are valid only for this code."""
    import xauv_mj.models
    import xauv_mj.tasks

    roots = [pathlib.Path(__file__).resolve().parents[1]]
    roots += [pathlib.Path(p).resolve() for m in (xauv_mj.tasks, xauv_mj.models) for p in m.__path__]
    h = hashlib.sha256()
    for root in dict.fromkeys(roots):  # tasks/ and models/ sit inside the package once installed
        for f in sorted(root.rglob("*")):
            if f.suffix not in (".py", ".xml", ".obj", ".stl") or "__pycache__" in f.parts:
                continue
            if f.name in ("reproduce.py", "plots.py"):
                continue  # the report and figure code do not change the episodes
            h.update(f.relative_to(root).as_posix().encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _cache_path(cache_dir: pathlib.Path, run: Run, version: str) -> pathlib.Path:
    return cache_dir / f"{run.key}_{version}.npz"


def _save_npz(path: pathlib.Path, log: Log) -> None:
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, **{k: np.asarray(v) for k, v in log.items()})
    os.replace(tmp, path)


def _load_npz(path: pathlib.Path) -> dict[str, np.ndarray]:
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def run_episodes(
    runs: Sequence[Run],
    episode: Callable[[Run], Log],
    cache_dir: pathlib.Path,
    jobs: int = 1,
    progress: bool = True,
) -> dict[str, dict[str, np.ndarray]]:
    """Run (or load from the cache) every episode; each result is saved as soon as it exists."""
    cache_dir.mkdir(parents=True, exist_ok=True)
    version = code_version()
    results: dict[str, dict[str, np.ndarray]] = {}
    todo = []
    for r in runs:
        path = _cache_path(cache_dir, r, version)
        if path.exists():
            results[r.key] = _load_npz(path)
        else:
            todo.append(r)
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), desc="episodes", unit="ep")
    try:
        if jobs <= 1:
            for r in todo:
                log = episode(r)
                _save_npz(_cache_path(cache_dir, r, version), log)
                results[r.key] = dict(log)
                if bar:
                    bar.update()
        else:
            with futures.ProcessPoolExecutor(max_workers=jobs) as pool:
                pending = {pool.submit(episode, r): r for r in todo}
                for fut in futures.as_completed(pending):
                    r = pending[fut]
                    log = fut.result()
                    _save_npz(_cache_path(cache_dir, r, version), log)
                    results[r.key] = dict(log)
                    if bar:
                        bar.update()
    finally:
        if bar:
            bar.close()
    return results


# --- Figures and report ------------------------------------------------------------------------


def make_figures(
    results: Mapping[str, Log],
    scenarios: Mapping[str, Scenario],
    out: pathlib.Path,
    plants: Sequence[str] = PLANTS,
) -> list[str]:
    """Every figure of the reproduction, as PNG files in ``out``; returns their paths."""
    from xauv_mj.experiments import plots

    out.mkdir(parents=True, exist_ok=True)

    def log(role: str, controller: str = "proposed", plant: str = "paper") -> Log:
        return results[Run(scenarios[role], controller, plant).key]

    paths = []
    nominal = {c: log("nominal", c) for c in CONTROLLERS}
    cc = plots.CONTROLLER_COLOURS
    paths.append(
        plots.trajectories(str(out / "fig04_tracking.png"), nominal, cc, "Trajectory tracking, paper ODE")
    )
    paths.append(
        plots.errors(str(out / "fig05_errors.png"), nominal, cc, "Position tracking error, paper ODE")
    )
    paths.append(
        plots.statistics_bars(
            str(out / "fig06_statistics.png"),
            {c: steady_state(v) for c, v in nominal.items()},
            cc,
            "Steady-state error (t >= 50 s)",
        )
    )
    paths.append(
        plots.control_inputs(str(out / "fig07_inputs.png"), nominal["proposed"], "Control inputs, proposed")
    )
    paths.append(
        plots.velocity_estimates(
            str(out / "fig08_09_velocity_estimates.png"), nominal["proposed"], "ESO estimates of u and w"
        )
    )
    dist = {f"case {k}": log(f"case{k}") for k in (1, 2, 3)}
    dcol = dict(zip(dist, plots.CASE_COLOURS))
    paths.append(
        plots.trajectories(
            str(out / "fig10_disturbance_tracking.png"),
            dist,
            dcol,
            "Trajectories under disturbance cases 1-3",
        )
    )
    paths.append(
        plots.errors(str(out / "fig11_disturbance_errors.png"), dist, dcol, "Errors under cases 1-3")
    )
    paths.append(
        plots.statistics_bars(
            str(out / "fig12_disturbance_statistics.png"),
            {k: steady_state(v) for k, v in dist.items()},
            dcol,
            "Steady-state error, cases 1-3",
        )
    )
    paths.append(
        plots.disturbance_estimates(
            str(out / "fig13_15_disturbance_estimates.png"), dist, "Disturbance observer estimates"
        )
    )
    stuck = {
        scenarios[f"case{k}"].description.split(":")[1].split(",")[0].strip(): log(f"case{k}")
        for k in (4, 5, 6, 7)
    }
    scol = dict(zip(stuck, plots.CASE_COLOURS))
    paths.append(
        plots.trajectories(
            str(out / "fig16_stuck_tracking.png"), stuck, scol, "One fin stuck (cases 4-7, xi = 0.5)"
        )
    )
    paths.append(plots.errors(str(out / "fig17_stuck_errors.png"), stuck, scol, "Errors with one fin stuck"))
    angles = sweep_angles(scenarios)
    sweep = [steady_state(log(f"sweep{a:+d}")) for a in angles]
    paths.append(
        plots.sweep(
            str(out / "fig18_stuck_sweep.png"),
            angles,
            {n: [100 * s[n] for s in sweep] for n in ("AVE", "MAX", "STDEV")},
            "stuck angle of fin 1 (deg)",
            "steady-state error (cm)",
            "Stuck-angle sweep over [-30, 30] deg",
        )
    )
    paths.append(
        plots.fin_allocation(str(out / "fig19_stuck_allocation.png"), stuck, "Fin allocation, cases 4-7")
    )
    c8 = {"xi = 0.5": log("case8"), "xi = 1": log("case8_xi1")}
    paths.append(
        plots.trajectories(
            str(out / "fig20_22_case8_tracking.png"),
            c8,
            {"xi = 0.5": "#1f77b4", "xi = 1": "#d62728"},
            "Two fins stuck (case 8)",
        )
    )
    paths.append(plots.fin_allocation(str(out / "fig21_23_case8_fins.png"), c8, "Fin angles, case 8"))
    xs = [k for k in scenarios if k.startswith("xi")]
    paths.append(
        plots.tradeoff(
            str(out / "xi_tradeoff.png"),
            [effort(log(k))["fin_effort"] for k in xs],
            [steady_state(log(k))["AVE"] for k in xs],
            [k[2:] for k in xs],
            "xi trade-off on case 8 (labels: xi)",
        )
    )
    for role in ("nominal", "case2", "case5", "case8"):
        available = {p: log(role, plant=p) for p in plants}
        paths.append(
            plots.plant_overlay(
                str(out / f"plants_{role}.png"), available, f"{scenarios[role].description}: three plants"
            )
        )
    return paths


def _table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    def cells(r: Sequence[str]) -> str:
        return (
            "| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |"
        )  # a bare | would split the cell

    return "\n".join([cells(header), "|" + "---|" * len(header)] + [cells(r) for r in rows])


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
            row[f"AVE {p}"] = steady_state(lg)["AVE"]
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


def _cm(x: float) -> str:
    return f"{100.0 * x:.3f}"


def write_report(
    path: pathlib.Path,
    results: Mapping[str, Log],
    scenarios: Mapping[str, Scenario],
    figures: Sequence[str],
    meta: Mapping[str, str],
    plants: Sequence[str] = PLANTS,
    errata_rows: Sequence[Sequence[str]] = (),
) -> str:
    """The reproduction report: tables, the claims of Section 4 with verdicts, plant differences."""
    fig_dir = path.parent

    def log(role: str, controller: str = "proposed", plant: str = "paper") -> Log:
        return results[Run(scenarios[role], controller, plant).key]

    md = ["# Reproduction of Xia et al. (2020), Section 4", ""]
    md += [f"- {k}: {v}" for k, v in meta.items()]
    md += [
        "",
        "Every number below is computed by `xauv reproduce` from the runs it made; nothing is typed in.",
        "Position error is the Euclidean distance to the reference point; steady state is t >= "
        f"{STEADY_STATE_START:.0f} s.",
        "",
    ]

    md += ["## Claims of Section 4 (paper ODE plant)", ""]
    cl = claims(results, scenarios, "paper")
    md.append(
        _table(
            ("section", "claim", "deciding measure", "measured", "verdict"),
            [
                (c.section, c.text, c.measure, c.value, "confirmed" if c.confirmed else "NOT confirmed")
                for c in cl
            ],
        )
    )
    md += ["", f"{sum(c.confirmed for c in cl)} of {len(cl)} claims confirmed on the paper's own model.", ""]
    for plant in plants[1:]:
        other = claims(results, scenarios, plant)
        md.append(
            f"On {plant}: {sum(c.confirmed for c in other)} of {len(other)} confirmed"
            + (
                " (not confirmed: " + "; ".join(c.text for c in other if not c.confirmed) + ")."
                if not all(c.confirmed for c in other)
                else "."
            )
        )
    md.append("")

    md += ["## Controllers, nominal run (Figs. 4-9)", ""]
    rows = []
    for plant in plants:
        for c in CONTROLLERS:
            lg = log("nominal", c, plant)
            ss, ef = steady_state(lg), effort(lg)
            rows.append(
                (
                    plant,
                    c,
                    _cm(ss["AVE"]),
                    _cm(ss["MAX"]),
                    _cm(ss["STDEV"]),
                    f"{transient_iae(lg):.2f}",
                    f"{ef['fin_effort']:.4f}",
                    f"{ef['thrust_energy']:.1f}",
                )
            )
    md.append(
        _table(
            (
                "plant",
                "controller",
                "AVE (cm)",
                "MAX (cm)",
                "STDEV (cm)",
                "IAE t<=50 s (m s)",
                "fin effort (rad^2 s)",
                "thrust energy (J)",
            ),
            rows,
        )
    )

    md += ["", "## Scenarios with the proposed controller (Figs. 10-23)", ""]
    rows = []
    for role, sc in scenarios.items():
        for plant in plants:
            lg = log(role, plant=plant)
            ss, ef = steady_state(lg), effort(lg)
            rows.append(
                (
                    role,
                    plant,
                    f"{sc.xi:.2f}",
                    _cm(ss["AVE"]),
                    _cm(ss["MAX"]),
                    _cm(ss["STDEV"]),
                    f"{ef['fin_effort']:.4f}",
                    f"{ef['thrust_energy']:.1f}",
                )
            )
    md.append(
        _table(
            (
                "scenario",
                "plant",
                "xi",
                "AVE (cm)",
                "MAX (cm)",
                "STDEV (cm)",
                "fin effort (rad^2 s)",
                "thrust energy (J)",
            ),
            rows,
        )
    )

    md += ["", "## The xi trade-off on case 8", ""]
    xs = [k for k in scenarios if k.startswith("xi")]
    md.append(
        _table(
            ("xi", "AVE (cm)", "MAX (cm)", "fin effort (rad^2 s)"),
            [
                (
                    k[2:],
                    _cm(steady_state(log(k))["AVE"]),
                    _cm(steady_state(log(k))["MAX"]),
                    f"{effort(log(k))['fin_effort']:.4f}",
                )
                for k in xs
            ],
        )
    )

    md += ["", "## Paper model against rigid-body physics", ""]
    diffs = plant_differences(results, scenarios, plants)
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
        for p in which:
            if p in plants:
                header.append(f"{title}, {PLANT_SHORT[p]}")
                keys.append((pattern.format(p), scale))
    md.append(
        _table(
            header,
            [[str(d["scenario"])] + [f"{scale * float(d[k]):.3g}" for k, scale in keys] for d in diffs],
        )
    )
    md += [
        "",
        "Plants: ODE = the paper's eqs. (1)-(4); planar = MuJoCo rigid body with the paper's 3 DOF, "
        "articulated fins on servos; 6-DOF = MuJoCo free body with the lateral coefficients and the heading "
        "and roll hold. What the differences come from:",
        "",
    ]
    md += explain_differences(diffs, plants)
    if "mujoco-6dof" in plants:
        md += ["", "Without the hold (the paper's controller alone on the 6-DOF plant):", ""]
        rows = []
        for role in ("nominal", "case5"):
            lg = results[Run(scenarios[role], "proposed", "mujoco-6dof", lateral="none").key]
            rows.append(
                (
                    role,
                    _cm(steady_state(lg)["AVE"]),
                    f"{math.degrees(np.max(np.abs(np.unwrap(lg['yaw'])))):.1f}",
                    f"{math.degrees(np.max(np.abs(lg['roll']))):.1f}",
                    f"{np.max(np.abs(lg['y'])):.2f}",
                )
            )
        md.append(
            _table(("scenario", "AVE (cm)", "max |yaw| (deg)", "max |roll| (deg)", "max |y| (m)"), rows)
        )

    if errata_rows:
        md += [
            "",
            "## Errata, measured on the closed loop (paper ODE)",
            "",
            "The degrees rows test a reading of Section 4.4: the paper's case-8 contrast between xi = 0.5 "
            "and xi = 1 appears when the fin angles enter the cost (39) in degrees, which also spoils "
            "the nominal run.",
            "",
        ]
        md.append(_table(("reading", "AVE (cm)", "MAX (cm)", "outcome"), errata_rows))

    md += ["", "## Figures", ""]
    md += [f"![{pathlib.Path(f).stem}]({os.path.relpath(f, fig_dir)})" for f in figures]
    text = "\n".join(md) + "\n"
    tmp = path.with_suffix(".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    return text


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
        worst = max(by.values(), key=lambda d: float(d["max |roll| mujoco-6dof"]))
        out.append(
            f"- 6-DOF coupling: the propeller's roll torque and any stuck or asymmetric fin produce roll "
            f"and yaw that the paper's vertical-plane allocator ignores; on the 6-DOF plant a heading and "
            f"roll hold with a 3-axis allocator (beyond the paper) counters them. Largest roll "
            f"{math.degrees(float(worst['max |roll| mujoco-6dof'])):.1f} deg (scenario {worst['scenario']}), "
            f"with yaw {math.degrees(float(worst['max |yaw| mujoco-6dof'])):.1f} deg and lateral excursion "
            f"{float(worst['max |y| mujoco-6dof']):.3f} m."
        )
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


# --- Episodes ----------------------------------------------------------------------------------

_HORIZONTAL = ("y", "roll", "yaw")  # logged only by the 6-DOF plant; zero by construction elsewhere


def episode(run: Run) -> dict[str, np.ndarray]:
    """Run one episode of ``run`` through the task suite and return its log as plain arrays."""
    from xauv_mj import tasks
    from xauv_mj.control.policy import ControllerPolicy
    from xauv_mj.experiments.runner import run_episode
    from xauv_mj.tasks.common import make_environment

    module = tasks.plant_module(run.plant)
    env = make_environment(run.scenario, module.make_physics, free=run.plant == "mujoco-6dof", random=0)
    kwargs = {} if run.lateral is None else {"lateral": run.lateral}
    policy = ControllerPolicy.for_environment(env, run.controller, **kwargs)
    log = dict(run_episode(env, policy))
    for name in _HORIZONTAL:
        log.setdefault(name, np.zeros_like(log["t"]))
    for name, value in log.items():
        if np.issubdtype(np.asarray(value).dtype, np.floating) and not np.all(np.isfinite(value)):
            raise ValueError(f"episode {run.key} logged non-finite values in {name!r}")
    return log


def errata_effects(time_limit: float) -> list[tuple[str, str, str, str]]:
    """The nominal closed loop on the paper ODE under each printed or alternative reading."""
    from xauv_mj.control.controllers import ControlOptions, make_controller
    from xauv_mj.errors import DivergenceError
    from xauv_mj.experiments.closed_loop import run_paper_closed_loop, steady_state_stats
    from xauv_mj.vehicle.params import VehicleParams

    nominal = scenario("nominal")
    case8 = scenario("case8")
    variants = [
        ("default (corrected E1, E2; printed E5)", nominal, VehicleParams(), ControlOptions()),
        (
            "E1 printed: x_b = -0.611 m",
            nominal,
            dataclasses.replace(VehicleParams(), x_b=-0.611),
            ControlOptions(),
        ),
        (
            "E2 printed: f_q parentheses",
            nominal,
            dataclasses.replace(VehicleParams(), fq_as_printed=True),
            ControlOptions(),
        ),
        ("E5 corrected cross-term f", nominal, VehicleParams(), ControlOptions(f_los="corrected")),
        (
            "E7 no varsigma in the surge law",
            nominal,
            VehicleParams(),
            ControlOptions(varsigma_coupling="none"),
        ),
        ("E8 s(0) = 0 instead of z(0)", nominal, VehicleParams(), ControlOptions(s0="zero")),
        ("case 8, xi = 0.5, delta in radians in (39) (default)", case8, VehicleParams(), ControlOptions()),
        (
            "case 8, xi = 1, delta in radians in (39)",
            dataclasses.replace(case8, xi=1.0),
            VehicleParams(),
            ControlOptions(),
        ),
        (
            "case 8, xi = 0.5, delta in degrees in (39) (unit slip)",
            case8,
            VehicleParams(),
            ControlOptions(allocation_units="deg"),
        ),
        (
            "case 8, xi = 1, delta in degrees in (39) (unit slip)",
            dataclasses.replace(case8, xi=1.0),
            VehicleParams(),
            ControlOptions(allocation_units="deg"),
        ),
        (
            "nominal, delta in degrees in (39) (unit slip)",
            nominal,
            VehicleParams(),
            ControlOptions(allocation_units="deg"),
        ),
    ]
    rows = []
    for label, sc, params, options in variants:
        ctrl = make_controller(
            "proposed", params=params, options=options, xi=sc.xi, stuck_fins=sc.stuck_fin_map or None
        )
        try:
            log = run_paper_closed_loop(
                ctrl, params=params, t_final=time_limit, stuck_fins=sc.stuck_fin_map or None
            )
        except DivergenceError as exc:
            rows.append((label, "-", "-", f"diverged ({exc})"))
            continue
        ss = steady_state_stats(log, STEADY_STATE_START)
        err = log.position_error
        outcome = "tracks" if ss.ave < 0.05 else f"fails: final error {err[-1]:.2f} m"
        rows.append((label, _cm(ss.ave), _cm(ss.max), outcome))
    return rows


def reproduce(
    out_dir: str | os.PathLike = "renders/reproduction",
    jobs: int = 1,
    quick: bool = False,
    plants: Sequence[str] = PLANTS,
    progress: bool = True,
) -> dict[str, object]:
    """Run the whole reproduction; write figures, ``REPORT.md`` and the episode cache into out_dir."""
    if jobs < 1:
        raise ValueError(f"jobs must be a positive integer, got {jobs!r}")
    for p in plants:
        if p not in PLANTS:
            raise ValueError(f"unknown plant {p!r}; expected some of {list(PLANTS)}")
    if "paper" not in plants:
        raise ValueError("the paper plant is the reference of every comparison; include 'paper'")
    from xauv_mj.experiments.runner import ensure_writable_dir

    out = ensure_writable_dir(out_dir)
    t0 = time.perf_counter()
    scenarios = paper_scenarios(quick)
    runs = paper_runs(scenarios, plants)
    version = code_version()
    ran = sum(not _cache_path(out / "cache", r, version).exists() for r in runs)
    results = run_episodes(runs, episode, out / "cache", jobs=jobs, progress=progress)
    t_runs = time.perf_counter() - t0
    figures = make_figures(results, scenarios, out / "figures", plants)
    errata_cache = out / "cache" / f"errata_T{scenarios['nominal'].time_limit:.0f}_{version}.json"
    if errata_cache.exists():
        rows = [tuple(r) for r in json.loads(errata_cache.read_text())]
    else:
        rows = errata_effects(scenarios["nominal"].time_limit)
        tmp = errata_cache.with_suffix(".tmp")
        tmp.write_text(json.dumps(rows))
        os.replace(tmp, errata_cache)
    wall = time.perf_counter() - t0
    meta = {
        "command": f"xauv reproduce --out {out} --jobs {jobs}" + (" --quick" if quick else ""),
        "horizon": f"{scenarios['nominal'].time_limit:.0f} s" + (" (quick)" if quick else ""),
        "episodes": f"{len(runs)} on {len(plants)} plants",
        "code version": version,
        "episodes run (the rest from the cache)": str(ran),
        "wall time": f"{wall:.1f} s ({t_runs:.1f} s of episodes, {jobs} job(s))",
    }
    text = write_report(out / "REPORT.md", results, scenarios, figures, meta, plants, rows)
    (out / "claims.json").write_text(
        json.dumps([dataclasses.asdict(c) for c in claims(results, scenarios, "paper")], indent=1)
    )
    return {
        "report": str(out / "REPORT.md"),
        "figures": figures,
        "episodes": len(runs),
        "ran": ran,
        "wall_time": wall,
        "text": text,
    }


# --- Command line ------------------------------------------------------------------------------


def add_subcommand(subparsers) -> None:
    """``xauv reproduce [--out DIR] [--jobs N] [--quick]``."""
    p = subparsers.add_parser("reproduce", help="reproduce Section 4 on three plants: figures and a report")
    p.add_argument("--out", default="renders/reproduction", help="output folder (default: %(default)s)")
    p.add_argument(
        "--jobs",
        type=int,
        default=os.cpu_count() or 1,
        help="parallel processes (default: the number of cores, %(default)s)",
    )
    p.add_argument(
        "--quick", action="store_true", help=f"{T_FINAL_QUICK:.0f} s horizon and coarse sweeps (CI)"
    )
    p.set_defaults(func=_cli)


def _cli(args) -> int:
    result = reproduce(args.out, jobs=args.jobs, quick=args.quick)
    verdicts = [c["confirmed"] for c in json.loads((pathlib.Path(args.out) / "claims.json").read_text())]
    print(
        f"{result['episodes']} episodes ({result['ran']} run, the rest cached) in {result['wall_time']:.1f} s"
    )
    print(
        f"report:  {result['report']}  ({sum(verdicts)} of {len(verdicts)} claims of Section 4 confirmed on the paper ODE)"
    )
    print(f"figures: {pathlib.Path(args.out) / 'figures'} ({len(result['figures'])} PNG files)")
    return 0
