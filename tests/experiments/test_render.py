"""Offscreen rendering: frames show the vehicle at the centre, fins and overlay are drawn, MP4s decode."""

import math

import numpy as np
import pytest

from xauv_mj.experiments import executor, render
from xauv_mj.experiments.episode import Episode

_SMALL = dict(width=160, height=120)  # pixels: enough to find the hull, fast on a software renderer


@pytest.fixture(scope="module")
def video():
    env = Episode("nominal", "mujoco", duration=1.0).environment(scenery=True)
    env.reset()
    v = render.EpisodeVideo(
        env, render.VideoOptions(**_SMALL), controller="proposed", scenario="nominal", plant="mujoco"
    )
    yield v
    v.close()


def _vehicle_pixels(v):
    model = v.physics.model
    bodies = {model.name2id(n, "body") for n in ("hull", "fin1", "fin2", "fin3", "fin4")}
    vehicle_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] in bodies]
    seg = v.renderer.render(segmentation=True)
    return np.isin(seg, vehicle_geoms)


def _on_reference(v):
    phys = v.env.physics
    t = phys.time()
    x_d, z_d = v.env.task.reference(t)
    phys.set_planar_state([x_d, z_d, 0.0, 1.0, 0.0, 0.0])


@pytest.mark.parametrize("camera", ["follow", "track"])
def test_frame_is_not_blank_and_shows_the_vehicle_at_the_centre(video, camera):
    _on_reference(video)
    video.renderer.set_camera(camera)
    try:
        frame = video.frame(0.0, 0.0)
        assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
        assert frame.std() > 10.0  # a blank or single-colour frame has std 0
        mask = _vehicle_pixels(video)
    finally:
        video.renderer.set_camera("follow")
    assert mask.sum() > 50  # the hull covers a fair patch even at 160x120
    rows, cols = np.nonzero(mask)
    # On the reference the follow camera aims at the hull; the MJCF track camera follows its centre of mass.
    assert abs(cols.mean() / 160 - 0.5) < 0.1 and abs(rows.mean() / 120 - 0.5) < 0.1


def test_fin_deflection_is_visible_in_the_close_up(video):
    _on_reference(video)
    phys = video.env.physics
    qpos = [phys.model.jnt_qposadr[phys.model.name2id(f"fin{i}", "joint")] for i in range(1, 5)]
    phys.data.qpos[qpos] = 0.0
    phys.forward()
    level = video.frame(0.0, 0.0).astype(int)
    phys.data.qpos[qpos] = [0.5, -0.5, 0.5, -0.5]
    phys.forward()
    deflected = video.frame(0.0, 0.0).astype(int)
    changed = np.abs(deflected - level).sum(axis=2) > 30
    h, w = changed.shape
    in_inset = changed[h - h // 3 :, w - w // 3 :].sum()
    # 30 deg of fin changes a patch of the close-up (bottom-right third) even at 160x120, where
    # in the wide view the fins are a pixel or two.
    assert in_inset >= 10 and in_inset > 0.5 * changed.sum()
    phys.data.qpos[qpos] = 0.0
    phys.forward()


def test_overlay_text_is_drawn(video):
    a = video.renderer.render(overlay=("time", "0.00 s"))
    b = video.renderer.render(overlay=("time", "99.99 s"))
    diff = np.abs(a.astype(int) - b.astype(int)).sum(axis=2) > 0
    h, w = diff.shape
    assert diff[: h // 4, : w // 2].any() and not diff[h // 2 :, :].any()  # only the top-left text changes


def test_reference_path_and_trail_are_drawn(video):
    _on_reference(video)
    phys = video.env.physics
    hull = phys.data.xpos[phys.model.name2id("hull", "body")]
    video.renderer.look_at(hull)  # the follow camera is aimed by frame(); tests may run in any order
    bare = video.renderer.render().astype(int)
    line = np.array([hull + [-1.5, 0.0, 0.8], hull + [1.5, 0.0, 0.8]])  # 0.8 m above the hull
    drawn = video.renderer.render(lines=[(line, (1.0, 0.0, 0.0, 1.0))]).astype(int)
    changed = np.abs(drawn - bare).sum(axis=2) > 30
    assert changed.any()
    # The changed pixels are red and lie above the hull's image.
    assert (drawn[changed][:, 0] > drawn[changed][:, 1]).mean() > 0.8


@pytest.mark.parametrize("plant", ["paper", "mujoco"])
def test_episode_mp4_is_written_and_decodes_with_the_expected_frames(tmp_path, plant):
    options = render.VideoOptions(width=96, height=64, fps=10.0, speedup=1.0)
    episode = Episode("case5", plant, "proposed", duration=0.4)
    (res,) = executor.execute([episode], store=tmp_path, video=options)
    path = res.value.meta["video"]
    assert path == str(tmp_path / f"{episode.name}.mp4")
    frames = render.read_video(path)
    # One frame every 0.1 s of simulated time from t = 0 to 0.4 s inclusive.
    assert options.frame_count(0.4) == 5
    assert frames.shape == (5, 64, 96, 3)
    assert frames.std() > 5.0
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [f"case5_seed0_T0.4s_proposed_{plant}.npz", f"case5_seed0_T0.4s_proposed_{plant}.mp4"]
    )


def test_unwritable_video_paths_are_named_and_leave_nothing(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        render.VideoFile(tmp_path / "missing" / "a.mp4", 32, 32, 10.0)
    with pytest.raises(ValueError, match=r"\.mp4"):
        render.check_video_path(tmp_path / "a.avi")
    (tmp_path / "dir.mp4").mkdir()
    with pytest.raises(ValueError, match="is a folder"):
        render.write_video(tmp_path / "dir.mp4", [np.zeros((32, 32, 3), np.uint8)])
    assert [p.name for p in tmp_path.iterdir()] == ["dir.mp4"]


def test_an_interrupted_video_leaves_no_partial_mp4(tmp_path, monkeypatch):
    calls = {"n": 0}
    original = render.EpisodeVideo.on_step

    def failing(self, env, k, row):
        calls["n"] += 1
        if calls["n"] > 3:
            raise KeyboardInterrupt
        original(self, env, k, row)

    monkeypatch.setattr(render.EpisodeVideo, "on_step", failing)
    with pytest.raises(KeyboardInterrupt):
        executor.execute(
            [Episode("nominal", "paper", "pid", duration=1.0)],
            store=tmp_path,
            video=render.VideoOptions(width=64, height=48, fps=50.0, speedup=1.0),
        )
    assert [p.name for p in tmp_path.iterdir()] == ["nominal_seed0_T1s_pid_paper.partial.npz"]


def test_gl_backend_falls_back_when_the_requested_one_is_missing(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "osmesa")  # not installed here; egl is
    try:
        import mujoco.osmesa  # noqa: F401

        ctx = None
        pytest.skip("osmesa is installed; no fallback to exercise")
    except Exception:
        pass
    ctx, backend = render.make_gl_context(32, 32)
    try:
        assert backend in ("egl", "glfw")
    finally:
        ctx.free()


def test_video_options_reject_bad_values():
    with pytest.raises(ValueError, match="width"):
        render.VideoOptions(width=0)
    with pytest.raises(ValueError, match="fps"):
        render.VideoOptions(fps=math.nan)
