"""Figures from episode logs: the reproduction's Figs. 4-23, the plant overlays and the demo's tracking plot.

Every plotting function takes episode logs (mappings of named arrays, see
:mod:`xauv_mj.experiments.logs`) and writes one PNG, atomically. Colours are fixed per controller and
per plant so that every figure reads the same way. :func:`make_figures` draws the reproduction's set.
"""

from __future__ import annotations

import os
import pathlib
from collections.abc import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from xauv_mj.control.paper.controllers import CONTROLLERS
from xauv_mj.experiments import palette
from xauv_mj.experiments.files import atomic_path
from xauv_mj.experiments.logs import steady_state_statistics
from xauv_mj.experiments.reproduction.claims import effort
from xauv_mj.experiments.reproduction.scenarios import PLANTS, Run, sweep_angles
from xauv_mj.tasks.scenarios import Scenario

Log = Mapping[str, np.ndarray]

CONTROLLER_COLOURS = {"proposed": "#d62728", "pid": "#1f77b4", "smc": "#2ca02c"}
PLANT_LABELS = {"paper": "paper ODE", "mujoco": "MuJoCo planar", "mujoco-6dof": "MuJoCo 6-DOF"}
CASE_COLOURS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf"]
FIN_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"]
DESIRED = dict(color="black", linestyle="--", linewidth=1.0, label="desired")


def _save(fig, path: str | os.PathLike) -> str:
    fig.tight_layout()
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)
    return str(path)


def _depth_axis(ax) -> None:
    ax.invert_yaxis()  # depth grows downward, as the vehicle sees it
    ax.set_xlabel("x (m)")
    ax.set_ylabel("depth z (m)")
    ax.grid(alpha=0.3)


def trajectories(
    path: str | os.PathLike, logs: Mapping[str, Log], colours: Mapping[str, str], title: str
) -> str:
    """Desired and actual paths in the vertical plane (Figs. 4, 10, 16, 20, 22)."""
    fig, ax = plt.subplots(figsize=(8, 3.6))
    first = next(iter(logs.values()))
    ax.plot(first["x_d"], first["z_d"], **DESIRED)
    for label, log in logs.items():
        ax.plot(log["x"], log["z"], color=colours[label], linewidth=1.3, label=label)
    _depth_axis(ax)
    ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    return _save(fig, path)


def errors(path: str | os.PathLike, logs: Mapping[str, Log], colours: Mapping[str, str], title: str) -> str:
    """Position tracking error against time (Figs. 5, 11, 17), linear and log scale."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
    for label, log in logs.items():
        for ax in axes:
            ax.plot(log["t"], log["error"], color=colours[label], linewidth=1.1, label=label)
    axes[0].set_ylabel("position error (m)")
    axes[1].set_yscale("log")
    axes[1].set_ylabel("position error (m, log)")
    for ax in axes:
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    return _save(fig, path)


def statistics_bars(
    path: str | os.PathLike, stats: Mapping[str, Mapping[str, float]], colours: Mapping[str, str], title: str
) -> str:
    """Steady-state AVE, MAX and STDEV of the position error (Figs. 6, 12), in cm."""
    names = ("AVE", "MAX", "STDEV")
    labels = list(stats)
    fig, ax = plt.subplots(figsize=(7, 3.4))
    width = 0.8 / max(len(labels), 1)
    for k, label in enumerate(labels):
        vals = [100.0 * stats[label][n] for n in names]
        ax.bar(np.arange(3) + k * width, vals, width, color=colours[label], label=label)
    ax.set_xticks(np.arange(3) + 0.4 - width / 2)
    ax.set_xticklabels(names)
    ax.set_ylabel("steady-state error (cm)")
    ax.set_yscale("log")
    ax.set_title(title)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    return _save(fig, path)


def control_inputs(path: str | os.PathLike, log: Log, title: str) -> str:
    """Thrust and the four fin angles against time (Figs. 7, 19, 21, 23)."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    axes[0].plot(log["t"], log["thrust"], color="black", linewidth=1.0)
    axes[0].set_ylabel("thrust X_T (N)")
    for i in range(4):
        axes[1].plot(
            log["t"], np.degrees(log["fins"][:, i]), color=FIN_COLOURS[i], linewidth=1.0, label=f"fin {i + 1}"
        )
    axes[1].set_ylabel("fin angle (deg)")
    axes[1].set_xlabel("t (s)")
    axes[1].legend(fontsize=8, ncol=4)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return _save(fig, path)


def velocity_estimates(path: str | os.PathLike, log: Log, title: str) -> str:
    """ESO estimates of u and w against the truth (Figs. 8-9)."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for ax, name, unit in ((axes[0], "u", "m/s"), (axes[1], "w", "m/s")):
        ax.plot(log["t"], log[name], color="black", linewidth=1.2, label=f"{name} (true)")
        ax.plot(
            log["t"],
            log[name + "_hat"],
            color="#d62728",
            linestyle="--",
            linewidth=1.2,
            label=f"{name} estimate",
        )
        ax.set_ylabel(f"{name} ({unit})")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[1].set_xlabel("t (s)")
    fig.suptitle(title)
    return _save(fig, path)


def disturbance_estimates(path: str | os.PathLike, logs: Mapping[str, Log], title: str) -> str:
    """Disturbance-observer estimates against the applied disturbances (Figs. 13-15)."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    units = {"d_u": "m/s^2", "d_w": "m/s^2", "d_q": "rad/s^2"}
    for k, (label, log) in enumerate(logs.items()):
        c = CASE_COLOURS[k % len(CASE_COLOURS)]
        for ax, name in zip(axes, ("d_u", "d_w", "d_q")):
            ax.plot(log["t"], log[name], color=c, linewidth=1.2, label=f"{label} true")
            ax.plot(
                log["t"],
                log[name + "_hat"],
                color=c,
                linestyle="--",
                linewidth=1.0,
                label=f"{label} estimate",
            )
    for ax, name in zip(axes, ("d_u", "d_w", "d_q")):
        ax.set_ylabel(f"{name} ({units[name]})")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(title)
    return _save(fig, path)


def fin_allocation(path: str | os.PathLike, logs: Mapping[str, Log], title: str) -> str:
    """Fin angles of several runs side by side (Fig. 19)."""
    n = len(logs)
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.9 * n + 0.6), sharex=True, squeeze=False)
    for ax, (label, log) in zip(axes[:, 0], logs.items()):
        for i in range(4):
            ax.plot(
                log["t"],
                np.degrees(log["fins"][:, i]),
                color=FIN_COLOURS[i],
                linewidth=0.9,
                label=f"fin {i + 1}",
            )
        ax.set_ylabel("deg")
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("t (s)")
    fig.suptitle(title)
    return _save(fig, path)


def sweep(
    path: str | os.PathLike,
    xs: Sequence[float],
    series: Mapping[str, Sequence[float]],
    xlabel: str,
    ylabel: str,
    title: str,
) -> str:
    """A statistic against a swept parameter (Fig. 18 and the xi trade-off)."""
    fig, ax = plt.subplots(figsize=(7, 3.4))
    for k, (label, ys) in enumerate(series.items()):
        ax.plot(xs, ys, marker="o", color=CASE_COLOURS[k % len(CASE_COLOURS)], label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def tradeoff(
    path: str | os.PathLike,
    fin_efforts: Sequence[float],
    mean_errors: Sequence[float],
    labels: Sequence[str],
    title: str,
) -> str:
    """Tracking error against fin effort, one point per xi (the xi trade-off)."""
    fig, ax = plt.subplots(figsize=(6, 3.8))
    ax.plot(fin_efforts, np.asarray(mean_errors) * 100.0, marker="o", color="#d62728")
    for e, r, lab in zip(fin_efforts, mean_errors, labels):
        ax.annotate(lab, (e, 100.0 * r), textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.set_xlabel("fin effort  integral delta^T delta dt (rad^2 s)")
    ax.set_ylabel("steady-state mean error (cm)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plant_overlay(path: str | os.PathLike, logs: Mapping[str, Log], title: str) -> str:
    """One scenario on every plant: error, pitch, fins' mean, and the 6-DOF lateral motion."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 6))
    for i, (plant, log) in enumerate(logs.items()):
        c = palette.plant_colour(plant, i)[0]  # as in the videos
        lab = PLANT_LABELS[plant]
        axes[0, 0].plot(log["t"], log["error"], color=c, label=lab, linewidth=1.1)
        axes[0, 1].plot(log["t"], np.degrees(log["theta"]), color=c, label=lab, linewidth=1.1)
        axes[1, 0].plot(log["t"], log["thrust"], color=c, label=lab, linewidth=1.0)
        if plant == "mujoco-6dof":
            axes[1, 1].plot(log["t"], np.degrees(log["roll"]), color=c, label="roll (deg)")
            axes[1, 1].plot(
                log["t"], np.degrees(np.unwrap(log["yaw"])), color=c, linestyle="--", label="yaw (deg)"
            )
            axes[1, 1].plot(log["t"], 100.0 * log["y"], color=c, linestyle=":", label="lateral y (cm)")
    axes[0, 0].set_ylabel("position error (m)")
    axes[0, 0].set_yscale("log")
    axes[0, 1].set_ylabel("pitch (deg)")
    axes[1, 0].set_ylabel("thrust (N)")
    axes[1, 1].set_ylabel("6-DOF horizontal-plane motion")
    for ax in axes.ravel():
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.suptitle(title)
    return _save(fig, path)


def tracking_plot(log: Log, path: str | os.PathLike, title: str) -> str:
    """Desired and actual path in the vertical plane and the position error against time (the demo's plot)."""
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(8, 6))
    ax0.plot(log["x_d"], log["z_d"], **DESIRED)
    ax0.plot(log["x"], log["z"], color=CONTROLLER_COLOURS["proposed"], linewidth=1.4, label="vehicle")
    _depth_axis(ax0)
    ax0.legend(loc="best", fontsize=8)
    ax0.set_title(title)
    ax1.semilogy(
        log["t"], np.maximum(log["error"], 1e-5), color=CONTROLLER_COLOURS["proposed"], linewidth=1.2
    )
    ax1.set_xlabel("t (s)")
    ax1.set_ylabel("position error (m)")
    ax1.grid(alpha=0.3, which="both")
    return _save(fig, path)


def make_figures(
    results: Mapping[str, Log],
    scenarios: Mapping[str, Scenario],
    out: pathlib.Path,
    plants: Sequence[str] = PLANTS,
) -> list[str]:
    """Every figure of the reproduction, as PNG files in ``out``; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)

    def log(role: str, controller: str = "proposed", plant: str = "paper") -> Log:
        return results[Run(scenarios[role], controller, plant).key]

    paths = _nominal_figures(log, out) + _disturbance_figures(log, out)
    paths += _stuck_figures(log, scenarios, out) + _case8_figures(log, scenarios, out)
    for role in ("nominal", "case2", "case5", "case8"):
        title = f"{scenarios[role].description}: three plants"
        paths.append(
            plant_overlay(out / f"plants_{role}.png", {p: log(role, plant=p) for p in plants}, title)
        )
    return paths


def _nominal_figures(log, out: pathlib.Path) -> list[str]:
    """Figs. 4-9: the three controllers on the nominal run."""
    nominal = {c: log("nominal", c) for c in CONTROLLERS}
    cc = CONTROLLER_COLOURS
    stats = {c: steady_state_statistics(v) for c, v in nominal.items()}
    return [
        trajectories(out / "fig04_tracking.png", nominal, cc, "Trajectory tracking, paper ODE"),
        errors(out / "fig05_errors.png", nominal, cc, "Position tracking error, paper ODE"),
        statistics_bars(out / "fig06_statistics.png", stats, cc, "Steady-state error (t >= 50 s)"),
        control_inputs(out / "fig07_inputs.png", nominal["proposed"], "Control inputs, proposed"),
        velocity_estimates(
            out / "fig08_09_velocity_estimates.png", nominal["proposed"], "ESO estimates of u and w"
        ),
    ]


def _disturbance_figures(log, out: pathlib.Path) -> list[str]:
    """Figs. 10-15: disturbance cases 1-3."""
    dist = {f"case {k}": log(f"case{k}") for k in (1, 2, 3)}
    dcol = dict(zip(dist, CASE_COLOURS))
    stats = {k: steady_state_statistics(v) for k, v in dist.items()}
    return [
        trajectories(
            out / "fig10_disturbance_tracking.png", dist, dcol, "Trajectories under disturbance cases 1-3"
        ),
        errors(out / "fig11_disturbance_errors.png", dist, dcol, "Errors under cases 1-3"),
        statistics_bars(
            out / "fig12_disturbance_statistics.png", stats, dcol, "Steady-state error, cases 1-3"
        ),
        disturbance_estimates(
            out / "fig13_15_disturbance_estimates.png", dist, "Disturbance observer estimates"
        ),
    ]


def _stuck_figures(log, scenarios: Mapping[str, Scenario], out: pathlib.Path) -> list[str]:
    """Figs. 16-19: one stuck fin (cases 4-7) and the stuck-angle sweep."""
    stuck = {
        scenarios[f"case{k}"].description.split(":")[1].split(",")[0].strip(): log(f"case{k}")
        for k in (4, 5, 6, 7)
    }
    scol = dict(zip(stuck, CASE_COLOURS))
    angles = sweep_angles(scenarios)
    sweep_stats = [steady_state_statistics(log(f"sweep{a:+d}")) for a in angles]
    return [
        trajectories(out / "fig16_stuck_tracking.png", stuck, scol, "One fin stuck (cases 4-7, xi = 0.5)"),
        errors(out / "fig17_stuck_errors.png", stuck, scol, "Errors with one fin stuck"),
        sweep(
            out / "fig18_stuck_sweep.png",
            angles,
            {n: [100 * s[n] for s in sweep_stats] for n in ("AVE", "MAX", "STDEV")},
            "stuck angle of fin 1 (deg)",
            "steady-state error (cm)",
            "Stuck-angle sweep over [-30, 30] deg",
        ),
        fin_allocation(out / "fig19_stuck_allocation.png", stuck, "Fin allocation, cases 4-7"),
    ]


def _case8_figures(log, scenarios: Mapping[str, Scenario], out: pathlib.Path) -> list[str]:
    """Figs. 20-23: two stuck fins (case 8) with xi = 0.5 and 1, and the xi trade-off."""
    c8 = {"xi = 0.5": log("case8"), "xi = 1": log("case8_xi1")}
    colours = {"xi = 0.5": "#1f77b4", "xi = 1": "#d62728"}
    xs = [k for k in scenarios if k.startswith("xi")]
    return [
        trajectories(out / "fig20_22_case8_tracking.png", c8, colours, "Two fins stuck (case 8)"),
        fin_allocation(out / "fig21_23_case8_fins.png", c8, "Fin angles, case 8"),
        tradeoff(
            out / "xi_tradeoff.png",
            [effort(log(k))["fin_effort"] for k in xs],
            [steady_state_statistics(log(k))["AVE"] for k in xs],
            [k[2:] for k in xs],
            "xi trade-off on case 8 (labels: xi)",
        ),
    ]
