"""Episodes of a (task, controller, plant) triple with a log of every signal, and the paper's statistics.

The log has one row per control step, at the times the controller sees: the observation, the true
state the controller may not read (u, w and, on the 6-DOF plant, v, p, r, y, roll, yaw), the
applied disturbance, the reference, the tracking errors, the reward, the command and every signal the
controller reports (observer estimates, desired velocities). Results are written as they finish:
each episode's ``.npz`` is complete when it appears (temp file and rename), a run interrupted
mid-episode leaves a ``.partial.npz`` holding what it had, and batch summaries are rewritten after
every episode.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import json
import math
import os
import struct
import tempfile
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from xauv_mj.errors import DivergenceError

CONTROLLERS = ("proposed", "pid", "smc")
PLANTS = ("mujoco", "mujoco-6dof", "paper")
STEADY_STATE_START = 50.0  # (Seconds) the window of Figs. 6 and 12 starts here

# Scalar columns of every log; vectors (fins, fins_cmd) are stored as (N, 4) arrays.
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
_VECTOR_COLUMNS = ("fins", "fins_cmd")


# ----------------------------------------------------------------------------------------------
# Files.


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temp file in the same folder and a rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644)  # mkstemp makes it private; results are for everyone to read
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path


def ensure_writable_dir(path: str | os.PathLike) -> Path:
    """Create folder ``path`` if needed; ValueError naming it if it cannot hold new files."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ValueError(f"output folder {str(path)!r} cannot be created: {e.strerror or e}") from None
    if not path.is_dir() or not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"output folder {str(path)!r} is not a writable folder")
    return path


# ----------------------------------------------------------------------------------------------
# Logs and statistics.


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
        """Steady-state AVE, MAX and STDEV of the tracking error (Figs. 6, 12); see :func:`steady_state_statistics`."""
        if t_start is None:
            t_start = self.meta.get("steady_state_start", STEADY_STATE_START)
        return steady_state_statistics(self, t_start)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the log as .npz (metadata as JSON under 'meta'); the file is complete when it appears."""
        buf = io.BytesIO()
        np.savez_compressed(buf, meta=np.array(json.dumps(self.meta, default=_json_default)), **self.data)
        return atomic_write_bytes(path, buf.getvalue())

    @classmethod
    def load(cls, path: str | os.PathLike) -> EpisodeLog:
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


def steady_state_statistics(
    log: Mapping[str, np.ndarray], t_start: float = STEADY_STATE_START
) -> dict[str, float]:
    """The paper's AVE, MAX and STDEV of the tracking error over t >= t_start (Figs. 6 and 12).

    ``AVE``, ``MAX``, ``STDEV`` are the mean, maximum and standard deviation of the position error
    ``sqrt(e_x^2 + e_z^2)`` (m). ``AVE_x``/``MAX_x`` (and ``_z``) are mean and maximum of
    ``|x - x_d|`` (``|z - z_d|``), ``STDEV_x``/``STDEV_z`` the standard deviation of the signed
    error. With no samples in the window every value is NaN and ``samples`` is 0.
    """
    t = np.asarray(log["t"])
    sel = t >= t_start - 1e-9
    n = int(np.count_nonzero(sel))
    out: dict[str, float] = {"t_start": float(t_start), "samples": float(n)}
    series = {
        "": np.asarray(log["error"])[sel],
        "_x": np.asarray(log["e_x"])[sel],
        "_z": np.asarray(log["e_z"])[sel],
    }
    for suffix, e in series.items():
        if n == 0:
            out["AVE" + suffix] = out["MAX" + suffix] = out["STDEV" + suffix] = math.nan
            continue
        a = np.abs(e)
        out["AVE" + suffix] = float(a.mean())
        out["MAX" + suffix] = float(a.max())
        out["STDEV" + suffix] = float(e.std())
    return out


# ----------------------------------------------------------------------------------------------
# The episode loop.


class EpisodeRecorder:
    """Preallocated per-step storage; each row is written with one struct call."""

    def __init__(self, n_max: int, free: bool):
        self.columns = list(BASE_COLUMNS) + (list(FREE_COLUMNS) if free else [])
        self.free = free
        self.n_max = n_max
        self._width = len(self.columns) + 8  # scalar columns, then fins (4) and fins_cmd (4)
        self._rows = np.full((n_max, self._width), np.nan)
        self._diag_names: list[str] | None = None
        self._diag = None
        self._diag_scalar = False  # all diagnostics plain floats: a row is list(diag.values())
        # struct.pack_into writes a row of doubles in ~0.2 us; ndarray row assignment costs ~1 us.
        self._row_struct = struct.Struct(f"{self._width}d")
        self._diag_struct = None
        self._views()
        self.n = 0

    def _views(self) -> None:
        self._rows_mv = memoryview(self._rows).cast("B")
        self._diag_mv = None if self._diag is None else memoryview(self._diag).cast("B")

    def _grow(self) -> None:
        extra = max(16, self.n_max // 2)
        self._rows = np.vstack([self._rows, np.full((extra, self._rows.shape[1]), np.nan)])
        if self._diag is not None:
            self._diag = np.vstack([self._diag, np.full((extra, self._diag.shape[1]), np.nan)])
        self.n_max += extra
        self._views()

    def _diag_row(self, diag: Mapping[str, Any]) -> list[float]:
        if self._diag_scalar:
            return list(diag.values())
        if self._diag_names is None:
            names = []
            for k in diag:
                size = np.size(diag[k])
                names.extend([k] if size == 1 else [f"{k}_{i}" for i in range(size)])
            self._diag_names = names
            self._diag = np.full((self.n_max, len(names)), np.nan)
            self._diag_struct = struct.Struct(f"{len(names)}d")
            self._diag_mv = memoryview(self._diag).cast("B")
            self._diag_scalar = all(isinstance(v, float) for v in diag.values())
        row: list[float] = []
        for v in diag.values():
            if isinstance(v, (float, int)):
                row.append(float(v))
            else:
                row.extend(np.ravel(np.asarray(v, dtype=float)).tolist())
        return row

    @property
    def takes_diagnostic_values(self) -> bool:
        """Whether :meth:`record` may be given the diagnostics' values alone, in the order of the first
        mapping it recorded (all plain floats)."""
        return self._diag_scalar

    def record(
        self,
        row: Sequence[float],
        fins: Sequence[float],
        fins_cmd: Sequence[float],
        diag: Mapping | Sequence | None,
    ) -> None:
        """Store one row; ``diag`` is a mapping of diagnostics, or their values once
        :attr:`takes_diagnostic_values` (a list in the first mapping's key order)."""
        if self.n >= self.n_max:
            self._grow()
        k = self.n
        values = [*row, *fins, *fins_cmd]
        if len(values) != self._width:
            raise ValueError(f"a log row has {len(values)} values, expected {self._width}: {values!r}")
        self._row_struct.pack_into(self._rows_mv, k * self._row_struct.size, *values)
        if diag:
            vals = diag if isinstance(diag, list) and self._diag_scalar else self._diag_row(diag)
            if len(vals) == self._diag.shape[1]:
                self._diag_struct.pack_into(self._diag_mv, k * self._diag_struct.size, *vals)
        self.n += 1

    def arrays(self) -> dict[str, np.ndarray]:
        n = self.n
        nc = len(self.columns)
        out = {name: self._rows[:n, i].copy() for i, name in enumerate(self.columns)}
        out["fins"] = self._rows[:n, nc : nc + 4].copy()
        out["fins_cmd"] = self._rows[:n, nc + 4 : nc + 8].copy()
        if self._diag_names:
            for i, name in enumerate(self._diag_names):
                if name not in out:
                    out[name] = self._diag[:n, i].copy()
        return out


StepHook = Callable[[Any, int, Sequence[float]], None]


def run_episode(
    env,
    policy: Callable[[Any], np.ndarray],
    *,
    recorder: EpisodeRecorder | None = None,
    on_step: StepHook | None = None,
    progress: Any = None,
    progress_every: int = 50,
) -> EpisodeLog:
    """Run one episode of ``env`` under ``policy`` and log every signal.

    Parameters
    ----------
    env : a ``control.Environment`` of :mod:`xauv_mj.tasks` (its physics gives the true state).
    policy : TimeStep -> action; if it has ``diagnostics()`` those signals are logged as well.
    recorder : storage to fill (pass one to keep the rows when the episode is interrupted).
    on_step : called as ``on_step(env, k, row)`` after each logged row (video capture).
    progress : a tqdm-like object; ``update(n)`` is called every ``progress_every`` steps.
    """
    physics, task = env.physics, env.task
    free = bool(getattr(task, "free", False))
    dt = env.control_timestep()
    limit = task.scenario.time_limit
    n_max = int(math.ceil(limit / dt - 1e-6)) + 2
    rec = recorder if recorder is not None else EpisodeRecorder(n_max, free)
    diagnostics = getattr(policy, "diagnostics", None)
    # The values alone once the recorder has the names (skips building a dict every step).
    diagnostic_values = getattr(policy, "diagnostic_values", None) if diagnostics is not None else None
    has_disturbance = hasattr(physics, "disturbance_now")

    ts = env.reset()
    k = 0
    pending = 0
    nan4 = [math.nan] * 4
    while True:
        action = policy(ts)
        obs = ts.observation
        t = float(obs["time"])
        x, z = obs["position"].tolist()
        x_d, z_d = obs["reference"].tolist()
        e_x, e_z = x - x_d, z - z_d
        bv = physics.body_velocity().tolist()
        d = physics.disturbance_now() if has_disturbance else (0.0, 0.0, 0.0)
        a = np.asarray(action, dtype=float)
        if a.shape == (5,):
            thrust, *fins_cmd = a.tolist()
        else:
            thrust, fins_cmd = math.nan, nan4
        # The first TimeStep carries no reward; log the task's reward of that state instead.
        reward = task.get_reward(physics) if ts.reward is None else float(ts.reward)
        row = [
            t,
            x,
            z,
            float(obs["pitch"]),
            bv[0],
            bv[2],
            float(obs["pitch_rate"]),
            x_d,
            z_d,
            e_x,
            e_z,
            math.sqrt(e_x * e_x + e_z * e_z),
            reward,
            thrust,
            float(d[0]),
            float(d[1]),
            float(d[2]),
        ]
        if free:
            _, y, _ = physics.inertial_position()
            roll, _, yaw = physics.attitude()
            row += [float(y), bv[1], bv[3], bv[5], float(roll), float(yaw)]
        if diagnostics is None:
            diag = None
        elif diagnostic_values is not None and rec.takes_diagnostic_values:
            diag = diagnostic_values()
        else:
            diag = diagnostics()
        rec.record(row, obs["fin_angles"].tolist(), fins_cmd, diag)
        if on_step is not None:
            on_step(env, k, row)
        if ts.last():
            break
        ts = env.step(action)
        k += 1
        pending += 1
        if progress is not None and pending >= progress_every:
            progress.update(pending)
            pending = 0
    if progress is not None and pending:
        progress.update(pending)
    return EpisodeLog(rec.arrays())


# ----------------------------------------------------------------------------------------------
# (task, controller, plant) triples.


@dataclasses.dataclass
class EpisodeResult:
    """One finished run: its log, statistics, files written and timings."""

    log: EpisodeLog
    statistics: dict[str, float]
    wall_time: float  # s, the episode loop only
    real_time_factor: float  # simulated seconds per wall-clock second
    files: dict[str, str]

    @property
    def meta(self) -> dict:
        return self.log.meta


def run_name(task: str, controller: str, plant: str, task_kwargs: Mapping | None = None) -> str:
    """A file stem for one run, e.g. 'nominal_proposed_mujoco' or 'stuck_sweep_angle_deg-20_fin1_proposed_paper'."""
    extra = "".join(
        f"_{k}{v:+g}" if isinstance(v, float) else f"_{k}{v}"
        for k, v in sorted((task_kwargs or {}).items())
        if k not in ("time_limit", "random")
    )
    return f"{task}{extra}_{controller}_{plant}"


def make_environment(
    task: str,
    plant: str = "mujoco",
    *,
    seed: int | None = 0,
    time_limit: float | None = None,
    task_kwargs: Mapping | None = None,
    environment_kwargs: Mapping | None = None,
):
    """The environment of ``task`` on ``plant``; ValueError naming an unknown task or plant."""
    from xauv_mj import tasks

    tasks.check_plant(plant)
    kwargs = dict(task_kwargs or {})
    kwargs.setdefault("random", seed)
    if time_limit is not None:
        if not (time_limit > 0 and math.isfinite(time_limit)):
            raise ValueError(f"time limit must be positive and finite, got {time_limit!r}")
        kwargs["time_limit"] = float(time_limit)
    if task not in tasks.TASK_NAMES:
        raise ValueError(f"unknown task {task!r}; expected one of {list(tasks.TASK_NAMES)}")
    return tasks.load(plant, task, task_kwargs=kwargs, environment_kwargs=dict(environment_kwargs or {}))


def run(
    task: str,
    controller: str = "proposed",
    plant: str = "mujoco",
    *,
    seed: int | None = 0,
    time_limit: float | None = None,
    task_kwargs: Mapping | None = None,
    out_dir: str | os.PathLike | None = None,
    video: Any = None,
    progress: bool | Any = False,
    policy_kwargs: Mapping | None = None,
    name: str | None = None,
) -> EpisodeResult:
    """Run ``task`` with ``controller`` on ``plant`` and return its log and statistics.

    Parameters
    ----------
    task : a task name of :mod:`xauv_mj.tasks` ('nominal', 'case1', ..., 'stuck_sweep').
    controller : 'proposed', 'pid' or 'smc'.
    plant : 'mujoco' (planar), 'mujoco-6dof' or 'paper'.
    seed : the task's random seed.
    time_limit : s; default the scenario's horizon (150 s for the paper's scenarios).
    task_kwargs : more task keywords (``{'angle_deg': -20.0}`` for the sweep).
    out_dir : if given, the log is saved there as ``<name>.npz`` (and the video as ``<name>.mp4``).
    video : ``None``, ``True`` or :class:`xauv_mj.experiments.render.VideoOptions`; needs ``out_dir``.
    progress : True for a tqdm bar on stderr, or a tqdm-like object to update.
    """
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; expected one of {list(CONTROLLERS)}")
    if plant not in PLANTS:
        raise ValueError(f"unknown plant {plant!r}; expected one of {list(PLANTS)}")
    out = ensure_writable_dir(out_dir) if out_dir is not None else None
    if video and out is None:
        raise ValueError("a video needs an output folder (out_dir)")
    env = make_environment(task, plant, seed=seed, time_limit=time_limit, task_kwargs=task_kwargs)
    from xauv_mj.control.policy import ControllerPolicy

    policy = ControllerPolicy.for_environment(env, controller, **dict(policy_kwargs or {}))
    stem = name or run_name(task, controller, plant, task_kwargs)
    scenario = env.task.scenario
    meta = {
        "task": task,
        "controller": controller,
        "plant": plant,
        "seed": seed,
        "scenario": scenario.name,
        "description": scenario.description,
        "disturbance_case": scenario.disturbance_case,
        "stuck_fins": [[f, a] for f, a in scenario.stuck_fins],
        "xi": scenario.xi,
        "time_limit": scenario.time_limit,
        "steady_state_start": scenario.steady_state_start,
        "control_timestep": env.control_timestep(),
        "physics_timestep": env.physics.timestep(),
        "task_kwargs": dict((task_kwargs or {}).items()),
    }

    recorder_video = None
    hook = None
    if video:
        from xauv_mj.experiments import render

        options = video if isinstance(video, render.VideoOptions) else render.VideoOptions()
        recorder_video = render.EpisodeVideo(
            env, options, controller=controller, scenario=scenario.name, plant=plant
        )
        try:
            recorder_video.open(out / f"{stem}.mp4")
        except BaseException:
            recorder_video.close()
            raise
        hook = recorder_video.on_step

    dt = env.control_timestep()
    rec = EpisodeRecorder(int(math.ceil(scenario.time_limit / dt - 1e-6)) + 2, bool(env.task.free))
    bar = None
    own_bar = False
    if progress is True:
        from tqdm import tqdm

        bar = tqdm(
            total=int(round(scenario.time_limit / dt)),
            desc=stem,
            unit="step",
            leave=False,
            dynamic_ncols=True,
        )
        own_bar = True
    elif progress:
        bar = progress
    files: dict[str, str] = {}
    t0 = time.perf_counter()
    try:
        log = run_episode(env, policy, recorder=rec, on_step=hook, progress=bar)
    except BaseException as exc:
        if out is not None and rec.n > 0:
            meta.update(complete=False, error=f"{type(exc).__name__}: {exc}")
            EpisodeLog(rec.arrays(), meta).save(out / f"{stem}.partial.npz")
        if recorder_video is not None:
            recorder_video.close()
        raise
    finally:
        if own_bar:
            bar.close()
    wall = time.perf_counter() - t0
    sim_time = float(log["t"][-1] - log["t"][0]) if log.n_steps > 1 else 0.0
    meta.update(complete=True, wall_time=wall, real_time_factor=sim_time / wall if wall > 0 else math.inf)
    log.meta = meta
    stats = log.statistics()
    meta["statistics"] = stats
    if out is not None:
        partial = out / f"{stem}.partial.npz"
        files["log"] = str(log.save(out / f"{stem}.npz"))
        if partial.exists():
            partial.unlink()
    if recorder_video is not None:
        try:
            files["video"] = str(recorder_video.write())
        finally:
            recorder_video.close()
    return EpisodeResult(log, stats, wall, meta["real_time_factor"], files)


@dataclasses.dataclass(frozen=True)
class Job:
    """One entry of a batch: task, controller, plant and task keywords."""

    task: str
    controller: str = "proposed"
    plant: str = "mujoco"
    task_kwargs: tuple[tuple[str, Any], ...] = ()
    seed: int | None = 0
    time_limit: float | None = None

    @property
    def name(self) -> str:
        return run_name(self.task, self.controller, self.plant, dict(self.task_kwargs))


SUMMARY_FIELDS = (
    "name",
    "task",
    "controller",
    "plant",
    "task_kwargs",
    "seed",
    "AVE",
    "MAX",
    "STDEV",
    "AVE_x",
    "AVE_z",
    "samples",
    "wall_time",
    "real_time_factor",
    "log",
)


def run_batch(
    jobs: Iterable[Job],
    out_dir: str | os.PathLike,
    *,
    progress: bool = False,
    skip_done: bool = True,
    on_result: Callable[[Job, EpisodeResult], None] | None = None,
) -> list[dict[str, Any]]:
    """Run ``jobs`` one after another, saving each log and rewriting ``summary.csv`` after each.

    With ``skip_done`` a job whose ``.npz`` already exists is read back instead of rerun, so an
    interrupted batch resumes where it stopped.
    """
    out = ensure_writable_dir(out_dir)
    rows: list[dict[str, Any]] = []
    for job in jobs:
        path = out / f"{job.name}.npz"
        if skip_done and path.exists():
            log = EpisodeLog.load(path)
            stats = log.statistics()
            row = _summary_row(
                job,
                stats,
                log.meta.get("wall_time", math.nan),
                log.meta.get("real_time_factor", math.nan),
                str(path),
            )
        else:
            res = run(
                job.task,
                job.controller,
                job.plant,
                seed=job.seed,
                time_limit=job.time_limit,
                task_kwargs=dict(job.task_kwargs),
                out_dir=out,
                progress=progress,
                name=job.name,
            )
            if on_result is not None:
                on_result(job, res)
            row = _summary_row(job, res.statistics, res.wall_time, res.real_time_factor, res.files["log"])
        rows.append(row)
        write_summary(out / "summary.csv", rows)
    return rows


def _summary_row(
    job: Job, stats: Mapping[str, float], wall: float, rtf: float, log_path: str
) -> dict[str, Any]:
    return {
        "name": job.name,
        "task": job.task,
        "controller": job.controller,
        "plant": job.plant,
        "task_kwargs": json.dumps(dict(job.task_kwargs)),
        "seed": job.seed,
        **{k: stats.get(k, math.nan) for k in ("AVE", "MAX", "STDEV", "AVE_x", "AVE_z", "samples")},
        "wall_time": wall,
        "real_time_factor": rtf,
        "log": log_path,
    }


def write_summary(path: str | os.PathLike, rows: Sequence[Mapping[str, Any]]) -> Path:
    """Write ``rows`` as CSV, atomically."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=SUMMARY_FIELDS, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    return atomic_write_bytes(path, buf.getvalue().encode())


def sweep_jobs(
    controller: str = "proposed",
    plant: str = "mujoco",
    angles_deg: Sequence[float] | None = None,
    fin: int = 1,
    time_limit: float | None = None,
    seed: int | None = 0,
) -> list[Job]:
    """The stuck-angle sweep of Fig. 18 as batch jobs."""
    from xauv_mj.tasks import SWEEP_ANGLES_DEG

    angles = SWEEP_ANGLES_DEG if angles_deg is None else angles_deg
    return [
        Job("stuck_sweep", controller, plant, (("angle_deg", float(a)), ("fin", int(fin))), seed, time_limit)
        for a in angles
    ]


__all__ = [
    "CONTROLLERS",
    "PLANTS",
    "STEADY_STATE_START",
    "DivergenceError",
    "EpisodeLog",
    "EpisodeRecorder",
    "EpisodeResult",
    "Job",
    "atomic_write_bytes",
    "ensure_writable_dir",
    "make_environment",
    "run",
    "run_batch",
    "run_episode",
    "run_name",
    "steady_state_statistics",
    "sweep_jobs",
    "write_summary",
]
