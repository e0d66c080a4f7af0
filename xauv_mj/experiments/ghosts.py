"""Comparison videos: several plants' logs of one task in one scene, the MuJoCo plant solid, the others ghosts.

Every vehicle is posed from its episode log (no physics runs here): the solid one in the scene's
own ``MjData``, each ghost in a scratch ``MjData`` of the same model whose hull and fin geoms are
added to the ``MjvScene`` with ``mjv_addGeoms`` and recoloured translucent. The model is the
free (6-DOF) variant of ``models/scene.xml`` so that any plant's pose fits it: the paper and planar
plants log x, depth and pitch, the 6-DOF plant adds lateral position, roll and heading
(:mod:`xauv_mj.experiments.logs`). Frames show the desired path, every plant's trail in its colour,
a text overlay (time, each plant's error) and an inset of the error curves up to now.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import mujoco
import numpy as np

from xauv_mj.experiments import progress
from xauv_mj.experiments.palette import plant_colour
from xauv_mj.experiments.render import SceneRenderer, VideoFile, VideoOptions, world_point
from xauv_mj.vehicle import frames
from xauv_mj.vehicle.physics import FIN_NAMES, build_spec

MUJOCO_PLANTS = ("mujoco", "mujoco-6dof")  # plants whose vehicle is a MuJoCo body: one of them is solid
# Each plant's colour (xauv_mj/experiments/palette.py) is its trail, its ghost and its curve in the
# inset; the solid vehicle keeps the model's yellow hull, the desired path is green (render.py).
GHOST_ALPHA = 0.45  # opacity of a ghost hull: the solid vehicle and the water show through it
_GHOST_EMISSION = 0.35  # ghosts glow a little so they read against the dark water
_REFERENCE_RGBA = (0.2, 1.0, 0.3, 1.0)  # desired path: green, as in every video of the project
_REFERENCE_WINDOW = 12.0  # (Seconds) of the desired path drawn either side of now by the follow camera
_REFERENCE_POINTS = 200  # the whole desired path of the side view in this many points (4 px apart)
_TRAIL_POINTS = 150  # points of each trail at most (the side view: one every metre of 150 m, 4 px)
_HULL_HALF_LENGTH = 0.9  # (Meters) half the vehicle's length with the propeller: room kept around each
_FOLLOW_MIN_DISTANCE = 5.5  # (Meters) the follow camera's nearest distance, as render.py's follow camera
_FRAME_MARGIN = 1.1  # the follow camera's view is this much wider than the vehicles' spread
_TEXT_LINE = 34  # (pixels) a line of the text panel at the context's 150 % font (render.py)
_TEXT_MARGIN = 16  # (pixels) between the text panel and the highest vehicle
_ZOOM_RATE = 0.15  # fraction of the way to the wanted distance the follow camera moves per frame
CAMERAS = ("follow", "side")
_STAFF_Y = 0.8  # (Meters) world y of the depth staffs of models/scene.xml
_DEPTH_LABELS = (5.0, 10.0, 15.0, 20.0, 25.0)  # (Meters) depths labelled beside the staffs
_LABEL_CLEARANCE = 0.08  # fraction of the frame's height kept free between a depth label and the text


def solid_plant(plants: Sequence[str]) -> str:
    """The plant drawn solid: the first MuJoCo plant of ``plants``, else the first plant."""
    return next((p for p in plants if p in MUJOCO_PLANTS), plants[0])


def _column(log: Mapping[str, np.ndarray], name: str, n: int) -> np.ndarray:
    return np.asarray(log[name], dtype=float) if name in log else np.zeros(n)


def world_positions(log: Mapping[str, np.ndarray]) -> np.ndarray:
    """(N, 3) MuJoCo world positions of the hull origin (the centre of buoyancy) of every log row."""
    n = len(log["t"])
    paper = np.stack([np.asarray(log["x"]), _column(log, "y", n), np.asarray(log["z"])], axis=1)
    return np.array([frames.paper_to_world_position(p) for p in paper])


def _check_logs(logs: Mapping[str, Mapping[str, np.ndarray]]) -> None:
    if not logs:
        raise ValueError("a comparison video needs at least one plant's log")
    for plant, log in logs.items():
        missing = [c for c in ("t", "x", "z", "theta", "x_d", "z_d", "error", "fins") if c not in log]
        if missing:
            raise ValueError(f"the log of plant {plant!r} lacks column(s) {missing}")
        if len(log["t"]) < 1:
            raise ValueError(f"the log of plant {plant!r} is empty")


class LoggedPose:
    """Poses a free-variant ``MjData`` from one log's rows: hull position and attitude, fin angles."""

    def __init__(self, model: mujoco.MjModel, log: Mapping[str, np.ndarray]):
        n = len(log["t"])
        self.positions = world_positions(log)
        self._attitude = np.stack(
            [_column(log, "roll", n), np.asarray(log["theta"], float), _column(log, "yaw", n)], axis=1
        )
        self._fins = np.asarray(log["fins"], dtype=float)
        root = model.joint("root")
        self._root = int(root.qposadr[0])
        self._fin_adr = [int(model.joint(name).qposadr[0]) for name in FIN_NAMES]

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData, k: int) -> None:
        """Pose ``data`` as row ``k`` of the log (positions of bodies and geoms, no dynamics)."""
        data.qpos[self._root : self._root + 3] = self.positions[k]
        data.qpos[self._root + 3 : self._root + 7] = frames.quat_from_paper_euler(*self._attitude[k])
        fins = self._fins[k]
        for adr, angle in zip(self._fin_adr, fins):
            data.qpos[adr] = angle if math.isfinite(angle) else 0.0
        mujoco.mj_kinematics(model, data)


def frame_rows(times: np.ndarray, options: VideoOptions, duration: float) -> np.ndarray:
    """The log row shown in each frame: the last row at or before the frame's time."""
    t_frames = np.arange(options.frame_count(duration)) * options.frame_interval
    return np.clip(np.searchsorted(times, t_frames + 1e-9, side="right") - 1, 0, len(times) - 1)


class ComparisonVideo:
    """Frames of several plants' logs of one task: the solid vehicle, ghosts, trails, overlay and inset.

    Parameters
    ----------
    logs : plant name -> episode log (``t``, ``x``, ``z``, ``theta``, ``error``, ``fins``; the
        6-DOF plant's ``y``, ``roll``, ``yaw`` are used when present), all on the same time grid.
    options : size, frame rate, speed-up and camera (``'follow'`` or ``'side'``).
    solid : the plant drawn solid (default :func:`solid_plant` of the logs' order).
    title : a line of the text overlay (e.g. the task and controller).
    """

    def __init__(
        self,
        logs: Mapping[str, Mapping[str, np.ndarray]],
        options: VideoOptions = VideoOptions(),
        *,
        solid: str | None = None,
        title: str = "",
    ):
        _check_logs(logs)
        if options.camera not in CAMERAS:
            raise ValueError(f"unknown comparison camera {options.camera!r}; expected one of {list(CAMERAS)}")
        self.plants = list(logs)
        self.solid = solid_plant(self.plants) if solid is None else solid
        if self.solid not in logs:
            raise ValueError(f"solid plant {self.solid!r} has no log; the logs are of {self.plants}")
        self.logs, self.options, self.title = logs, options, title
        self.colours = {p: plant_colour(p, i) for i, p in enumerate(self.plants)}
        self.rgb = {p: rgb for p, (rgb, _) in self.colours.items()}
        self.model = build_spec("free").compile()
        self.data = mujoco.MjData(self.model)
        self._scratch = mujoco.MjData(self.model)
        self._opt = mujoco.MjvOption()
        self._pert = mujoco.MjvPerturb()
        self.poses = {p: LoggedPose(self.model, log) for p, log in logs.items()}
        self.times = np.asarray(logs[self.solid]["t"], dtype=float)
        self.duration = min(float(np.asarray(log["t"])[-1]) for log in logs.values())
        self.rows = frame_rows(self.times, options, self.duration)
        extra = len(self.plants) * (_TRAIL_POINTS + 2 * self.model.ngeom) + 200
        self.renderer = SceneRenderer(
            self.model, self.data, options.width, options.height, "follow", extra, options.samples
        )
        self._distance = _FOLLOW_MIN_DISTANCE
        # the vehicles are framed in the frame's height below the text panel (its lines and a margin)
        panel = len(self._overlay(0)[0].split("\n")) * _TEXT_LINE + _TEXT_MARGIN
        self.view_fraction = max(0.3, 1.0 - panel / options.height)
        self._figure = _error_figure(self.plants, self.rgb, self.duration)
        self._side = self._side_view() if options.camera == "side" else None
        if self._side is not None:
            # The water's fog (models/scene.xml, 4-40 m) would hide a run seen from a hundred metres.
            self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_FOG] = 0

    @property
    def ghosts(self) -> list[str]:
        return [p for p in self.plants if p != self.solid]

    def _side_view(self) -> tuple[np.ndarray, float]:
        """(look-at point, distance) of a fixed camera that holds every plant's whole path and the reference."""
        pts = np.concatenate([pose.positions for pose in self.poses.values()] + [self._reference(None)])
        centre, distance = self._fit(pts, minimum=_FOLLOW_MIN_DISTANCE)
        return self._lifted(centre, distance), distance

    def _fit(self, points: np.ndarray, minimum: float) -> tuple[np.ndarray, float]:
        """(the points' centre, distance) at which a camera from starboard holds ``points`` with
        margin in the lower ``view_fraction`` of the frame, below the text and the inset, once
        it looks at the centre :meth:`_lifted`."""
        lo, hi = points.min(axis=0), points.max(axis=0)
        centre = 0.5 * (lo + hi)
        half_x = 0.5 * (hi[0] - lo[0]) + _HULL_HALF_LENGTH
        half_z = 0.5 * (hi[2] - lo[2]) + _HULL_HALF_LENGTH
        tan_v = math.tan(math.radians(0.5 * float(self.model.vis.global_.fovy)))
        aspect = self.options.width / self.options.height
        needed = _FRAME_MARGIN * max(half_z / (self.view_fraction * tan_v), half_x / (tan_v * aspect))
        # A vehicle off the plane toward the camera is nearer than the look-at point: step back by it.
        distance = max(minimum, needed + 0.5 * (hi[1] - lo[1]))
        return centre, distance

    def _lifted(self, centre: np.ndarray, distance: float) -> np.ndarray:
        """The look-at point above ``centre`` that puts it in the middle of the frame's lower part
        (below the text and the inset) seen from ``distance``."""
        tan_v = math.tan(math.radians(0.5 * float(self.model.vis.global_.fovy)))
        return centre + np.array([0.0, 0.0, (1.0 - self.view_fraction) * distance * tan_v])

    def _reference(self, k: int | None) -> np.ndarray:
        """World points of the desired path: all of it (k None) or its rows within the window of row k."""
        log = self.logs[self.solid]
        t, x_d, z_d = (np.asarray(log[c], float) for c in ("t", "x_d", "z_d"))
        if k is None:
            idx = np.linspace(0, len(t) - 1, min(len(t), _REFERENCE_POINTS)).astype(int)
        else:
            lo, hi = np.searchsorted(t, [t[k] - _REFERENCE_WINDOW, t[k] + _REFERENCE_WINDOW])
            idx = np.arange(lo, max(hi, lo + 1), max(1, (hi - lo) // (_REFERENCE_POINTS // 4)))
        return np.array([world_point(x_d[i], 0.0, z_d[i]) for i in idx]).reshape(-1, 3)

    def _aim(self, k: int) -> tuple[float, float]:
        """Aim the camera for row ``k``; returns the span of world x in view (lowest, highest)."""
        if self._side is not None:
            centre, distance = self._side
        else:
            log = self.logs[self.solid]
            pts = [pose.positions[k] for pose in self.poses.values()]
            # The reference point of now stays in view as well.
            pts.append(world_point(float(log["x_d"][k]), 0.0, float(log["z_d"][k])))
            centre, wanted = self._fit(np.array(pts), _FOLLOW_MIN_DISTANCE)
            # Zoom out at once (no vehicle leaves the view), back in gradually (no jump between frames).
            if wanted >= self._distance:
                self._distance = wanted
            else:
                self._distance += _ZOOM_RATE * (wanted - self._distance)
            distance = self._distance
            # lifted for the distance flown, not the one wanted: while the camera zooms back in a
            # vehicle would otherwise drift up under the text panel
            centre = self._lifted(centre, distance)
        self.renderer.look_at(centre, distance)
        tan_v = math.tan(math.radians(0.5 * float(self.model.vis.global_.fovy)))
        # At the look-at plane, with room for the parts of a trail nearer the camera (wider there).
        half = 1.5 * distance * tan_v * self.options.width / self.options.height
        return float(centre[0] - half), float(centre[0] + half)

    def _decorator(self, k: int, ghosts: bool, labels: bool):
        def decorate(scene: mujoco.MjvScene) -> None:
            for plant in self.ghosts if ghosts else ():
                self.poses[plant].apply(self.model, self._scratch, k)
                first = scene.ngeom
                mujoco.mjv_addGeoms(
                    self.model, self._scratch, self._opt, self._pert, mujoco.mjtCatBit.mjCAT_DYNAMIC, scene
                )
                rgba = (*self.rgb[plant], GHOST_ALPHA)
                for i in range(first, scene.ngeom):
                    scene.geoms[i].rgba[:] = rgba
                    scene.geoms[i].emission = _GHOST_EMISSION
            if labels:
                self._add_depth_labels(scene)

        return decorate

    def _add_depth_labels(self, scene: mujoco.MjvScene) -> None:
        """Label every 5 m of depth beside the depth staffs (models/scene.xml), at the left of the view."""
        cam = scene.camera[0]
        # Where the camera's axis meets the staffs' plane, and the half height and width seen there.
        reach = (_STAFF_Y - cam.pos[1]) / max(cam.forward[1], 1e-6)
        lookat = np.asarray(cam.pos) + reach * np.asarray(cam.forward)
        half_height = (_STAFF_Y - cam.pos[1]) * math.tan(
            math.radians(0.5 * float(self.model.vis.global_.fovy))
        )
        half_width = half_height * self.options.width / self.options.height
        # below the text and the inset, a label's height clear of the text panel's last line
        top = lookat[2] + half_height * (2.0 * (self.view_fraction - _LABEL_CLEARANCE) - 1.0)
        for depth in _DEPTH_LABELS:
            if scene.ngeom >= scene.maxgeom:
                return
            if -depth > top:
                continue
            g = scene.geoms[scene.ngeom]
            pos = np.array([lookat[0] - 0.8 * half_width, _STAFF_Y, -depth])
            mujoco.mjv_initGeom(
                g, mujoco.mjtGeom.mjGEOM_LABEL, np.zeros(3), pos, np.eye(3).ravel(), np.ones(4, np.float32)
            )
            g.label = f"{depth:g} m"
            g.category = mujoco.mjtCatBit.mjCAT_DECOR
            scene.ngeom += 1

    def _trails(self, frame: int, x_span: tuple[float, float]) -> list[tuple[np.ndarray, Sequence[float]]]:
        """Each plant's path up to this frame, the part within ``x_span`` (world x), at most
        :data:`_TRAIL_POINTS` points: a trail out of view would cost a frame its line geoms for nothing."""
        rows = self.rows[: frame + 1]
        out = []
        for p in self.plants:
            pos = self.poses[p].positions
            seen = rows[(pos[rows, 0] >= x_span[0]) & (pos[rows, 0] <= x_span[1])]
            seen = seen[:: max(1, math.ceil(len(seen) / _TRAIL_POINTS))]
            if not len(seen) or seen[-1] != self.rows[frame]:
                seen = np.append(seen, self.rows[frame])  # the trail ends at the vehicle
            out.append((pos[seen], (*self.rgb[p], 1.0)))
        return out

    def _overlay(self, k: int) -> tuple[str, str]:
        left = ["time"]
        right = [f"{self.times[k]:6.2f} s"]
        for p in self.plants:
            role = "solid" if p == self.solid else f"ghost, {self.colours[p][1]}"
            left.append(f"{p} ({role})")
            right.append(f"{100.0 * float(self.logs[p]['error'][k]):7.1f} cm")
        if self.title:
            left.append(self.title)
            right.append("")
        # The inset has no room for axis labels at the context's font; its axes are named here.
        left.append("inset: log10 error (m) vs t (s)")
        right.append("")
        return "\n".join(left), "\n".join(right)

    def render_frame(self, frame: int, *, ghosts: bool = True, decor: bool = True) -> np.ndarray:
        """Frame ``frame`` of the video (H, W, 3) uint8; without ``ghosts`` or ``decor`` (lines, text,
        inset) the solid vehicle alone, which tests compare against."""
        k = int(self.rows[frame])
        self.poses[self.solid].apply(self.model, self.data, k)
        x_span = self._aim(k)
        lines = [(self._reference(None if self._side is not None else k), _REFERENCE_RGBA)]
        lines += self._trails(frame, x_span)
        _update_error_figure(self._figure, self.logs, self.plants, k)
        return self.renderer.render(
            lines if decor else (),
            overlay=self._overlay(k) if decor else None,
            decorate=self._decorator(k, ghosts, decor),
            figure=(self._figure_rect(), self._figure) if decor else None,
        )

    def _figure_rect(self) -> mujoco.MjrRect:
        w, h = self.options.width, self.options.height
        fw, fh = int(w * _FIGURE_SIZE[0]), int(h * _FIGURE_SIZE[1])
        return mujoco.MjrRect(w - fw - 4, h - fh - 4, fw, fh)  # the top-right corner

    def project(self, point: Sequence[float]) -> tuple[float, float]:
        """(column, row) pixel of world ``point`` in the last rendered frame (row 0 at the top)."""
        cam = self.renderer.scene.camera[0]
        fwd, up = np.asarray(cam.forward, float), np.asarray(cam.up, float)
        right = np.cross(fwd, up)
        rel = np.asarray(point, float) - np.asarray(cam.pos, float)
        depth = float(rel @ fwd)
        xs, ys = cam.frustum_near * float(rel @ right) / depth, cam.frustum_near * float(rel @ up) / depth
        height = cam.frustum_top - cam.frustum_bottom
        width = height * self.options.width / self.options.height
        col = (0.5 + (xs - cam.frustum_center) / width) * self.options.width
        row = (0.5 - (ys - 0.5 * (cam.frustum_top + cam.frustum_bottom)) / height) * self.options.height
        return col, row

    @property
    def frame_count(self) -> int:
        return len(self.rows)

    def write(self, path: str | os.PathLike) -> Path:
        """Render every frame into the MP4 at ``path`` (ValueError naming it if it cannot be written)."""
        o = self.options
        video = VideoFile(path, o.width, o.height, o.fps, o.crf)
        bar = progress.bar(self.frame_count, Path(path).name, "frame")
        try:
            for i in range(self.frame_count):
                video.add(self.render_frame(i))
                bar.update()
        except BaseException:
            video.abort()
            raise
        finally:
            bar.close()
        return video.finish()

    def close(self) -> None:
        self.renderer.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _error_figure(plants: Sequence[str], rgb: Mapping[str, Sequence[float]], duration: float):
    """A MuJoCo 2D figure of log10 of each plant's position error against time, with a legend."""
    fig = mujoco.MjvFigure()
    mujoco.mjv_defaultFigure(fig)
    # No title or axis label: at the context's font they would take most of the inset's height.
    fig.yformat = "%.0f"
    fig.figurergba[:] = (0.0, 0.0, 0.0, 0.55)
    fig.panergba[:] = (0.0, 0.0, 0.0, 0.3)
    fig.flg_legend = 1
    fig.flg_extend = 0
    fig.range[0] = (0.0, max(duration, 1e-3))
    fig.range[1] = (-3.0, 1.0)  # log10 of the error in metres: 1 mm to 10 m
    fig.gridsize[:] = (3, 5)  # three time ticks (their labels run together with more), every decade of error
    fig.xformat = "%.0f"
    for i, p in enumerate(plants):
        fig.linename[i] = p
        fig.linergb[i] = rgb[p]
    return fig


_FIGURE_SIZE = (0.4, 0.45)  # the inset's width and height as fractions of the frame
_FIGURE_POINTS = 1000  # MuJoCo figures hold mjMAXLINEPNT (1001) points per line


def _update_error_figure(fig, logs: Mapping[str, Mapping[str, np.ndarray]], plants: Sequence[str], k: int):
    """Fill ``fig``'s lines with the plants' log10 errors (m) up to row ``k``."""
    for i, p in enumerate(plants):
        t = np.asarray(logs[p]["t"], float)[: k + 1]
        e = np.asarray(logs[p]["error"], float)[: k + 1]
        idx = np.arange(0, len(t), max(1, math.ceil(len(t) / _FIGURE_POINTS)))
        y = np.log10(np.maximum(e[idx], 1e-3))
        fig.linedata[i, 0 : 2 * len(idx) : 2] = t[idx]
        fig.linedata[i, 1 : 2 * len(idx) : 2] = y
        fig.linepnt[i] = len(idx)


def render_comparison(
    logs: Mapping[str, Mapping[str, np.ndarray]],
    path: str | os.PathLike,
    options: VideoOptions = VideoOptions(),
    *,
    solid: str | None = None,
    title: str = "",
) -> Path:
    """Write the comparison MP4 of ``logs`` at ``path``: see :class:`ComparisonVideo`."""
    with ComparisonVideo(logs, options, solid=solid, title=title) as video:
        return video.write(path)
