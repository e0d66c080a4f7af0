"""Live view: a task's closed loop stepped at real time (times a speed factor) in MuJoCo's viewer.

The hydrodynamics run as in every episode (the task's physics steps them); the viewer only shows
the state. The paper's ODE has no MuJoCo state of its own, so on that plant a MuJoCo model is posed
from the ODE's state at every control step. The desired path is drawn as a green line in the
viewer's user scene, a few metres behind and ahead of the vehicle.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import threading
import time
from collections.abc import Callable, Mapping

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco

from xauv_mj.errors import check_positive
from xauv_mj.experiments import arguments
from xauv_mj.experiments.episode import Episode
from xauv_mj.vehicle import frames

_PATH_RGBA = np.array([0.2, 1.0, 0.3, 1.0], dtype=np.float32)  # the desired path: green, as in videos
_PATH_WIDTH = 3.0  # pixels
_PATH_WINDOW = 15.0  # (Seconds of the reference, metres at 1 m/s) drawn behind and ahead of now
_PATH_SPACING = 0.5  # (Seconds) between the path's points
_UI_THREAD_TIMEOUT = 10.0  # (Seconds) to wait for the viewer's thread after closing it
_CAMERA_DISTANCE = 6.0  # (Meters) from the hull: the vehicle and a few metres of path in view


class ViewerUnavailable(RuntimeError):
    """There is no display to open the viewer on."""


@dataclasses.dataclass(frozen=True)
class ViewSummary:
    """What a live view ran: control steps, simulated and wall-clock seconds."""

    steps: int
    sim_time: float  # s
    wall_time: float  # s


def has_display(environ: Mapping[str, str] = os.environ) -> bool:
    """Whether a window can be opened: an X11 or Wayland display is named in the environment."""
    return bool(environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"))


def check_speed(speed: float) -> float:
    """The speed factor (simulated seconds per wall-clock second), or ValueError naming it."""
    return check_positive("speed", speed)


def _path_points(trajectory, t: float) -> np.ndarray:
    """World points of the desired path over [t - window, t + window]."""
    times = np.arange(t - _PATH_WINDOW, t + _PATH_WINDOW, _PATH_SPACING)
    times = times[times >= 0.0]
    return np.array(
        [frames.paper_to_world_position((x, 0.0, z)) for x, z in map(trajectory.reference, times)]
    )


def draw_path(scene: mujoco.MjvScene, points: np.ndarray) -> None:
    """Replace the user geoms of ``scene`` by a polyline through ``points`` (world coordinates)."""
    scene.ngeom = 0
    for a, b in zip(points[:-1], points[1:]):
        if scene.ngeom >= scene.maxgeom:
            break
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            geom, mujoco.mjtGeom.mjGEOM_LINE, np.zeros(3), np.zeros(3), np.zeros(9), _PATH_RGBA
        )
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_LINE, _PATH_WIDTH, a, b)
        scene.ngeom += 1


def _shown_physics(env):
    """The MuJoCo physics the viewer shows, and a function that poses it after a step."""
    if isinstance(env.physics, dm_mujoco.Physics):
        return env.physics, lambda: None
    from xauv_mj.experiments.render import Puppet

    puppet = Puppet(env.task.scenario)
    return puppet.physics, lambda: puppet.pose(env.physics)


def _show_text(handle, env, policy) -> None:
    """The time, the position error and the policy flown, top left, as the videos show them (a
    viewer of a MuJoCo without ``set_texts`` shows none)."""
    set_texts = getattr(handle, "set_texts", None)
    if set_texts is None:
        return
    error = env.task.position_error(env.physics)
    right = f"{env.physics.time():7.2f} s\n{100.0 * error:7.1f} cm\n{policy.plan.policy}"
    set_texts((None, mujoco.mjtGridPos.mjGRID_TOPLEFT, "time\nerror\npolicy", right))


def _aim_camera(cam: mujoco.MjvCamera, model: mujoco.MjModel) -> None:
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    cam.trackbodyid = model.body("hull").id
    cam.distance = _CAMERA_DISTANCE
    cam.azimuth = 90.0  # from starboard, looking at the vertical plane
    cam.elevation = -10.0


def view(episode: Episode, *, speed: float = 1.0, launch: Callable | None = None) -> ViewSummary:
    """Run ``episode`` in MuJoCo's passive viewer until it ends or the window is closed; ``speed``
    simulated seconds pass per wall-clock second."""
    speed = check_speed(speed)
    env, policy = episode.build(scenery=True)
    if launch is None:
        if not has_display():
            raise ViewerUnavailable(
                "no display to open the viewer on (DISPLAY is not set); run it in a desktop session "
                "or under xvfb-run, or render an offscreen video with `xauv run TASK --video`"
            )
        import mujoco.viewer

        launch = mujoco.viewer.launch_passive
    shown, pose = _shown_physics(env)
    model, data = shown.model.ptr, shown.data.ptr
    timestep = env.reset()
    pose()
    before = set(threading.enumerate())
    handle = launch(model, data, show_left_ui=False, show_right_ui=False)
    ui_threads = set(threading.enumerate()) - before
    steps, start = 0, time.monotonic()
    try:
        with handle.lock():
            _aim_camera(handle.cam, model)
        while handle.is_running() and not timestep.last():
            action = policy(timestep)
            with handle.lock():
                timestep = env.step(action)
                pose()
                draw_path(handle.user_scn, _path_points(env.task.trajectory, env.physics.time()))
            _show_text(handle, env, policy)  # outside the lock: set_texts takes it itself
            handle.sync()
            steps += 1
            ahead = env.physics.time() / speed - (time.monotonic() - start)
            if ahead > 0.0:
                time.sleep(ahead)  # hold the simulation to real time times ``speed``
    finally:
        handle.close()
        # The viewer draws in a thread of its own. Leaving while it still swaps buffers races
        # GLFW's teardown at interpreter exit (an X error, then a hung process): wait for it.
        for thread in ui_threads:
            thread.join(timeout=_UI_THREAD_TIMEOUT)
    return ViewSummary(steps, float(env.physics.time()), time.monotonic() - start)


def add_subcommand(subparsers) -> None:
    """``xauv view TASK [episode options] [--speed S]``."""
    p = subparsers.add_parser("view", help="watch a task's closed loop live in MuJoCo's viewer")
    p.add_argument("task", help="task name (see `xauv list`)")
    arguments.add_episode_arguments(p)
    p.add_argument("--speed", type=float, default=1.0, help="simulated seconds per second (default 1)")
    p.set_defaults(func=_cli)


def _cli(args) -> int:
    episode = Episode(args.task, **arguments.episode_fields(args))
    try:
        summary = view(episode, speed=args.speed)
    except ViewerUnavailable as e:
        print(f"xauv: error: {e}", file=sys.stderr)
        return 2
    print(
        f"viewed {summary.sim_time:.1f} s of simulated time in {summary.wall_time:.1f} s "
        f"({summary.steps} control steps)"
    )
    return 0
