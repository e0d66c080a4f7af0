"""The report's 6-DOF fault section and its heat maps, from :func:`.six_dof.six_dof_results`.

Map cells show the fin margin (deg) of the straight-and-level trim, or minus the excess of the
binding fin limit where none exists; error cells the steady-state mean position error (lateral
deviation included) of the trim-scheduled controller on the MuJoCo 6-DOF plant, on a log scale.
"""

from __future__ import annotations

import math
import pathlib
from collections.abc import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from xauv_mj.control.six_dof.roll_steering import tie
from xauv_mj.experiments.reproduction.figures import _save
from xauv_mj.experiments.reproduction.six_dof import GRID_TIME_LIMIT, six_dof_results
from xauv_mj.experiments.trim_map import PAIR_ANGLES, PAIRS, PAPER_SPEED

SINGLE_TARGET = 0.02  # m, mean error where a trim exists (one fin)
LATERAL_TARGET = 0.20  # m, max lateral deviation (one fin)
PAIR_TARGET = 0.05  # m, mean error where a trim exists (two fins)


def _deg(v: float) -> str:
    """A margin label: whole degrees, tenths below one degree (so -0.2 does not read -0)."""
    return f"{v:.1f}" if abs(v) < 1.0 else f"{v:.0f}"


def _cell(row: Mapping) -> float:
    """Margin (deg) of a trim, -excess (deg) of a binding fin limit, NaN for another binding."""
    if row["feasible"]:
        return row["margin"]
    return -row["excess"] if row["binding"] == "fin limit" else math.nan


def _key(stuck: Mapping) -> tuple:
    return tuple(sorted((int(k), float(v)) for k, v in stuck.items()))


def _single_grid(rows, speed, angles, value) -> np.ndarray:
    by = {_key(r["stuck"]): r for r in rows if r["speed"] == speed and len(r["stuck"]) == 1}
    grid = np.full((4, len(angles)), math.nan)
    for i in range(4):
        for j, a in enumerate(angles):
            r = by.get(((i + 1, float(a)),))
            if r is not None:
                grid[i, j] = value(r)
    return grid


def _heat(ax, grid, xlabels, ylabels, title, cmap, norm, fmt) -> None:
    im = ax.imshow(grid, cmap=cmap, norm=norm, aspect="auto")
    ax.set_xticks(range(len(xlabels)), [str(v) for v in xlabels], fontsize=7)
    ax.set_yticks(range(len(ylabels)), [str(v) for v in ylabels], fontsize=7)
    ax.set_title(title, fontsize=9)
    for (i, j), v in np.ndenumerate(grid):
        if math.isfinite(v):
            ax.text(j, i, fmt(v), ha="center", va="center", fontsize=6)
    return im


def map_figure(path: pathlib.Path, rows: Sequence[Mapping], angles: Sequence[int]) -> str:
    """Fin margin of the single-fin trims at every speed of the map (one panel per speed)."""
    speeds = sorted({r["speed"] for r in rows})
    fig, axes = plt.subplots(len(speeds), 1, figsize=(9, 2.0 * len(speeds)), squeeze=False)
    norm = matplotlib.colors.TwoSlopeNorm(vcenter=0.0, vmin=-30.0, vmax=30.0)
    for ax, u in zip(axes[:, 0], speeds):
        grid = _single_grid(rows, u, angles, _cell)
        title = f"U = {u:g} m/s: fin margin of the trim (deg); negative: deg beyond the fin limit"
        im = _heat(ax, grid, angles, [1, 2, 3, 4], title, "RdYlGn", norm, _deg)
        ax.set_ylabel("stuck fin")
        fig.colorbar(im, ax=ax, shrink=0.9)
    axes[-1, 0].set_xlabel("stuck angle (deg)")
    return _save(fig, path)


def _pairs_panels(by: Mapping[tuple, float], suptitle: str, cmap, norm, fmt):
    """One heat map per pair of fins (rows: the first fin's angle, columns: the second's) of the
    values ``by`` {stuck key: value}; blank where there is none."""
    fig, axes = plt.subplots(2, 3, figsize=(10, 6))
    for ax, (i, j) in zip(axes.ravel(), PAIRS):
        grid = np.full((len(PAIR_ANGLES), len(PAIR_ANGLES)), math.nan)
        for a, da in enumerate(PAIR_ANGLES):
            for b, db in enumerate(PAIR_ANGLES):
                grid[a, b] = by.get(((i, float(da)), (j, float(db))), math.nan)
        _heat(ax, grid, PAIR_ANGLES, PAIR_ANGLES, f"fins {i} (rows) and {j} (columns)", cmap, norm, fmt)
    fig.suptitle(suptitle)
    return fig


def pairs_figure(path: pathlib.Path, rows: Sequence[Mapping]) -> str:
    """Fin margin of the two-fin trims at the paper's speed, one panel per pair."""
    by = {_key(r["stuck"]): _cell(r) for r in rows if r["speed"] == PAPER_SPEED and len(r["stuck"]) == 2}
    norm = matplotlib.colors.TwoSlopeNorm(vcenter=0.0, vmin=-30.0, vmax=30.0)
    title = f"Two stuck fins at {PAPER_SPEED:g} m/s: trim fin margin (deg); blank: a moment binds"
    return _save(_pairs_panels(by, title, "RdYlGn", norm, "{:.0f}".format), path)


def pairs_errors_figure(path: pathlib.Path, runs: Sequence[Mapping]) -> str:
    """Beside :func:`pairs_figure`, the achieved steady-state mean error of each flown pair."""
    by = {
        _key(r["stuck"]): r["mean"]
        for r in runs
        if r["speed"] == PAPER_SPEED and len(r["stuck"]) == 2 and r["time_limit"] <= GRID_TIME_LIMIT
    }
    norm = matplotlib.colors.LogNorm(vmin=1e-3, vmax=1e2)
    title = (
        f"Two stuck fins at {PAPER_SPEED:g} m/s: achieved mean error (m), t >= 50 s "
        "(blank: not flown, the report says why)"
    )
    return _save(_pairs_panels(by, title, "viridis_r", norm, "{:.2g}".format), path)


def errors_figure(path: pathlib.Path, rows, runs, angles) -> str:
    """Beside the map at the paper's speed, the achieved steady-state mean error of each single fin."""
    achieved = {  # the grid's runs only: the cases' 150 s runs average another window
        _key(r["stuck"]): r["mean"]
        for r in runs
        if r["speed"] == PAPER_SPEED and "disturbance" not in r and r["time_limit"] <= GRID_TIME_LIMIT
    }
    fig, axes = plt.subplots(3, 1, figsize=(9, 6.6))
    norm = matplotlib.colors.TwoSlopeNorm(vcenter=0.0, vmin=-30.0, vmax=30.0)
    grid = _single_grid(rows, PAPER_SPEED, angles, _cell)
    _heat(
        axes[0], grid, angles, [1, 2, 3, 4], "map: straight-and-level fin margin (deg)", "RdYlGn", norm, _deg
    )
    on_path = _single_grid(rows, PAPER_SPEED, angles, lambda r: r.get("sinusoid_margin", math.nan))
    title = "map along the sinusoid: least fin margin of its phases (deg; blank: no level trim)"
    _heat(axes[1], on_path, angles, [1, 2, 3, 4], title, "RdYlGn", norm, _deg)
    err = _single_grid(rows, PAPER_SPEED, angles, lambda r: achieved.get(_key(r["stuck"]), math.nan))
    lognorm = matplotlib.colors.LogNorm(vmin=1e-3, vmax=1e2)
    _heat(
        axes[2],
        err,
        angles,
        [1, 2, 3, 4],
        "achieved mean error (m), t >= 50 s",
        "viridis_r",
        lognorm,
        "{:.2g}".format,
    )
    for ax in axes:
        ax.set_ylabel("stuck fin")
    axes[2].set_xlabel("stuck angle (deg)")
    return _save(fig, path)


def _stuck_text(stuck: Mapping) -> str:
    return (
        " ".join(f"{k}:{float(v):+g}" for k, v in sorted(stuck.items(), key=lambda kv: int(kv[0]))) or "none"
    )


def _map_row(rows, stuck, speed) -> Mapping | None:
    return next((r for r in rows if r["speed"] == speed and _key(r["stuck"]) == _key(stuck)), None)


def _verdict(row: Mapping | None) -> str:
    if row is None:
        return "not mapped"
    if row["feasible"]:
        branch = row.get("branch", "upright")
        return f"{branch} trim, margin {row['margin']:.1f} deg, roll {row['roll']:+.1f} deg"
    return f"no trim: {row['binding']} by {row['excess']:.2g} {row['unit']}"


def _target_lines(rows, runs, n_fins: int, target: float, lateral: float | None) -> list[str]:
    """Counts of the runs with a trim that meet the target, and each miss with its margin."""
    grid = [
        r for r in runs if r["speed"] == PAPER_SPEED and len(r["stuck"]) == n_fins and r["time_limit"] < 150
    ]
    with_trim = [(r, _map_row(rows, r["stuck"], PAPER_SPEED)) for r in grid]
    with_trim = [(r, m) for r, m in with_trim if m is not None and m["feasible"]]

    def met(r) -> bool:
        return r["mean"] <= target and (lateral is None or r["max_lateral"] <= lateral)

    misses = [(r, m) for r, m in with_trim if not met(r)]
    on_path = [(r, m) for r, m in with_trim if m.get("sinusoid_feasible", True)]
    flown = {_key(r["stuck"]) for r in grid}
    unflown = [
        m
        for m in rows
        if m["speed"] == PAPER_SPEED
        and len(m["stuck"]) == n_fins
        and m["feasible"]
        and _key(m["stuck"]) not in flown
    ]
    what = "single stuck fins" if n_fins == 1 else "stuck pairs"
    limit = f"<= {target * 100:.0f} cm mean" + (f", <= {lateral * 100:.0f} cm lateral" if lateral else "")
    out = [
        f"- {what} with a straight-and-level trim at {PAPER_SPEED:g} m/s: {len(with_trim) - len(misses)} "
        f"of {len(with_trim) + len(unflown)} meet {limit}; of the {len(on_path)} flown with a trim at every "
        f"phase of the sinusoid, {sum(met(r) for r, _ in on_path)} meet it."
    ]
    for m in unflown:
        out.append(f"  - miss, not flown: {_stuck_text(m['stuck'])} deg: {_unflown_reason(m)}")
    for r, m in misses:
        out.append(
            f"  - miss: {_stuck_text(r['stuck'])} deg: {r['mean'] * 100:.1f} cm mean, "
            f"{r['max_lateral'] * 100:.1f} cm lateral; the level {m.get('branch', 'upright')} trim leaves "
            f"{m['margin']:.1f} deg of fin margin, {_path_text(m)}"
        )
    return out


def _unflown_reason(m: Mapping) -> str:
    """Why a set with an inverted-only trim is not flown, as a clause with its number."""
    if not m.get("sinusoid_feasible", False):
        return f"its only trim is inverted, {_path_text(m)}"
    if tie({int(k): v for k, v in m["stuck"].items()}) is None:
        return "inverted only, two diagonal free fins: the roll angle moves K only, M and N stay tied"
    return f"inverted only ({m['margin']:.1f} deg of margin), not flown"


def _path_text(m: Mapping) -> str:
    """The map's verdict along the sinusoid, as a clause."""
    if "sinusoid_margin" not in m:
        return "not solved along the sinusoid"
    margin, phase = m["sinusoid_margin"], m["sinusoid_phase"]
    if m["sinusoid_feasible"]:
        return f"the sinusoid's least {margin:.1f} deg (at omega t = {phase:.0f} deg)"
    if math.isnan(margin):
        return f"and along the sinusoid a moment binds at omega t = {phase:.0f} deg"
    return (
        f"but along the sinusoid no trim exists: at omega t = {phase:.0f} deg the fins "
        f"need {-margin:.1f} deg beyond the limit"
    )


def section(results: Mapping, baseline: Mapping[str, float]) -> list[str]:
    """The report's 6-DOF section; ``baseline`` holds today's controller's mean errors (m) by name."""
    rows, runs = results["map"], results["runs"]
    n_trim = {
        u: sum(r["feasible"] for r in rows if r["speed"] == u) for u in sorted({r["speed"] for r in rows})
    }
    n_inverted = {
        u: sum(r["feasible"] and r.get("branch") == "inverted" for r in rows if r["speed"] == u)
        for u in n_trim
    }
    md = ["", "## 6-DOF faults: the trim map and the trim-scheduled controller", ""]
    md += [
        "The trim solver (`xauv_mj/vehicle/trim.py`, `xauv trim`) balances the six equations the MuJoCo "
        "6-DOF plant integrates, with roll, pitch, heading offset, the free fins and the thrust as unknowns, "
        "and keeps the trim with the most fin margin, upright where one exists, else rolled over "
        "(the inverted branch). Stuck sets with a straight-and-level trim, by speed (of them inverted): "
        + ", ".join(
            f"{u:g} m/s: {n} of {sum(1 for r in rows if r['speed'] == u)} ({n_inverted[u]})"
            for u, n in n_trim.items()
        )
        + ".",
        "",
        "Achieved errors (mean of sqrt(e_x^2 + e_z^2 + y^2) over t >= 50 s) are of the mode `auto` flies "
        "(xauv_mj/control/six_dof/modes.py): the trim-scheduled controller (policy `trim_schedule`: roll "
        "and crab references and allocator centre from the trim), "
        "launched upright; for the rows marked inverted, of the inverted-flight policy (`inverted`) "
        "(`xauv_mj/control/six_dof/inverted_flight.py`: the same laws in the virtual upright frame) launched rolled "
        "over at the inverted trim of the path's angle at the path speed: every single fin whose map trim "
        "is the inverted one, cases 5-7, and the pairs whose two free fins tie the yaw to the roll "
        "(fins 1, 2 or 3, 4 stuck), flown with the roll angle steering the yaw "
        "(`xauv_mj/control/six_dof/roll_steering.py`), and those whose free fins tie the pitch to the roll "
        "(fins 1, 4 or 2, 3 stuck), flown with the paper's surge law and an LQG on the fins about the "
        "inverted trim (`xauv_mj/control/six_dof/tied_pitch.py`; linearized there, the roll, pitch-heave and "
        "sway-yaw modes are unstable and each is reachable from the two free fins, "
        "`xauv_mj/vehicle/linearization.py`).",
        "",
    ]
    md += _target_lines(rows, runs, 1, SINGLE_TARGET, LATERAL_TARGET)
    md += _target_lines(rows, runs, 2, PAIR_TARGET, None)
    md += _regression_lines(runs, baseline)
    return md + _case_lines(results, baseline)


def _case_lines(results: Mapping, baseline: Mapping) -> list[str]:
    """The table of cases 5-7 flown over 150 s and more: faster, with speed bursts, inverted."""
    rows, runs = results["map"], results["runs"]
    md = [
        "",
        "| case | path speed | map | mean error | max lateral | final error | today's mean |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in runs:
        if r["time_limit"] < 150 or not r["stuck"]:
            continue
        m = _map_row(rows + results["case_trims"], r["stuck"], r["speed"])
        name = f"fin {_stuck_text(r['stuck'])} deg, {r['time_limit']:g} s"
        if r.get("bursts"):
            name += f", speed bursts +-{r['bursts'][0]:g} m/s every {r['bursts'][1]:g} s"
        if r.get("inverted"):
            name += ", launched rolled over, flown inverted"
        if r["time_limit"] > 150 and "mean_last_150" in r:
            name += f" (mean 50-150 s {r['mean_to_150']:.3g} m, last 150 s {r['mean_last_150']:.3g} m)"
        today = (
            baseline.get((_key(r["stuck"]), r["time_limit"]), math.nan)
            if r["speed"] == PAPER_SPEED
            else math.nan
        )
        md.append(
            f"| {name} | {r['speed']:g} m/s | {_verdict(m)} | {r['mean']:.3g} m | {r['max_lateral']:.3g} m "
            f"| {r['final']:.3g} m | {'-' if math.isnan(today) else f'{today:.3g} m'} |"
        )
    return md


def _regression_lines(runs, baseline: Mapping) -> list[str]:
    """The trim-scheduled controller against today's on the nominal, disturbance and negative-angle
    cases (same window), with the ratio the issue bounds by 1.1."""
    out = ["", "| no-regression case | today's mean | trim-scheduled | ratio |", "|---|---|---|---|"]
    for r in runs:
        if r["speed"] != PAPER_SPEED:
            continue
        if r["stuck"]:
            (fin, angle), *rest = r["stuck"].items()
            if rest or int(fin) != 1 or float(angle) >= 0 or r["time_limit"] >= 150:
                continue
            name, key = f"fin 1 at {float(angle):+g} deg", _key(r["stuck"])
        else:
            name = "nominal" if not r.get("disturbance") else f"disturbance case {r['disturbance']}"
            key = ("disturbance", int(r.get("disturbance", 0)))
        today = baseline.get((key, r["time_limit"]))
        if today is not None:
            out.append(
                f"| {name} | {today * 100:.2f} cm | {r['mean'] * 100:.2f} cm | {r['mean'] / today:.2f} |"
            )
    return out


def baseline_errors(logs: Mapping[str, Mapping], grid_time_limit: float) -> dict:
    """Today's 6-DOF controller's mean errors by (stuck set, horizon s): ``logs`` maps a name
    (``nominal``, ``case2``, ``case5``-``case7``, ``sweep-30``...) to its 6-DOF episode log; the
    sweep's window is cut at the grid's horizon so that both sides average the same seconds."""
    out: dict = {}
    cases = {"case5": 10.0, "case6": 20.0, "case7": 30.0}
    for name, log in logs.items():
        t = np.asarray(log["t"])
        end = grid_time_limit if name.startswith("sweep") else float(t[-1])
        sel = (t >= 50.0 - 1e-9) & (t <= end + 1e-9)
        error = float(np.sqrt(log["e_x"] ** 2 + log["e_z"] ** 2 + log["y"] ** 2)[sel].mean())
        horizon = round(end)
        if name.startswith("sweep"):
            out[(((1, float(name[5:])),), horizon)] = error
        elif name in cases:
            out[(((1, cases[name]),), horizon)] = error
        elif name in ("nominal", "case2"):
            out[(("disturbance", 0 if name == "nominal" else 2), horizon)] = error
    return out


def six_dof_section(
    out: pathlib.Path, logs: Mapping[str, Mapping], jobs: int, quick: bool
) -> tuple[list[str], list[str]]:
    """Run (or read from the cache) the 6-DOF grid; its report lines and figure paths.

    ``logs`` are today's 6-DOF episode logs by scenario name (see :func:`baseline_errors`).
    """
    results = six_dof_results(out, jobs=jobs, quick=quick)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    angles = sorted(
        {int(float(v)) for r in results["map"] if len(r["stuck"]) == 1 for v in r["stuck"].values()}
    )
    figures = [
        map_figure(fig_dir / "six_dof_trim_map.png", results["map"], angles),
        errors_figure(fig_dir / "six_dof_errors.png", results["map"], results["runs"], angles),
    ]
    if any(len(r["stuck"]) == 2 for r in results["map"]):
        figures.append(pairs_figure(fig_dir / "six_dof_trim_pairs.png", results["map"]))
        figures.append(pairs_errors_figure(fig_dir / "six_dof_pairs_errors.png", results["runs"]))
    horizon = 60.0 if quick else GRID_TIME_LIMIT
    return section(results, baseline_errors(logs, horizon)), figures
