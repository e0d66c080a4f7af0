"""Monte Carlo figures: the AVE error's CDF per policy, and the error against the largest perturbation."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from xauv_mj.experiments.files import atomic_path
from xauv_mj.experiments.mc_summary import failed, group_key


def groups_of(rows: Sequence[Mapping[str, Any]]) -> dict[str, list[Mapping[str, Any]]]:
    """The rows by "policy (plant, task)", the figures' groups."""
    out: dict[str, list[Mapping[str, Any]]] = {}
    for r in rows:
        plant, task, policy = group_key(r)
        out.setdefault(f"{policy} ({plant}, {task})", []).append(r)
    return out


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=120)
    plt.close(fig)
    return path


def _log_axis(axis) -> None:
    """A log axis labelled 1, 2, 5 in each decade as plain numbers: a narrow range otherwise gets
    labels on every minor tick, which run into each other."""
    axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0), numticks=12))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


def cdf_figure(groups: Mapping[str, Sequence[Mapping[str, Any]]]):
    """The figure of the AVE error's CDF of each group of rows (failures never reach 1)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for label, members in groups.items():
        ave = np.sort([100.0 * r["AVE"] for r in members if not failed(r)])
        if ave.size:
            ax.step(ave, np.arange(1, ave.size + 1) / len(members), where="post", label=label)
    if ax.lines:  # a log axis of nothing raises (a condition where every episode fails)
        ax.set_xscale("log")
        _log_axis(ax.xaxis)
    ax.set_xlabel("AVE tracking error, t >= 50 s (cm)")
    ax.set_ylabel("fraction of episodes (failures never reach 1)")
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    return fig


def perturbation_figure(groups: Mapping[str, Sequence[Mapping[str, Any]]]):
    """The figure of each row's MAX error against its largest perturbation: failed episodes
    marked x, those with no error to plot (diverged) counted in the title."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    hidden = 0
    for k, (label, members) in enumerate(groups.items()):
        colour = f"C{k}"
        good = [r for r in members if not failed(r)]
        bad = [r for r in members if failed(r) and r.get("MAX") is not None and np.isfinite(r["MAX"])]
        hidden += sum(failed(r) for r in members) - len(bad)
        ax.scatter(
            [100 * r["largest_perturbation"] for r in good],
            [100 * r["MAX"] for r in good],
            s=8,
            color=colour,
            label=label,
        )
        if bad:
            ax.scatter(
                [100 * r["largest_perturbation"] for r in bad],
                [100 * r["MAX"] for r in bad],
                s=24,
                marker="x",
                color=colour,
                label=f"{label}: failed ({len(bad)})",
            )
    ax.set_xlabel("largest relative perturbation of the plant (%)")
    ax.set_ylabel("MAX tracking error, t >= 50 s (cm)")
    if any(len(c.get_offsets()) for c in ax.collections):
        ax.set_yscale("log")
        _log_axis(ax.yaxis)
    if hidden:
        ax.set_title(f"{hidden} diverged episode(s) not shown (no error to plot)", fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    return fig


def write_figures(out: Path, rows: Sequence[Mapping[str, Any]], prefix: str = "") -> dict[str, Path]:
    """``prefix``error_cdf.png (the AVE's CDF per group) and ``prefix``error_vs_perturbation.png
    (MAX against the largest perturbation; failed episodes marked x, diverged ones counted) in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    groups = groups_of(rows)
    return {
        "cdf": _save(cdf_figure(groups), out / f"{prefix}error_cdf.png"),
        "perturbation": _save(perturbation_figure(groups), out / f"{prefix}error_vs_perturbation.png"),
    }
