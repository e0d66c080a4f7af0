"""Episodes of a (task, controller, plant) triple with a log of every signal; batches of them.

The log (:mod:`xauv_mj.experiments.logs`) has one row per control step, at the times the controller
sees: the observation, the true state the controller may not read (u, w and, on the 6-DOF plant, v,
p, r, y, roll, yaw), the applied disturbance, the reference, the tracking errors, the reward, the
command and every signal the controller reports (observer estimates, desired velocities). Results
are written as they finish: each episode's ``.npz`` is complete when it appears, a run interrupted
mid-episode leaves a ``.partial.npz`` holding what it had, and batch summaries are rewritten after
every episode.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import inspect
import io
import json
import math
import numbers
import os
import re
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from dm_control.rl import control

from xauv_mj import tasks
from xauv_mj.control.paper.controllers import CONTROLLERS, ControlOptions
from xauv_mj.control.policy import ControllerPolicy
from xauv_mj.errors import check_fin_number
from xauv_mj.experiments import render
from xauv_mj.experiments.files import atomic_write_text, ensure_writable_dir
from xauv_mj.experiments.logs import EpisodeLog, EpisodeRecorder
from xauv_mj.tasks.scenarios import check_time_limit
from xauv_mj.vehicle.params import VehicleParams

StepHook = Callable[[Any, int, Sequence[float]], None]


def _log_row(env, timestep, action: np.ndarray) -> tuple[list[float], list[float]]:
    """The scalar columns of one log row (BASE_COLUMNS, then FREE_COLUMNS) and the fin command."""
    physics, task = env.physics, env.task
    obs = timestep.observation
    # The true state, from the physics (the observation is what the sensors measured).
    x, _, z = physics.inertial_position().tolist()
    x_d, z_d = obs["reference"].tolist()
    e_x, e_z = x - x_d, z - z_d
    u, v, w, p, q, r = physics.body_velocity().tolist()
    d_u, d_w, d_q = (float(d) for d in physics.disturbance_now())
    action = np.asarray(action, dtype=float)
    thrust, *fins_cmd = action.tolist() if action.shape == (5,) else [math.nan] * 5
    # The first TimeStep carries no reward; log the task's reward of that state instead.
    reward = task.get_reward(physics) if timestep.reward is None else float(timestep.reward)
    error = math.sqrt(e_x * e_x + e_z * e_z)
    pitch = physics.attitude()[1] if task.free else physics.pitch()
    row = [float(obs["time"]), x, z, float(pitch), u, w, float(physics.pitch_rate())]
    row += [x_d, z_d, e_x, e_z, error, reward, thrust, d_u, d_w, d_q]
    if task.free:
        _, y, _ = physics.inertial_position()
        roll, _, yaw = physics.attitude()
        row += [float(y), v, p, r, float(roll), float(yaw)]
    return row, fins_cmd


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
    if recorder is None:
        recorder = new_recorder(env)
    diagnostics = getattr(policy, "diagnostics", None)
    timestep = env.reset()
    k = 0
    while True:
        action = policy(timestep)
        row, fins_cmd = _log_row(env, timestep, action)
        diag = diagnostics() if diagnostics is not None else None
        recorder.record(row, np.asarray(env.physics.fin_angles(), dtype=float), fins_cmd, diag)
        if on_step is not None:
            on_step(env, k, row)
        if timestep.last():
            break
        timestep = env.step(action)
        k += 1
        if progress is not None and k % progress_every == 0:
            progress.update(progress_every)
    if progress is not None and k % progress_every:
        progress.update(k % progress_every)
    return EpisodeLog(recorder.arrays())


def run_tracking(env, policy: Callable[[Any], np.ndarray]) -> dict[str, np.ndarray]:
    """Run one episode of ``env`` under ``policy`` keeping only the true tracking errors.

    Returns arrays ``t`` (s) and ``e_x``, ``e_y``, ``e_z`` (m, :meth:`task.tracking_error`: e_y is
    the lateral deviation, 0 on the vertical-plane plants), one row per control step at the times
    :func:`run_episode` logs. The lighter loop for results that need no other signal: a full log
    row costs about 10 % of a 6-DOF closed-loop step (README.md, "Reproduction time").
    """
    task, physics = env.task, env.physics
    rows = []
    timestep = env.reset()
    while True:
        action = policy(timestep)
        # The true position, not the observation: with sensors other than ideal that is an estimate.
        rows.append((physics.time(), *task.tracking_error(physics)))
        if timestep.last():
            break
        timestep = env.step(action)
    return {k: np.array(column) for k, column in zip(("t", "e_x", "e_y", "e_z"), zip(*rows))}


def planned_steps(env) -> int:
    """Control steps of one episode of ``env`` (its time limit over its control timestep)."""
    return episode_rows(env.task.scenario.time_limit, env.control_timestep())


def episode_rows(time_limit: float, control_timestep: float) -> int:
    """Rows of the log of a complete episode: the start and every control step to ``time_limit`` (s)."""
    return int(math.ceil(time_limit / control_timestep - 1e-6)) + 1


def new_recorder(env) -> EpisodeRecorder:
    """An empty recorder for one episode of ``env``; it grows with the steps run, not the horizon."""
    return EpisodeRecorder(min(planned_steps(env) + 1, EpisodeRecorder.CHUNK), env.task.free)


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


def run_name(
    task: str,
    controller: str,
    plant: str,
    task_kwargs: Mapping | None = None,
    seed: int | None = 0,
    time_limit: float | None = None,
) -> str:
    """A file stem that identifies one run: task, every task option, seed, a set duration, controller, plant.

    E.g. 'nominal_seed0_proposed_mujoco', 'random_start_seed2_T2s_proposed_paper' or
    'stuck_sweep_angle_deg-20_fin1_seed0_proposed_paper'. ``random`` and ``time_limit`` in
    ``task_kwargs`` are the seed and the duration.
    """
    options = dict(task_kwargs or {})
    seed = options.pop("random", seed)
    duration = options.pop("time_limit", None) if time_limit is None else time_limit
    extra = "".join(f"_{k}{_name_value(v)}" for k, v in sorted(options.items()))
    extra += f"_seed{_name_value(seed)}"
    if duration is not None:
        extra += f"_T{float(duration):g}s"
    return f"{task}{extra}_{controller}_{plant}"


def _name_value(v) -> str:
    """``v`` as a file-name-safe word: numbers and words as they read, anything else by a short hash."""
    if isinstance(v, float):
        return f"{v:+g}"
    if v is None or isinstance(v, (bool, int, str)):
        text = str(v)
        if re.fullmatch(r"[A-Za-z0-9.+-]+", text):
            return text
    return "-" + hashlib.sha256(repr(v).encode()).hexdigest()[:8]


def make_environment(
    task: str,
    plant: str = "mujoco",
    *,
    seed: int | None = 0,
    time_limit: float | None = None,
    params: VehicleParams | None = None,
    task_kwargs: Mapping | None = None,
    environment_kwargs: Mapping | None = None,
):
    """The environment of ``task`` on ``plant``; ValueError naming an unknown task or plant.

    ``params`` is the vehicle the plant simulates (default ``VehicleParams()``).
    """
    tasks.check_plant(plant)
    if task not in tasks.TASK_NAMES:
        raise ValueError(f"unknown task {task!r}; expected one of {list(tasks.TASK_NAMES)}")
    check_seed(seed)
    kwargs = dict(task_kwargs or {})
    kwargs.setdefault("random", seed)
    if time_limit is not None:
        kwargs["time_limit"] = check_time_limit(time_limit)
    if params is not None:
        kwargs["params"] = params
    environment_kwargs = dict(environment_kwargs or {})
    _check_keywords(
        "environment_kwargs", environment_kwargs, control.Environment.__init__, ("physics", "task")
    )
    return tasks.load(plant, task, task_kwargs=kwargs, environment_kwargs=environment_kwargs)


def check_seed(seed) -> None:
    """ValueError naming ``seed`` unless it is None or a whole number 0..2**32-1 (NumPy's seed range)."""
    if seed is None:
        return
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not 0 <= seed < 2**32:
        raise ValueError(f"seed must be None or an integer 0..{2**32 - 1}, got {seed!r}")


def _check_keywords(kind: str, given: Mapping, function: Callable, reserved: Sequence[str] = ()) -> None:
    """ValueError naming the keywords of ``given`` that ``function`` does not take (or ``reserved`` ones)."""
    accepted = set(inspect.signature(function).parameters) - {"self", *reserved}
    unknown = sorted(set(given) - accepted)
    if unknown:
        raise ValueError(f"{kind} has unknown keyword(s) {unknown}; expected some of {sorted(accepted)}")


def _check_run(controller: str, params: Any, control_options: Any) -> None:
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; expected one of {list(CONTROLLERS)}")
    if params is not None and not isinstance(params, VehicleParams):
        raise ValueError(f"params must be a VehicleParams, got {params!r}")
    if control_options is not None and not isinstance(control_options, ControlOptions):
        raise ValueError(f"control_options must be a ControlOptions, got {control_options!r}")


def _policy(env, controller: str, params, control_options, policy_kwargs) -> ControllerPolicy:
    """The controller policy for ``env``, designed with ``params`` and ``control_options`` if given."""
    kwargs = dict(policy_kwargs or {})
    reserved = ("controller", "scenario", "trajectory", "free")
    _check_keywords("policy_kwargs", kwargs, ControllerPolicy.__init__, reserved)
    if params is not None:
        kwargs["params"] = params
    if control_options is not None:
        kwargs["options"] = control_options
    return ControllerPolicy.for_environment(env, controller, **kwargs)


def _episode_meta(env, task: str, controller: str, plant: str, seed, task_kwargs) -> dict[str, Any]:
    scenario = env.task.scenario
    return {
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


def _open_video(env, video: Any, path: Path, controller: str, plant: str) -> render.EpisodeVideo:
    options = video if isinstance(video, render.VideoOptions) else render.VideoOptions()
    recording = render.EpisodeVideo(
        env, options, controller=controller, scenario=env.task.scenario.name, plant=plant
    )
    try:
        recording.open(path)
    except BaseException:
        recording.close()
        raise
    return recording


def _progress_bar(progress: bool | Any, env, stem: str) -> tuple[Any, bool]:
    """(bar, whether the caller owns and must close it): a tqdm bar for True, else ``progress``."""
    if progress is not True:
        return (progress or None), False
    from tqdm import tqdm

    total = planned_steps(env) - 1
    return tqdm(total=total, desc=stem, unit="step", leave=False, dynamic_ncols=True), True


def run(
    task: str,
    controller: str = "proposed",
    plant: str = "mujoco",
    *,
    seed: int | None = 0,
    time_limit: float | None = None,
    task_kwargs: Mapping | None = None,
    params: VehicleParams | None = None,
    control_options: ControlOptions | None = None,
    out_dir: str | os.PathLike | None = None,
    video: Any = None,
    progress: bool | Any = False,
    policy_kwargs: Mapping | None = None,
    environment_kwargs: Mapping | None = None,
    name: str | None = None,
    on_partial: Callable[[Path], None] | None = None,
) -> EpisodeResult:
    """Run ``task`` with ``controller`` on ``plant`` and return its log and statistics.

    Parameters
    ----------
    task : a task name of :mod:`xauv_mj.tasks` ('nominal', 'case1', ..., 'stuck_sweep').
    controller : a name of :data:`xauv_mj.control.paper.controllers.CONTROLLERS`.
    plant : a name of :data:`xauv_mj.tasks.PLANTS`.
    seed : the task's random seed.
    time_limit : s; default the scenario's horizon (150 s for the paper's scenarios).
    task_kwargs : more task keywords (``{'angle_deg': -20.0}`` for the sweep).
    params : the vehicle's coefficients (default ``VehicleParams()``): the plant simulates them and
        the controller is designed with them (the errata's readings change both).
    control_options : the controller's :class:`~xauv_mj.control.paper.controllers.ControlOptions`.
    out_dir : if given, the log is saved there as ``<name>.npz`` (and the video as ``<name>.mp4``).
    video : ``None``, ``True`` or :class:`xauv_mj.experiments.render.VideoOptions`; needs ``out_dir``.
    progress : True for a tqdm bar on stderr, or a tqdm-like object to update.
    policy_kwargs : more keywords of :class:`~xauv_mj.control.policy.ControllerPolicy`.
    environment_kwargs : more keywords of ``control.Environment`` (e.g. ``n_sub_steps``).
    name : the file stem in ``out_dir`` (default :func:`run_name` of this run).
    on_partial : called with the path of the ``.partial.npz`` an interrupted episode leaves.

    Bad values (an unknown name or keyword, a seed or time limit out of range) raise ValueError.
    """
    _check_run(controller, params, control_options)
    env = make_environment(
        task,
        plant,
        seed=seed,
        time_limit=time_limit,
        params=params,
        # the scene's visual surroundings only where a video draws them: the same dynamics, faster
        task_kwargs={"scenery": bool(video), **(task_kwargs or {})},
        environment_kwargs=environment_kwargs,
    )
    out = ensure_writable_dir(out_dir) if out_dir is not None else None
    if video and out is None:
        raise ValueError("a video needs an output folder (out_dir)")
    policy = _policy(env, controller, params, control_options, policy_kwargs)
    stem = name or run_name(task, controller, plant, task_kwargs, seed, time_limit)
    meta = _episode_meta(env, task, controller, plant, seed, task_kwargs)
    recording = _open_video(env, video, out / f"{stem}.mp4", controller, plant) if video else None
    recorder = new_recorder(env)
    bar, own_bar = _progress_bar(progress, env, stem)
    t0 = time.perf_counter()
    try:
        on_step = recording.on_step if recording is not None else None
        log = run_episode(env, policy, recorder=recorder, on_step=on_step, progress=bar)
    except BaseException as exc:
        if out is not None and recorder.n > 0:
            meta.update(complete=False, error=f"{type(exc).__name__}: {exc}")
            _save_partial(EpisodeLog(recorder.arrays(), meta), out / f"{stem}.partial.npz", on_partial)
        if recording is not None:
            recording.close()
        raise
    finally:
        if own_bar:
            bar.close()
    return _finish(log, meta, time.perf_counter() - t0, out, stem, recording)


def _save_partial(log: EpisodeLog, path: Path, on_partial: Callable[[Path], None] | None) -> None:
    """Save the rows an interrupted episode had at ``path`` and tell ``on_partial`` where they are."""
    log.save(path)
    if on_partial is not None:
        on_partial(path)


def _finish(
    log: EpisodeLog, meta: dict, wall: float, out: Path | None, stem: str, recording
) -> EpisodeResult:
    """Statistics and timings into the log's metadata; the log (and video) written to ``out``."""
    sim_time = float(log["t"][-1] - log["t"][0]) if log.n_steps > 1 else 0.0
    meta.update(complete=True, wall_time=wall, real_time_factor=sim_time / wall if wall > 0 else math.inf)
    log.meta = meta
    stats = log.statistics()
    meta["statistics"] = stats
    files: dict[str, str] = {}
    if out is not None:
        files["log"] = str(log.save(out / f"{stem}.npz"))
        (out / f"{stem}.partial.npz").unlink(missing_ok=True)
    if recording is not None:
        try:
            files["video"] = str(recording.write())
        finally:
            recording.close()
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
    policy_kwargs: tuple[tuple[str, Any], ...] = ()  # more ControllerPolicy keywords

    @property
    def name(self) -> str:
        stem = run_name(
            self.task, self.controller, self.plant, dict(self.task_kwargs), self.seed, self.time_limit
        )
        # a policy option names its own files, so they never overwrite the default policy's
        return stem + "".join(f"_{k}{_name_value(v)}" for k, v in sorted(self.policy_kwargs))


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
    video: Any = None,
    summary_name: str | None = "summary.csv",
    on_result: Callable[[Job, EpisodeResult], None] | None = None,
    on_partial: Callable[[Path], None] | None = None,
) -> list[dict[str, Any]]:
    """Run ``jobs`` one after another, saving each log and rewriting the summary CSV after each.

    With ``skip_done`` a job whose ``.npz`` already exists is read back instead of rerun, so an
    interrupted batch resumes where it stopped. ``video`` is passed to :func:`run`; with
    ``summary_name`` None no summary is written; ``on_partial`` is passed to :func:`run`.
    """
    out = ensure_writable_dir(out_dir)
    rows: list[dict[str, Any]] = []
    for job in jobs:
        path = out / f"{job.name}.npz"
        if skip_done and path.exists():
            log = EpisodeLog.load(path)
            wall, rtf = log.meta.get("wall_time", math.nan), log.meta.get("real_time_factor", math.nan)
            row = _summary_row(job, log.statistics(), wall, rtf, str(path))
        else:
            res = run(
                job.task,
                job.controller,
                job.plant,
                seed=job.seed,
                time_limit=job.time_limit,
                task_kwargs=dict(job.task_kwargs),
                out_dir=out,
                video=video,
                progress=progress,
                name=job.name,
                on_partial=on_partial,
                policy_kwargs=dict(job.policy_kwargs),
            )
            if on_result is not None:
                on_result(job, res)
            row = _summary_row(job, res.statistics, res.wall_time, res.real_time_factor, res.files["log"])
        rows.append(row)
        if summary_name is not None:
            write_summary(out / summary_name, rows)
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
    return atomic_write_text(path, buf.getvalue())


def sweep_jobs(
    controller: str = "proposed",
    plant: str = "mujoco",
    angles_deg: Sequence[float] | None = None,
    fin: int = 1,
    time_limit: float | None = None,
    seed: int | None = 0,
) -> list[Job]:
    """The stuck-angle sweep of Fig. 18 as batch jobs; ValueError naming a fin that is not 1..4."""
    angles = tasks.SWEEP_ANGLES_DEG if angles_deg is None else angles_deg
    fin = check_fin_number(fin)
    return [
        Job("stuck_sweep", controller, plant, (("angle_deg", float(a)), ("fin", fin)), seed, time_limit)
        for a in angles
    ]
