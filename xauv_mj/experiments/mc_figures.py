"""Monte Carlo figures: the AVE error's CDF per policy, and the error against the largest perturbation."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from xauv_mj.experiments.files import atomic_path
from xauv_mj.experiments.mc_summary import failed, group_key


def _groups(rows: Sequence[Mapping[str, Any]]) -> dict[str, list[Mapping[str, Any]]]:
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


def write_figures(out: Path, rows: Sequence[Mapping[str, Any]], prefix: str = "") -> dict[str, Path]:
    """``prefix``error_cdf.png and ``prefix``error_vs_perturbation.png in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    groups = _groups(rows)
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for label, members in groups.items():
        ave = np.sort([100.0 * r["AVE"] for r in members if not failed(r)])
        if ave.size:
            ax.step(ave, np.arange(1, ave.size + 1) / len(members), where="post", label=label)
    if ax.lines:  # a log axis of nothing raises (a condition where every episode fails)
        ax.set_xscale("log")
    ax.set_xlabel("AVE tracking error, t >= 50 s (cm)")
    ax.set_ylabel("fraction of episodes (failures never reach 1)")
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    paths = {"cdf": _save(fig, out / f"{prefix}error_cdf.png")}
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for label, members in groups.items():
        good = [r for r in members if not failed(r)]
        ax.scatter(
            [100 * r["largest_perturbation"] for r in good], [100 * r["MAX"] for r in good], s=8, label=label
        )
    ax.set_xlabel("largest relative perturbation of the plant (%)")
    ax.set_ylabel("MAX tracking error, t >= 50 s (cm)")
    if any(len(c.get_offsets()) for c in ax.collections):
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    paths["perturbation"] = _save(fig, out / f"{prefix}error_vs_perturbation.png")
    return paths
