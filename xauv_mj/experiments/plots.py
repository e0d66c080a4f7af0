"""Figures of the reproduction, in the spirit of Figs. 4-23 of the paper.

Every function takes episode logs (mappings of named arrays, see :mod:`xauv_mj.experiments.runner`) and writes
one PNG. Colours are fixed per controller and per plant so that every figure reads the same way.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

Log = Mapping[str, np.ndarray]

CONTROLLER_COLOURS = {"proposed": "#d62728", "pid": "#1f77b4", "smc": "#2ca02c"}
PLANT_COLOURS = {"paper": "#444444", "mujoco": "#ff7f0e", "mujoco-6dof": "#9467bd"}
PLANT_LABELS = {"paper": "paper ODE", "mujoco": "MuJoCo planar", "mujoco-6dof": "MuJoCo 6-DOF"}
CASE_COLOURS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf"]
FIN_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"]
DESIRED = dict(color="black", linestyle="--", linewidth=1.0, label="desired")


def _save(fig, path: str) -> str:
    fig.tight_layout()
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)
    return path


def _depth_axis(ax) -> None:
    ax.invert_yaxis()  # depth grows downward, as the vehicle sees it
    ax.set_xlabel("x (m)")
    ax.set_ylabel("depth z (m)")
    ax.grid(alpha=0.3)


def trajectories(path: str, logs: Mapping[str, Log], colours: Mapping[str, str], title: str) -> str:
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


def errors(path: str, logs: Mapping[str, Log], colours: Mapping[str, str], title: str) -> str:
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
    path: str, stats: Mapping[str, Mapping[str, float]], colours: Mapping[str, str], title: str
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


def control_inputs(path: str, log: Log, title: str) -> str:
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


def velocity_estimates(path: str, log: Log, title: str) -> str:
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


def disturbance_estimates(path: str, logs: Mapping[str, Log], title: str) -> str:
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


def fin_allocation(path: str, logs: Mapping[str, Log], title: str) -> str:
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
    path: str,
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
    path: str, effort: Sequence[float], error: Sequence[float], labels: Sequence[str], title: str
) -> str:
    """Tracking error against fin effort, one point per xi (the xi trade-off)."""
    fig, ax = plt.subplots(figsize=(6, 3.8))
    ax.plot(effort, np.asarray(error) * 100.0, marker="o", color="#d62728")
    for e, r, lab in zip(effort, error, labels):
        ax.annotate(lab, (e, 100.0 * r), textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.set_xlabel("fin effort  integral delta^T delta dt (rad^2 s)")
    ax.set_ylabel("steady-state mean error (cm)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plant_overlay(path: str, logs: Mapping[str, Log], title: str) -> str:
    """One scenario on every plant: error, pitch, fins' mean, and the 6-DOF lateral motion."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 6))
    for plant, log in logs.items():
        c = PLANT_COLOURS[plant]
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


def degrees_label(angle: float) -> str:
    """An angle in radians as a label in whole degrees."""
    return f"{math.degrees(angle):+.0f} deg"
