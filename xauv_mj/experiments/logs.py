"""The episode log: its columns, the recorder that fills it step by step, and the paper's statistics.

A log has one row per control step. Scalar columns are :data:`BASE_COLUMNS` (plus
:data:`FREE_COLUMNS` on the 6-DOF plant); the measured and commanded fin angles are (N, 4) arrays
``fins`` and ``fins_cmd``; every signal the controller reports (observer estimates, desired values)
follows under its own name. The column names are the log format: readers of saved logs rely on them.
"""

from __future__ import annotations

import io
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from xauv_mj.experiments.files import atomic_write_bytes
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
    t = np.asarray(log["t"])
    sel = t >= t_start - 1e-9  # the window includes the sample at t_start despite rounding of k dt
    n = int(np.count_nonzero(sel))
    out: dict[str, float] = {"t_start": float(t_start), "samples": float(n)}
    series = {"": log["error"], "_x": log["e_x"], "_z": log["e_z"]}
    lateral = log["e_y"] if "e_y" in log else log.get("y")
    if lateral is not None:
        series["_y"] = lateral
    for suffix, signal in series.items():
        e = np.asarray(signal)[sel]
        if n == 0:
            out["AVE" + suffix] = out["MAX" + suffix] = out["STDEV" + suffix] = math.nan
            continue
        out["AVE" + suffix] = float(np.abs(e).mean())
        out["MAX" + suffix] = float(np.abs(e).max())
        out["STDEV" + suffix] = float(e.std())
    return out


class EpisodeLog(Mapping[str, np.ndarray]):
    """Named arrays of one episode (one row per control step) and its metadata."""

    def __init__(self, data: Mapping[str, np.ndarray], meta: Mapping[str, Any] | None = None):
        self.data = dict(data)
        self.meta = dict(meta or {})

    def __getitem__(self, key: str) -> np.ndarray:
        return self.data[key]

    def __iter__(self):
        return iter(self.data)

    def __len__(self) -> int:
        return len(self.data)

    @property
    def n_steps(self) -> int:
        return int(len(self.data["t"]))

    def statistics(self, t_start: float | None = None) -> dict[str, float]:
        """:func:`steady_state_statistics` from ``t_start`` (default: the scenario's window start)."""
        if t_start is None:
            t_start = self.meta.get("steady_state_start", STEADY_STATE_START)
        return steady_state_statistics(self, t_start)

    def save(self, path: str | os.PathLike, compress: bool = True) -> Path:
        """Write the log as .npz (metadata as JSON under 'meta'); the file is complete when it appears.

        ``compress=False`` for a cache that the main process writes while workers run: floats
        barely compress, and the main process's time is the workers' wait (docs/benchmarks.md)."""
        buf = io.BytesIO()
        save = np.savez_compressed if compress else np.savez
        save(buf, meta=np.array(json.dumps(self.meta, default=_json_default)), **self.data)
        return atomic_write_bytes(path, buf.getvalue())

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
    """Per-step storage of a log's rows, grown by half (at least :attr:`CHUNK` rows) when full.

    Memory follows the steps actually recorded, not the horizon: a 1e6 s horizon interrupted after
    a minute holds a few thousand rows. The controller's diagnostics are named floats; the names of
    the first row become columns.
    """

    CHUNK = 4096  # rows (1-2 MB with the diagnostics): 82 s of simulated time at 20 ms per step

    def __init__(self, n_max: int, free: bool):
        self.columns = BASE_COLUMNS + (FREE_COLUMNS if free else ())
        self.free = free
        self._rows = np.full((n_max, len(self.columns) + 8), np.nan)  # then fins (4) and fins_cmd (4)
        self._diag_names: tuple[str, ...] = ()
        self._diag = np.full((n_max, 0), np.nan)
        self.n = 0

    @property
    def n_max(self) -> int:
        return self._rows.shape[0]

    def _grow(self) -> None:
        extra = max(self.CHUNK, self.n_max // 2)  # amortized O(1) per row for hours of simulated time
        self._rows = np.vstack([self._rows, np.full((extra, self._rows.shape[1]), np.nan)])
        self._diag = np.vstack([self._diag, np.full((extra, self._diag.shape[1]), np.nan)])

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
        if self.n >= self.n_max:
            self._grow()
        k = self.n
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
        self.n += 1

    def arrays(self) -> dict[str, np.ndarray]:
        """The recorded rows as named columns (copies)."""
        n, nc = self.n, len(self.columns)
        out = {name: self._rows[:n, i].copy() for i, name in enumerate(self.columns)}
        out["fins"] = self._rows[:n, nc : nc + 4].copy()
        out["fins_cmd"] = self._rows[:n, nc + 4 : nc + 8].copy()
        for i, name in enumerate(self._diag_names):
            out.setdefault(name, self._diag[:n, i].copy())
        return out
