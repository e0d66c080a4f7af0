"""One episode run in this process: the closed loop of an :class:`~xauv_mj.experiments.episode.Episode`.

Two loops, one per product:

- :func:`run_episode` logs every signal (:mod:`xauv_mj.experiments.logs`), one row per control
  step at the times the controller sees: the observation, the true state the controller may not
  read (u, w and, on the 6-DOF plant, v, p, r, y, roll, yaw), the applied disturbance, the
  reference, the tracking errors, the reward, the command and every signal the policy reports;
- :func:`run_tracking` keeps only the true tracking errors, the lighter loop for results that
  need no other signal (the Monte Carlo, the 6-DOF grid).

The tracking error is :meth:`xauv_mj.tasks.base.TrackingTask.tracking_error`, and its norm
:func:`xauv_mj.tasks.base.position_error`, on every plant: on the 6-DOF plant the 3-D distance to
the reference point, lateral deviation included. :func:`simulate` builds the episode and runs
one of them; the executor (xauv_mj/experiments/executor.py) runs many.
"""

from __future__ import annotations

import dataclasses
import math
import time
import traceback
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from xauv_mj import tasks
from xauv_mj.errors import DivergenceError
from xauv_mj.experiments import progress as bars
from xauv_mj.experiments import signals
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.logs import EpisodeLog, EpisodeRecorder, episode_rows
from xauv_mj.tasks.base import position_error, tracking_error

StepHook = Callable[[Any, int, Sequence[float]], None]
RECORDS = ("log", "tracking")  # what an episode keeps: every signal, or the tracking errors


def _log_row(env, timestep, action: np.ndarray) -> tuple[list[float], list[float]]:
    """The scalar columns of one log row (BASE_COLUMNS, then FREE_COLUMNS) and the fin command."""
    physics, task = env.physics, env.task
    obs = timestep.observation
    # The true state, from the physics (the observation is what the sensors measured); the
    # reference is never measured, so the observation's is the task's at this time.
    x, y, z = physics.inertial_position().tolist()
    x_d, z_d = obs["reference"].tolist()
    e_x, e_y, e_z = tracking_error((x, y, z), (x_d, z_d), task.free)
    u, v, w, p, q, r = physics.body_velocity().tolist()
    d_u, d_w, d_q = (float(d) for d in physics.disturbance_now())
    action = np.asarray(action, dtype=float)
    thrust, *fins_cmd = action.tolist() if action.shape == (5,) else [math.nan] * 5
    # The first TimeStep carries no reward; log the task's reward of that state instead.
    reward = task.get_reward(physics) if timestep.reward is None else float(timestep.reward)
    error = position_error(e_x, e_y, e_z)
    pitch = physics.attitude()[1] if task.free else physics.pitch()
    row = [float(obs["time"]), x, z, float(pitch), u, w, float(physics.pitch_rate())]
    row += [x_d, z_d, e_x, e_z, error, reward, thrust, d_u, d_w, d_q]
    if task.free:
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


TRACKING_COLUMNS = ("t", "e_x", "e_y", "e_z", "error")


def run_tracking(env, policy: Callable[[Any], np.ndarray]) -> dict[str, np.ndarray]:
    """Run one episode of ``env`` under ``policy`` keeping only the true tracking errors.

    Returns the arrays of :data:`TRACKING_COLUMNS`: ``t`` (s) and ``e_x``, ``e_y``, ``e_z`` (m,
    :meth:`task.tracking_error`: e_y is the lateral deviation, 0 on the vertical-plane plants) and
    their norm ``error``, one row per control step at the times :func:`run_episode` logs.
    """
    task, physics = env.task, env.physics
    rows = []
    timestep = env.reset()
    while True:
        action = policy(timestep)
        # The true position, not the observation: with sensors other than ideal that is an estimate.
        e = task.tracking_error(physics)
        rows.append((physics.time(), *e, position_error(*e)))
        if timestep.last():
            break
        timestep = env.step(action)
    return {k: np.array(column) for k, column in zip(TRACKING_COLUMNS, zip(*rows))}


def planned_steps(env) -> int:
    """Control steps of one episode of ``env`` (its time limit over its control timestep)."""
    return episode_rows(env.task.scenario.time_limit, env.control_timestep())


def new_recorder(env) -> EpisodeRecorder:
    """An empty recorder for one episode of ``env``; it grows with the steps run, not the horizon."""
    return EpisodeRecorder(min(planned_steps(env) + 1, EpisodeRecorder.CHUNK), env.task.free)


@dataclasses.dataclass
class Outcome:
    """One episode as it ran: its description, the plan its policy resolved to, how it ended
    (``status`` "ok", "diverged" or "error" with ``message``), the log or the tracking errors
    (None if it ended early), the task and policy it ran with, and its wall time (s)."""

    episode: Episode
    plan: dict[str, Any]
    status: str
    message: str
    log: EpisodeLog | None
    tracking: dict[str, np.ndarray] | None
    task: Any
    policy: Any
    wall_time: float


def meta(episode: Episode, env, policy) -> dict[str, Any]:
    """What a log records about its episode: the description, the resolved policy, the scenario."""
    scenario = env.task.scenario
    plan = policy.plan
    return {
        "name": episode.name,
        "episode": episode.to_dict(),
        "task": episode.task,
        "policy": episode.policy,
        "plant": episode.plant,
        "seed": episode.seed,
        "flown": {
            "policy": plan.policy,
            "options": dict(plan.options),
            "reason": plan.reason,
            "launch": dict(plan.launch),
        },
        "description": tasks.describe(episode.task),
        "scenario": scenario.name,
        "disturbance_case": scenario.disturbance_case,
        "stuck_fins": [[f, a] for f, a in scenario.stuck_fins],
        "xi": scenario.xi,
        "time_limit": scenario.time_limit,
        "steady_state_start": scenario.steady_state_start,
        "control_timestep": env.control_timestep(),
        "physics_timestep": env.physics.timestep(),
    }


def simulate(
    episode: Episode,
    *,
    record: str = "log",
    errors: str = "raise",
    video: Any = None,
    progress: Any = None,
    on_partial: Callable[[EpisodeLog], None] | None = None,
    on_log: Callable[[EpisodeLog], None] | None = None,
) -> Outcome:
    """Build ``episode`` and run it, keeping ``record`` (:data:`RECORDS`).

    ``errors="record"`` turns a divergence or any other failure into an Outcome with that status
    (the Monte Carlo's rows), "raise" raises it. ``video`` is (VideoOptions, path): the log's
    episode filmed into an MP4; ``progress`` True shows a bar of the steps on stderr;
    ``on_partial(log)`` receives the rows a log had when the episode was interrupted or failed,
    before the exception goes on, and ``on_log(log)`` the finished log: both with the stop signals
    held (xauv_mj/experiments/signals.py), so what they write is whole and a signal that comes
    meanwhile stops the run after it.
    """
    if record not in RECORDS or errors not in ("raise", "record"):
        raise ValueError(
            f"record must be one of {list(RECORDS)} and errors 'raise' or 'record', got {record!r}, {errors!r}"
        )
    start = time.perf_counter()
    env, policy = episode.build(scenery=video is not None)
    info = meta(episode, env, policy)
    try:
        if record == "tracking":
            log, tracking = None, run_tracking(env, policy)
        else:
            log, tracking = _logged(env, policy, info, video, progress, on_partial), None
            with signals.held():
                _finish(log, info, time.perf_counter() - start, env.task)
                if on_log is not None:
                    on_log(log)
    except Exception as exc:
        if errors == "raise":
            raise
        status = "diverged" if isinstance(exc, (DivergenceError, FloatingPointError)) else "error"
        message = (
            str(exc) if status == "diverged" else f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"
        )
        return Outcome(
            episode, info["flown"], status, message, None, None, env.task, policy, time.perf_counter() - start
        )
    wall = time.perf_counter() - start
    return Outcome(episode, info["flown"], "ok", "", log, tracking, env.task, policy, wall)


def _logged(env, policy, info, video, progress, on_partial) -> EpisodeLog:
    """The full log of one episode (filmed where ``video`` says); on an exception ``on_partial``
    gets the rows it had."""
    recorder = new_recorder(env)
    recording = _open_video(env, info, *video) if video is not None else None
    progress = progress or None  # False: no bar
    if progress is True:
        progress = bars.bar(planned_steps(env) - 1, info["name"], "step")
    try:
        hook = recording.on_step if recording is not None else None
        log = run_episode(env, policy, recorder=recorder, on_step=hook, progress=progress)
        if recording is not None:
            info["video"] = str(recording.write())
        return log
    except BaseException as exc:
        if on_partial is not None and recorder.n > 0:
            partial = {**info, "complete": False, "error": f"{type(exc).__name__}: {exc}"}
            with signals.held():  # a second signal must not cut the partial log short
                on_partial(EpisodeLog(recorder.arrays(), partial))
        raise
    finally:
        if recording is not None:
            recording.close()
        if progress is not None:
            progress.close()


def _open_video(env, info, options, path):
    """An EpisodeVideo of ``env`` writing to ``path``, its labels the episode's."""
    from xauv_mj.experiments.render import EpisodeVideo

    recording = EpisodeVideo(
        env, options, controller=info["flown"]["policy"], scenario=info["task"], plant=info["plant"]
    )
    try:
        recording.open(path)
    except BaseException:
        recording.close()
        raise
    return recording


def _finish(log: EpisodeLog, info: dict, wall: float, task) -> None:
    """The log's metadata: the episode's, the faults it struck, timings and statistics."""
    sim_time = float(log["t"][-1] - log["t"][0]) if log.n_steps > 1 else 0.0
    info.update(complete=True, wall_time=wall, real_time_factor=sim_time / wall if wall > 0 else math.inf)
    info["faults"] = [dataclasses.asdict(f) for f in task.faults]
    info["dvl_outages"] = [list(o) for o in task.dvl_outages]
    log.meta = info
    info["statistics"] = log.statistics()
