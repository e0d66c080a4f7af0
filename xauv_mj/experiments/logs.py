"""The episode log: its columns, the recorder that fills it step by step, and the paper's statistics.

A log has one row per control step. Scalar columns are :data:`BASE_COLUMNS` (plus
:data:`FREE_COLUMNS` on the 6-DOF plant); the measured and commanded fin angles are (N, 4) arrays
``fins`` and ``fins_cmd``; every signal the controller reports (observer estimates, desired values)
follows under its own name. The column names are the log format: readers of saved logs rely on them.
"""

from __future__ import annotations

import json
import math
import os
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from xauv_mj.experiments.files import atomic_path
from xauv_mj.experiments.spill import SpilledColumns
from xauv_mj.tasks.scenarios import STEADY_STATE_START

BASE_COLUMNS = (
    "t",
    "x",
    "z",
    "theta",
    "u",
    "w",
    "q",
    "x_d",
    "z_d",
    "e_x",
    "e_z",
    "error",
    "reward",
    "thrust",
    "d_u",
    "d_w",
    "d_q",
)
FREE_COLUMNS = ("y", "v", "p", "r", "roll", "yaw")
FIN_COLUMNS = ("fins", "fins_cmd")  # (N, 4) each: measured and commanded angles of fins 1..4, rad


def episode_rows(time_limit: float, control_timestep: float) -> int:
    """Rows of the log of a complete episode: the start and every control step to ``time_limit`` (s)."""
    return int(math.ceil(time_limit / control_timestep - 1e-6)) + 1


def steady_state_statistics(
    log: Mapping[str, np.ndarray], t_start: float = STEADY_STATE_START
) -> dict[str, float]:
    """The paper's AVE, MAX and STDEV of the tracking error over t >= t_start (Figs. 6 and 12).

    ``AVE``, ``MAX``, ``STDEV`` are the mean, maximum and standard deviation of the position error
    ``error`` (m: the 3-D distance on the 6-DOF plant, xauv_mj/tasks/base.py ``position_error``).
    ``AVE_x``/``MAX_x`` (and ``_y``, ``_z``) are mean and maximum of ``|x - x_d|`` (the lateral
    deviation, ``|z - z_d|``), ``STDEV_x`` (``_y``, ``_z``) the standard deviation of the signed
    error; ``_y`` only where the log has the lateral deviation (``e_y``, or the 6-DOF log's ``y``).
    With no samples in the window every value is NaN and ``samples`` is 0.
    """
    series = {"": "error", "_x": "e_x", "_z": "e_z"}
    lateral = "e_y" if "e_y" in log else "y" if "y" in log else None
    if lateral is not None:
        series["_y"] = lateral
    names = ["t", *series.values()]
    # Two passes over the rows, a chunk at a time (one chunk for a log in memory: numpy's mean and
    # std exactly): the counts, sums and maxima, then the squared deviations from the means.
    n, total, signed, top, final = (
        0,
        dict.fromkeys(series, 0.0),
        dict.fromkeys(series, 0.0),
        dict.fromkeys(series, -math.inf),
        math.nan,
    )
    for chunk in _chunks(log, names):
        sel = (
            chunk["t"] >= t_start - 1e-9
        )  # the window includes the sample at t_start despite rounding of k dt
        n += int(np.count_nonzero(sel))
        final = float(chunk["error"][-1]) if len(chunk["error"]) else final
        for suffix, name in series.items():
            e = chunk[name][sel]
            total[suffix] += np.abs(e).sum()
            signed[suffix] += e.sum()
            top[suffix] = max(top[suffix], float(np.abs(e).max())) if e.size else top[suffix]
    out: dict[str, float] = {"t_start": float(t_start), "samples": float(n), "final_error": final}
    if n == 0:
        return {**out, **{f"{s}{k}": math.nan for k in series for s in ("AVE", "MAX", "STDEV")}}
    squares = dict.fromkeys(series, 0.0)
    for chunk in _chunks(log, names):
        sel = chunk["t"] >= t_start - 1e-9
        for suffix, name in series.items():
            squares[suffix] += np.square(chunk[name][sel] - signed[suffix] / n).sum()
    for suffix in series:
        out["AVE" + suffix] = float(total[suffix] / n)
        out["MAX" + suffix] = top[suffix]
        out["STDEV" + suffix] = float(np.sqrt(squares[suffix] / n))
    return out


def _chunks(log: Mapping[str, np.ndarray], names: Sequence[str]):
    """The columns ``names`` of ``log`` a chunk of rows at a time: one chunk for a log in memory,
    the files' chunks for a long log kept on disk (xauv_mj/experiments/spill.py)."""
    data = log.data if isinstance(log, EpisodeLog) else log
    if isinstance(data, SpilledColumns):
        yield from data.chunks(names)
    else:
        yield {name: np.asarray(log[name]) for name in names}


class EpisodeLog(Mapping[str, np.ndarray]):
    """Named arrays of one episode (one row per control step) and its metadata."""

    def __init__(self, data: Mapping[str, np.ndarray], meta: Mapping[str, Any] | None = None):
        # a long log's columns stay on disk (SpilledColumns), read back on request
        self.data = data if isinstance(data, SpilledColumns) else dict(data)
        self.meta = dict(meta or {})

    def __getitem__(self, key: str) -> np.ndarray:
        return self.data[key]

    def __iter__(self):
        return iter(self.data)

    def __len__(self) -> int:
        return len(self.data)

    @property
    def n_steps(self) -> int:
        return self.data.n if isinstance(self.data, SpilledColumns) else int(len(self.data["t"]))

    def statistics(self, t_start: float | None = None) -> dict[str, float]:
        """:func:`steady_state_statistics` from ``t_start`` (default: the scenario's window start)."""
        if t_start is None:
            t_start = self.meta.get("steady_state_start", STEADY_STATE_START)
        return steady_state_statistics(self, t_start)

    def save(self, path: str | os.PathLike, compress: bool = True) -> Path:
        """Write the log as .npz (metadata as JSON under 'meta'); the file is complete when it appears.

        ``compress=False`` for a cache that the main process writes while workers run: floats
        barely compress, and the main process's time is the workers' wait (docs/benchmarks.md)."""
        meta = np.array(json.dumps(self.meta, default=_json_default))
        with atomic_path(path) as tmp:
            if isinstance(self.data, SpilledColumns):  # streamed from the files: memory stays bounded
                mode = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
                with zipfile.ZipFile(tmp, "w", compression=mode, allowZip64=True) as archive:
                    with archive.open("meta.npy", "w") as member:
                        np.lib.format.write_array(member, meta)
                    self.data.write_npz(archive)
            else:
                (np.savez_compressed if compress else np.savez)(tmp, meta=meta, **self.data)
        return Path(path)

    @classmethod
    def load(cls, path: str | os.PathLike) -> EpisodeLog:
        """The log saved at ``path`` (by :meth:`save`)."""
        with np.load(path, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files if k != "meta"}
            meta = json.loads(str(f["meta"])) if "meta" in f.files else {}
        return cls(data, meta)


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


class EpisodeRecorder:
    """Per-step storage of a log's rows: in memory, grown by half (at least :attr:`CHUNK` rows)
    when full, up to :attr:`SPILL_ROWS` rows; beyond, the rows go to files on disk a block at a
    time (:class:`~xauv_mj.experiments.spill.SpilledColumns`).

    Memory follows the steps actually recorded, not the horizon, and stays bounded whatever the
    duration: a 1e6 s horizon interrupted after a minute holds a few thousand rows, and hours of
    simulated time hold :attr:`SPILL_ROWS` in memory. The controller's diagnostics are named
    floats; the names of the first row become columns.
    """

    CHUNK = 4096  # rows (1-2 MB with the diagnostics): 82 s of simulated time at 20 ms per step
    SPILL_ROWS = 1 << 15  # rows (10-20 MB): beyond 655 s of simulated time they go to disk

    def __init__(self, n_max: int, free: bool):
        self.columns = BASE_COLUMNS + (FREE_COLUMNS if free else ())
        self.free = free
        self._rows = np.full((n_max, len(self.columns) + 8), np.nan)  # then fins (4) and fins_cmd (4)
        self._diag_names: tuple[str, ...] = ()
        self._diag = np.full((n_max, 0), np.nan)
        self._held = 0  # rows in memory
        self._spilled: SpilledColumns | None = None

    @property
    def n(self) -> int:
        """Rows recorded."""
        return self._held + (self._spilled.n if self._spilled is not None else 0)

    @property
    def n_max(self) -> int:
        return self._rows.shape[0]

    def _grow(self) -> None:
        if self.n_max >= self.SPILL_ROWS:
            self._spill()
            return
        extra = max(self.CHUNK, self.n_max // 2)  # amortized O(1) per row for hours of simulated time
        self._rows = np.vstack([self._rows, np.full((extra, self._rows.shape[1]), np.nan)])
        self._diag = np.vstack([self._diag, np.full((extra, self._diag.shape[1]), np.nan)])

    def _spill(self) -> None:
        """Move the rows in memory to the files on disk."""
        if self._spilled is None:
            shapes = dict.fromkeys(self.columns, ()) | {"fins": (4,), "fins_cmd": (4,)}
            self._spilled = SpilledColumns(shapes | dict.fromkeys(self._diag_names, ()))
        if self._held:
            self._spilled.append(self._held_columns())
        self._held = 0

    def record(
        self,
        row: Sequence[float],
        fins: Sequence[float],
        fins_cmd: Sequence[float],
        diag: Mapping[str, float] | None,
    ) -> None:
        """Store one row: the scalar columns, the fin angles and the controller's diagnostics."""
        nc = len(self.columns)
        if len(row) != nc:
            raise ValueError(f"a log row has {len(row)} values, expected {nc} ({self.columns}): {row!r}")
        if self._held >= self.n_max:
            self._grow()
        k = self._held
        self._rows[k, :nc] = row
        self._rows[k, nc : nc + 4] = fins
        self._rows[k, nc + 4 :] = fins_cmd
        if diag:
            if not self._diag_names:
                self._diag_names = tuple(diag)
                self._diag = np.full((self.n_max, len(diag)), np.nan)
            if tuple(diag) != self._diag_names:
                raise ValueError(
                    f"the diagnostics changed names: {list(diag)}, expected {list(self._diag_names)}"
                )
            self._diag[k] = list(diag.values())
        self._held += 1

    def _held_columns(self) -> dict[str, np.ndarray]:
        """The rows in memory as named columns (views)."""
        n, nc = self._held, len(self.columns)
        out = {name: self._rows[:n, i] for i, name in enumerate(self.columns)}
        out["fins"] = self._rows[:n, nc : nc + 4]
        out["fins_cmd"] = self._rows[:n, nc + 4 : nc + 8]
        for i, name in enumerate(self._diag_names):
            out.setdefault(name, self._diag[:n, i])
        return out

    def arrays(self) -> Mapping[str, np.ndarray]:
        """The recorded rows as named columns: copies, or the files on disk of a long log."""
        if self._spilled is not None:
            self._spill()
            return self._spilled
        return {name: values.copy() for name, values in self._held_columns().items()}
