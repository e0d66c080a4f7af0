"""Offscreen rendering on the CPU: frames with the desired path, the vehicle's trail and a text overlay, and MP4s.

``MUJOCO_GL`` defaults to ``egl`` (Mesa's software renderer when there is no GPU), set by the
package's ``__init__`` before mujoco is first imported. If the chosen backend cannot make a context, the others (egl, osmesa, glfw) are tried in
turn. Videos go through mediapy with the ffmpeg binary of the imageio-ffmpeg wheel, are streamed
to a temp file beside the target and renamed when complete.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path

import mujoco
import numpy as np

from xauv_mj.experiments.files import move_into_place, temporary_sibling
from xauv_mj.experiments.logs import BASE_COLUMNS
from xauv_mj.tasks import mujoco as mujoco_plant
from xauv_mj.vehicle import frames
from xauv_mj.vehicle.params import FinGeometry

_ROW_T, _ROW_ERROR = BASE_COLUMNS.index("t"), BASE_COLUMNS.index("error")  # log rows passed to on_step

_BACKENDS = ("egl", "osmesa", "glfw")
_HULL_BODY = "hull"
_TRACK_CAMERA = "track"
_FOLLOW_CAMERA = "follow"
_FOLLOW_DISTANCE = 5.5  # (Meters) the follow camera's distance: the hull and +-2 m around it fill the frame
_INSET_DISTANCE = 0.9  # (Meters) the fin close-up's camera distance from the fin hinges
_FIN_HINGE_X = FinGeometry().x_hinge  # (Meters) fin hinge post in the hull frame
_FOLLOW_BIAS = (
    1.0  # (Meters) the follow camera looks at most this far above or below the hull toward the reference
)
_REFERENCE_RGBA = (0.2, 1.0, 0.3, 1.0)  # desired path: green
_TRAIL_RGBA = (1.0, 0.35, 0.1, 1.0)  # vehicle's trail: orange
_LINE_WIDTH = 3.0  # pixels
_REFERENCE_WINDOW = 12.0  # (Meters) desired path drawn this far behind and ahead of the vehicle
_REFERENCE_SPACING = (
    0.25  # (Seconds of the reference, about metres at 1 m/s) spacing of the desired path's points
)
_TRAIL_SPACING = 0.2  # (Meters) the vehicle's trail keeps a point this often
_TRAIL_POINTS = 1000  # the trail's length in points (200 m at _TRAIL_SPACING)


class RenderError(RuntimeError):
    """No OpenGL backend could make an offscreen context, or the buffer is too small."""


def _ffmpeg_ready() -> None:
    import imageio_ffmpeg
    import mediapy

    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())


def make_gl_context(width: int, height: int):
    """An offscreen GL context, trying MUJOCO_GL first and then egl, osmesa, glfw; returns (context, backend)."""
    first = os.environ.get("MUJOCO_GL", "egl").lower()
    order = [first] + [b for b in _BACKENDS if b != first]
    errors = []
    for backend in order:
        try:
            if backend == "egl":
                from mujoco.egl import GLContext
            elif backend == "osmesa":
                from mujoco.osmesa import GLContext
            elif backend == "glfw":
                from mujoco.glfw import GLContext
            else:
                errors.append(f"{backend}: unknown backend")
                continue
            ctx = GLContext(width, height)
            ctx.make_current()
            return ctx, backend
        except Exception as e:  # each backend fails in its own way (ImportError, RuntimeError, GLError)
            errors.append(f"{backend}: {type(e).__name__}: {e}")
    raise RenderError("no OpenGL backend could render offscreen; tried " + "; ".join(errors))


def world_point(x: float, y: float, z: float) -> np.ndarray:
    """A paper-frame inertial point (x forward, y starboard, z depth) in MuJoCo world coordinates."""
    return np.asarray(frames.paper_to_world_position((x, y, z)), dtype=float)


class SceneRenderer:
    """Renders a MuJoCo model offscreen with extra line geoms and a text overlay.

    Parameters
    ----------
    model, data : the ``mujoco.MjModel`` / ``MjData`` to draw (for dm_control physics: ``physics.model.ptr``).
    width, height : pixels; must fit the model's offscreen buffer (``visual/global offwidth, offheight``).
    camera : a camera name of the model, or ``'follow'`` for a free camera aimed with :meth:`look_at`.
    samples : multisample anti-aliasing samples of the offscreen buffer; None keeps the model's.
    """

    def __init__(
        self,
        model,
        data,
        width: int = 640,
        height: int = 480,
        camera: str = _TRACK_CAMERA,
        max_extra_geoms: int = 1500,
        samples: int | None = 0,
    ):
        if not (isinstance(width, int) and isinstance(height, int) and width > 0 and height > 0):
            raise ValueError(f"frame size must be positive integers, got {width!r} x {height!r}")
        offw, offh = model.vis.global_.offwidth, model.vis.global_.offheight
        if width > offw or height > offh:
            raise ValueError(
                f"frame size {width}x{height} exceeds the model's offscreen buffer {offw}x{offh}"
            )
        self.model, self.data = model, data
        self.width, self.height = width, height
        self._ctx, self.backend = make_gl_context(width, height)
        # Multisampling multiplies the fragment work of a software renderer (4 samples: 2.2x the
        # frame time here); the offscreen buffer takes the model's setting when the context is made.
        saved = int(model.vis.quality.offsamples)
        if samples is not None:
            model.vis.quality.offsamples = int(samples)
        try:
            self._con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        finally:
            model.vis.quality.offsamples = saved
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        self._scene = mujoco.MjvScene(model, maxgeom=model.ngeom + max_extra_geoms + 100)
        # MuJoCo draws the scene's <map fogstart/fogend> only when asked: it is the water's depth cue.
        self._scene.flags[mujoco.mjtRndFlag.mjRND_FOG] = 1
        self._opt = mujoco.MjvOption()
        self._pert = mujoco.MjvPerturb()
        self._cam = mujoco.MjvCamera()
        self._inset_cam = mujoco.MjvCamera()
        self._inset_cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)
        self._max_extra = max_extra_geoms
        self.set_camera(camera)

    def set_camera(self, camera: str) -> None:
        """Use the model's camera ``camera``, or ``'follow'``: a free camera kept on the hull from starboard."""
        self._follow = False
        cam_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam_id >= 0:
            self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            self._cam.fixedcamid = cam_id
            return
        if camera != _FOLLOW_CAMERA:
            names = [
                mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(self.model.ncam)
            ]
            raise ValueError(f"unknown camera {camera!r}; expected {_FOLLOW_CAMERA!r} or one of {names}")
        self._follow = True
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._cam.distance = _FOLLOW_DISTANCE
        self._cam.azimuth = 90.0  # look from starboard (world -y) at the vertical plane
        self._cam.elevation = -6.0

    def look_at(self, point: Sequence[float], distance: float | None = None) -> None:
        """Aim the follow camera at ``point`` (world coordinates), from ``distance`` (m) if given;
        no effect on a model camera."""
        if self._follow:
            self._cam.lookat[:] = point
            if distance is not None:
                self._cam.distance = float(distance)

    @property
    def scene(self) -> mujoco.MjvScene:
        """The scene of the last :meth:`render` (its ``camera`` is the view that was drawn)."""
        return self._scene

    def _add_polyline(self, points: np.ndarray, rgba: Sequence[float], budget: int) -> int:
        scn = self._scene
        n = 0
        rgba = np.asarray(rgba, dtype=np.float32)
        for i in range(len(points) - 1):
            if scn.ngeom >= scn.maxgeom or n >= budget:
                break
            g = scn.geoms[scn.ngeom]
            mujoco.mjv_initGeom(
                g, mujoco.mjtGeom.mjGEOM_LINE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba
            )
            mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_LINE, _LINE_WIDTH, points[i], points[i + 1])
            g.category = mujoco.mjtCatBit.mjCAT_DECOR
            scn.ngeom += 1
            n += 1
        return n

    def render(
        self,
        lines: Sequence[tuple[np.ndarray, Sequence[float]]] = (),
        overlay: tuple[str, str] | None = None,
        segmentation: bool = False,
        inset: Sequence[float] | None = None,
        decorate: Callable[[mujoco.MjvScene], None] | None = None,
        figure: tuple[mujoco.MjrRect, mujoco.MjvFigure] | None = None,
    ) -> np.ndarray:
        """One RGB frame (height, width, 3) uint8, top row first; with ``segmentation`` the geom id per pixel.

        ``lines``: polylines (points in world coordinates, rgba). ``overlay``: two text columns
        drawn top left. ``inset``: a close-up (lookat x, y, z, distance, azimuth, elevation) drawn
        in the bottom-right third of the frame, to show the fins. ``decorate``: called with the
        scene after the lines are added, to add more visual-only geoms. ``figure``: a MuJoCo 2D
        figure drawn in its rectangle over the frame.
        """
        self._ctx.make_current()
        mujoco.mjv_updateScene(
            self.model, self.data, self._opt, self._pert, self._cam, mujoco.mjtCatBit.mjCAT_ALL, self._scene
        )
        budget = self._max_extra
        for pts, rgba in lines:
            budget -= self._add_polyline(np.asarray(pts, dtype=float), rgba, budget)
        scn = self._scene
        if decorate is not None:
            decorate(scn)
        if segmentation:
            scn.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 1
            scn.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 1
        try:
            mujoco.mjr_render(self._rect, scn, self._con)
            if inset is not None and not segmentation:
                self._render_inset(inset)
            if figure is not None and not segmentation:
                mujoco.mjr_figure(figure[0], figure[1], self._con)
            if overlay is not None and not segmentation:
                mujoco.mjr_overlay(
                    mujoco.mjtFont.mjFONT_NORMAL,
                    mujoco.mjtGridPos.mjGRID_TOPLEFT,
                    self._rect,
                    overlay[0],
                    overlay[1],
                    self._con,
                )
            mujoco.mjr_readPixels(self._rgb, None, self._rect, self._con)
        finally:
            scn.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 0
            scn.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 0
        frame = np.flipud(self._rgb)
        return self._geom_ids(frame) if segmentation else frame.copy()

    def _geom_ids(self, frame: np.ndarray) -> np.ndarray:
        """The model geom id of every pixel of a segmentation frame (-1: background or decor)."""
        scn = self._scene
        seg = frame.astype(np.int64)
        ids = seg[..., 0] + seg[..., 1] * 256 + seg[..., 2] * 65536 - 1  # -1: background
        out = np.full(ids.shape, -1, dtype=np.int64)
        ngeom = scn.ngeom
        objid = np.array(
            [
                scn.geoms[i].objid if scn.geoms[i].objtype == mujoco.mjtObj.mjOBJ_GEOM else -1
                for i in range(ngeom)
            ]
            + [-1]
        )
        valid = (ids >= 0) & (ids < ngeom)
        out[valid] = objid[ids[valid]]
        return out

    def _render_inset(self, inset: Sequence[float]) -> None:
        w, h = self.width // 3, self.height // 3
        rect = mujoco.MjrRect(self.width - w - 4, 4, w, h)
        cam = self._inset_cam
        cam.lookat[:] = inset[:3]
        cam.distance, cam.azimuth, cam.elevation = inset[3], inset[4], inset[5]
        mujoco.mjv_updateScene(
            self.model, self.data, self._opt, self._pert, cam, mujoco.mjtCatBit.mjCAT_ALL, self._scene
        )
        border = mujoco.MjrRect(rect.left - 2, rect.bottom - 2, rect.width + 4, rect.height + 4)
        mujoco.mjr_rectangle(border, 0.9, 0.9, 0.9, 1.0)
        flags = self._scene.flags
        saved = flags[mujoco.mjtRndFlag.mjRND_SHADOW], flags[mujoco.mjtRndFlag.mjRND_REFLECTION]
        # Shadow maps and reflections cost a full pass each on a software renderer; the close-up
        # only needs to show the fin angles.
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        try:
            mujoco.mjr_render(rect, self._scene, self._con)
        finally:
            flags[mujoco.mjtRndFlag.mjRND_SHADOW], flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = saved

    def close(self) -> None:
        if self._con is not None:
            self._con.free()
            self._con = None
        if self._ctx is not None:
            self._ctx.free()
            self._ctx = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


MAX_FPS = 240.0  # frames per second: beyond what players show; a larger value is a mistake


@dataclasses.dataclass(frozen=True)
class VideoOptions:
    """How an episode becomes a video: size, frame rate and how much faster than real time."""

    width: int = 640  # pixels
    height: int = 480  # pixels
    fps: float = 30.0  # video frames per second
    speedup: float = 7.5  # simulated seconds per video second (150 s -> 20 s of video)
    camera: str = _FOLLOW_CAMERA  # 'follow' (free camera on the hull, from starboard) or an MJCF camera name
    crf: float = 23.0  # h264 quality
    fin_inset: bool = True  # a close-up of the deflecting fins in the bottom-right corner
    samples: int = 0  # multisample anti-aliasing; 0 halves the frame time on a software renderer

    def __post_init__(self):
        for name in ("width", "height"):
            v = getattr(self, name)
            if not (isinstance(v, int) and 16 <= v <= 4096):
                raise ValueError(f"video {name} must be an integer in [16, 4096], got {v!r}")
        for name in ("fps", "speedup"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"video {name} must be positive and finite, got {v!r}")
        if self.fps > MAX_FPS:
            raise ValueError(f"video fps must be at most {MAX_FPS:g} frames per second, got {self.fps!r}")

    @property
    def frame_interval(self) -> float:
        """Simulated seconds between frames."""
        return self.speedup / self.fps

    def frame_count(self, duration: float) -> int:
        """Frames of an episode lasting ``duration`` simulated seconds (one at t = 0)."""
        return int(math.floor(duration / self.frame_interval + 1e-6)) + 1


def check_video_path(path: str | os.PathLike) -> Path:
    """ValueError naming ``path`` unless a new .mp4 can be written there."""
    path = Path(path)
    if path.suffix.lower() != ".mp4":
        raise ValueError(f"video path {str(path)!r} must end in .mp4")
    if path.is_dir():
        raise ValueError(f"video path {str(path)!r} is a folder")
    parent = path.parent
    if not parent.is_dir():
        raise ValueError(f"video path {str(path)!r}: folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"video path {str(path)!r}: folder {str(parent)!r} is not writable")
    if path.exists() and not os.access(path, os.W_OK):
        raise ValueError(f"video path {str(path)!r} exists and is not writable")
    return path


class VideoFile:
    """An MP4 streamed frame by frame to a temp file beside ``path`` and renamed on :meth:`finish`."""

    def __init__(self, path: str | os.PathLike, width: int, height: int, fps: float, crf: float = 23.0):
        import mediapy

        _ffmpeg_ready()
        self.path = check_video_path(path)
        self._tmp = temporary_sibling(self.path)
        self.frames = 0
        try:
            self._writer = mediapy.VideoWriter(self._tmp, shape=(height, width), fps=fps, crf=crf)
            self._writer.__enter__()
        except BaseException:
            self._tmp.unlink(missing_ok=True)
            raise

    def add(self, frame: np.ndarray) -> None:
        self._writer.add_image(frame)
        self.frames += 1

    def finish(self) -> Path:
        """Close the stream and move the finished file into place."""
        if self.frames == 0:
            self.abort()
            raise ValueError(f"no frames were rendered for {str(self.path)!r}")
        w, self._writer = self._writer, None
        try:
            w.__exit__(None, None, None)
            move_into_place(self._tmp, self.path)
        except BaseException:
            self._tmp.unlink(missing_ok=True)
            raise
        return self.path

    def abort(self) -> None:
        """Drop the partial file."""
        if self._writer is not None:
            w, self._writer = self._writer, None
            with contextlib.suppress(Exception):  # ffmpeg may complain about an empty stream
                w.__exit__(None, None, None)
        self._tmp.unlink(missing_ok=True)


def write_video(path: str | os.PathLike, frames: Sequence[np.ndarray], fps: float = 30.0) -> Path:
    """Write ``frames`` (each (H, W, 3) uint8) as an MP4, atomically."""
    frames = list(frames)
    if not frames:
        raise ValueError("no frames to write")
    h, w = frames[0].shape[:2]
    vf = VideoFile(path, w, h, fps)
    try:
        for f in frames:
            vf.add(f)
    except BaseException:
        vf.abort()
        raise
    return vf.finish()


def read_video(path: str | os.PathLike) -> np.ndarray:
    """Decode an MP4 into (frames, height, width, 3) uint8 with imageio-ffmpeg's ffmpeg.

    (mediapy.read_video passes ``-vsync``, which the ffmpeg of recent imageio-ffmpeg wheels rejects.)
    """
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(path), pix_fmt="rgb24")
    meta = next(gen)
    w, h = meta["size"]
    frames = [np.frombuffer(f, dtype=np.uint8).reshape(h, w, 3) for f in gen]
    return np.stack(frames) if frames else np.zeros((0, h, w, 3), np.uint8)


class Puppet:
    """A MuJoCo planar model posed from a non-MuJoCo plant's state, so the paper plant can be filmed."""

    def __init__(self, scenario):
        self.physics = mujoco_plant.make_physics(scenario)
        self._fin_qpos = []
        for i in range(1, 5):
            try:
                self._fin_qpos.append(
                    self.physics.model.jnt_qposadr[self.physics.model.name2id(f"fin{i}", "joint")]
                )
            except Exception:
                self._fin_qpos = []
                break

    def pose(self, source) -> None:
        self.physics.set_planar_state(source.planar_state())
        if self._fin_qpos:
            fins = source.fin_angles()
            for adr, a in zip(self._fin_qpos, fins):
                self.physics.data.qpos[adr] = a
        mujoco.mj_forward(self.physics.model.ptr, self.physics.data.ptr)


class EpisodeVideo:
    """Captures frames during a :func:`xauv_mj.experiments.simulate.run_episode` and writes them as an MP4.

    Frames are taken every ``options.frame_interval`` simulated seconds; each shows the desired path
    (green), the vehicle's trail (orange), the vehicle with its fins, and the time, position error,
    controller, scenario and plant.
    """

    def __init__(
        self,
        env,
        options: VideoOptions = VideoOptions(),
        *,
        controller: str = "",
        scenario: str = "",
        plant: str = "",
    ):
        if options.frame_interval < env.control_timestep() - 1e-12:
            raise ValueError(
                f"a video frame every {options.frame_interval:g} s of simulated time (--speedup {options.speedup:g} "
                f"over --fps {options.fps:g}) is more often than the control step, {env.control_timestep():g} s: "
                "lower the fps or raise the speed-up"
            )
        self.env = env
        self.options = options
        self.labels = (controller, scenario, plant)
        physics = env.physics
        self._puppet = None
        if not hasattr(physics, "model"):  # the paper plant: film a MuJoCo model posed from its state
            self._puppet = Puppet(env.task.scenario)
            physics = self._puppet.physics
        self.physics = physics
        self.renderer = SceneRenderer(
            physics.model.ptr,
            physics.data.ptr,
            options.width,
            options.height,
            options.camera,
            samples=options.samples,
            max_extra_geoms=_TRAIL_POINTS + int(2 * _REFERENCE_WINDOW / _REFERENCE_SPACING) + 10,
        )
        self._hull = physics.model.name2id(_HULL_BODY, "body")
        self._trail: list[np.ndarray] = []
        self._next = 0.0
        self._video: VideoFile | None = None
        self.frames = 0

    def open(self, path: str | os.PathLike) -> None:
        """Start the MP4 at ``path`` (ValueError naming it if it cannot be written)."""
        o = self.options
        self._video = VideoFile(path, o.width, o.height, o.fps, o.crf)

    def _reference_points(self, x_now: float) -> np.ndarray:
        traj = self.env.task.trajectory
        # The path is parameterised by time; sample the span of time whose x_d lies in the window.
        t_now = float(self.env.physics.time())
        ts = np.arange(max(0.0, t_now - _REFERENCE_WINDOW), t_now + _REFERENCE_WINDOW, _REFERENCE_SPACING)
        pts = []
        for t in ts:
            x_d, z_d = traj.reference(float(t))
            if abs(x_d - x_now) <= _REFERENCE_WINDOW:
                pts.append(world_point(x_d, 0.0, z_d))
        return np.array(pts).reshape(-1, 3)

    def frame(self, t: float, error: float) -> np.ndarray:
        """Render the current state (the trail gains the current hull position)."""
        if self._puppet is not None:
            self._puppet.pose(self.env.physics)
        hull = self.physics.data.xpos[self._hull].copy()
        # The trail keeps a point every _TRAIL_SPACING of travel (whatever the frame rate) and ends at the hull.
        if not self._trail or float(np.linalg.norm(hull - self._trail[-1])) >= _TRAIL_SPACING:
            self._trail.append(hull)
            if len(self._trail) > _TRAIL_POINTS:
                del self._trail[0]
        src = self.env.physics
        x_now, _, z_now = (float(v) for v in src.inertial_position())
        x_d, z_d = self.env.task.reference(float(src.time()))
        # Aim below or above the hull toward the reference depth, by at most _FOLLOW_BIAS, so the
        # reference stays in view while the vehicle converges and the hull sits at the centre once it tracks.
        dz = max(-_FOLLOW_BIAS, min(_FOLLOW_BIAS, 0.5 * (z_d - z_now)))
        self.renderer.look_at(world_point(x_now, 0.0, z_now + dz))
        controller, scenario, plant = self.labels
        left = "time\nerror\ncontroller\nscenario\nplant"
        right = f"{t:6.2f} s\n{100.0 * error:6.1f} cm\n{controller}\n{scenario}\n{plant}"
        lines = [(self._reference_points(x_now), _REFERENCE_RGBA)]
        trail = self._trail if self._trail[-1] is hull else self._trail + [hull]
        if len(trail) >= 2:
            lines.append((np.array(trail), _TRAIL_RGBA))
        inset = None
        if self.options.fin_inset:
            xmat = self.physics.data.xmat[self._hull].reshape(3, 3)
            tail = hull + xmat @ np.array([_FIN_HINGE_X, 0.0, 0.0])
            inset = (*tail, _INSET_DISTANCE, 40.0, -20.0)  # from behind, starboard (world -y) and above
        return self.renderer.render(lines, overlay=(left, right), inset=inset)

    def on_step(self, env, k: int, row: Sequence[float]) -> None:
        """Runner hook: capture a frame when the next frame time is reached."""
        t, error = row[_ROW_T], row[_ROW_ERROR]
        if t + 1e-9 < self._next:
            return
        self._next += self.options.frame_interval
        if self._video is None:
            raise RuntimeError("EpisodeVideo.open(path) must be called before the episode")
        self._video.add(self.frame(t, error))
        self.frames += 1

    def write(self) -> Path:
        """Finish the MP4 (at the path given to :meth:`open`)."""
        if self._video is None:
            raise RuntimeError("no video is open")
        v, self._video = self._video, None
        return v.finish()

    def close(self) -> None:
        """Release the GL context and drop an unfinished file."""
        if self._video is not None:
            self._video.abort()
            self._video = None
        self.renderer.close()
