"""`xauv compare` and its ghost video: bad input, the largest gap, ghost poses in rendered frames, the MP4."""

import math

import mujoco
import numpy as np
import pytest

from xauv_mj import cli
from xauv_mj.experiments import compare, ghosts, render
from xauv_mj.experiments.episode import Episode

# pixels: the text panel takes the frame's upper half, the follow camera frames the vehicles below
# it from 6.5 m, where the hull and propeller span ~74 px (58 px/m)
_SIZE = dict(width=320, height=300)


def _log(n=3, dt=0.02, x=0.0, z=10.0, theta=0.0, **extra):
    """A synthetic episode log: the vehicle still at (x, depth z, pitch theta) on a straight reference."""
    t = np.arange(n) * dt
    log = {
        "t": t,
        "x": np.full(n, x),
        "z": np.full(n, z),
        "theta": np.full(n, theta),
        "x_d": t,
        "z_d": np.full(n, 10.0),
        "error": np.full(n, 0.05),
        "fins": np.zeros((n, 4)),
    }
    log.update({k: np.full(n, v) for k, v in extra.items()})
    return log


def _mask(video, frame=0):
    """Pixels the ghosts change: the frame with ghosts against the same frame without them."""
    with_ghosts = video.render_frame(frame, decor=False).astype(int)
    without = video.render_frame(frame, ghosts=False, decor=False).astype(int)
    return np.abs(with_ghosts - without).sum(axis=2) > 40, with_ghosts - without


def _hull_centre(video, plant, k=0):
    data = mujoco.MjData(video.model)
    video.poses[plant].apply(video.model, data, k)
    return data.geom_xpos[video.model.geom("hull").id].copy()


def _check(task, plants):
    """The comparison's episodes of ``task`` on ``plants``, checked as compare() checks them."""
    return compare.check_episodes([Episode(task, plant) for plant in plants])


# ------------------------------------------------------------------------------------------------
# Bad input.


@pytest.mark.parametrize(
    "task, plants, named",
    [
        ("case5", ["mujoco", "submarine"], "submarine"),
        ("case5", ["paper"], "at least two"),
        ("case5", ["paper", "paper"], "paper"),
        ("cross_current", ["mujoco", "paper"], "cross_current"),
    ],
)
def test_bad_plants_or_task_are_value_errors_naming_them(task, plants, named):
    with pytest.raises(ValueError, match=named):
        _check(task, plants)


def test_a_task_missing_from_one_plant_names_that_plant(monkeypatch):
    from xauv_mj import tasks

    # A task on the 6-DOF plant only (as the currents' cross_current will be).
    suite = dict(tasks.plant_module("mujoco-6dof").SUITE)
    suite["only_6dof"] = suite["nominal"]
    monkeypatch.setattr(tasks.plant_module("mujoco-6dof"), "SUITE", suite)
    monkeypatch.setattr(tasks, "TASK_NAMES", (*tasks.TASK_NAMES, "only_6dof"))
    with pytest.raises(ValueError, match=r"'only_6dof' is not offered by plant 'paper'"):
        _check("only_6dof", ["mujoco-6dof", "paper"])


def test_episodes_that_differ_in_more_than_their_plant_are_refused():
    with pytest.raises(ValueError, match="differ only in their plant"):
        compare.check_episodes([Episode("case5", "mujoco"), Episode("case5", "paper", seed=1)])


@pytest.mark.parametrize(
    "argv",
    [
        ["compare", "nominal", "--plants", "mujoco,warp-drive"],
        ["compare", "nominal", "--plants", "mujoco"],
        ["compare", "cross_current", "--plants", "mujoco,paper"],
        ["compare", "nominal", "--controller", "lqr"],
        ["compare", "nominal", "--video", "--camera", "chase"],
    ],
)
def test_cli_bad_input_exits_2_naming_it(argv, tmp_path, capsys):
    assert cli.main([*argv, "--out", str(tmp_path), "--duration", "0.1", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert any(word in err for word in ("warp-drive", "at least two", "cross_current", "lqr", "chase"))


# ------------------------------------------------------------------------------------------------
# Statistics.


def test_largest_gap_is_the_farthest_pair_at_its_time():
    a = _log(n=5)
    b = _log(n=5)
    b["x"] = np.array([0.0, 0.5, 2.0, 0.5, 0.0])  # 2 m ahead of a at t = 0.04 s
    c = _log(n=5, y=-0.5)  # 0.5 m to port of a the whole time
    gap = compare.largest_gap({"mujoco": a, "paper": b, "mujoco-6dof": c})
    assert gap.plants == ("paper", "mujoco-6dof")
    assert gap.distance == pytest.approx(math.hypot(2.0, 0.5), abs=1e-12)  # exact arithmetic
    assert gap.time == pytest.approx(0.04, abs=1e-12)


def test_compare_runs_every_plant_and_writes_logs_figures_and_video(tmp_path):
    options = render.VideoOptions(width=64, height=48, fps=4.0, speedup=1.0, camera="follow")
    episodes = [Episode("nominal", plant, "proposed", duration=1.0) for plant in ("mujoco", "paper")]
    res = compare.compare(episodes, out_dir=tmp_path, video=options)
    assert set(res.logs) == {"mujoco", "paper"}
    assert all(log.n_steps == 51 for log in res.logs.values())  # 1 s at 0.02 s and the start
    assert res.flown == {"mujoco": "proposed", "paper": "proposed"}
    names = [f.rsplit("/", 1)[-1] for f in res.files]
    assert any(n.endswith("_plants.png") for n in names) and any(n.endswith(".mp4") for n in names)
    frames = render.read_video(next(f for f in res.files if f.endswith(".mp4")))
    assert frames.shape == (options.frame_count(1.0), 48, 64, 3)  # 1 s at 4 frames per simulated s: 5
    # The two plants start at the same state and part by millimetres in one second (their models differ).
    assert 0.0 < res.gap.distance < 0.05
    text = compare.report(res)
    assert "largest gap" in text and "mujoco" in text and "paper" in text


# ------------------------------------------------------------------------------------------------
# The video.


def test_ghost_in_the_frame_sits_at_its_logged_pose():
    logs = {"mujoco": _log(x=0.0, z=10.0), "paper": _log(x=2.2, z=10.6, theta=0.15)}  # clear of the solid
    with ghosts.ComparisonVideo(logs, render.VideoOptions(**_SIZE)) as video:
        mask, diff = _mask(video)
        rows, cols = np.nonzero(mask)
        assert mask.sum() > 300  # the whole ghost hull, not a few noisy pixels
        col, row = video.project(_hull_centre(video, "paper"))
        # The silhouette's centroid against the projected centre of the hull mesh, at 58 px/m: the
        # fins, the propeller and the tapering tail pull the centroid aft by about 9 cm (5 px) at
        # every pose tried (pitch -0.2..0.15 rad), hence 7 px along the hull; across it 1.1 px at most.
        assert abs(cols.mean() - col) < 7.0 and abs(rows.mean() - row) < 2.0
        # The changed pixels turn toward the ghost's colour (magenta: more red and blue, less green).
        mean = diff[mask].mean(axis=0)
        assert mean[0] > 0 and mean[2] > 0 and mean[1] < mean[0]


def test_identical_plants_ghost_coincides_with_the_solid_vehicle():
    log = _log(x=0.5, z=10.2, theta=-0.1)
    with ghosts.ComparisonVideo({"mujoco": log, "paper": dict(log)}, render.VideoOptions(**_SIZE)) as video:
        ghost, _ = _mask(video)
        video.render_frame(0, ghosts=False, decor=False)
        seg = video.renderer.render(segmentation=True)
        vehicle = [video.model.geom(n).id for n in ("hull", "fin1", "fin2", "fin3", "fin4")]
        solid = np.isin(seg, vehicle)
        assert solid.sum() > 300
        overlap = (ghost & solid).sum() / (ghost | solid).sum()
        # The ghost is drawn over the solid hull: the same pixels up to its antialiased rim.
        assert overlap > 0.8
        gr, gc = np.nonzero(ghost)
        sr, sc = np.nonzero(solid)
        assert abs(gc.mean() - sc.mean()) < 1.0 and abs(gr.mean() - sr.mean()) < 1.0


def test_follow_camera_zooms_out_to_keep_parted_vehicles_in_view():
    logs = {"mujoco": _log(x=0.0, z=10.0), "mujoco-6dof": _log(x=3.0, z=16.0, y=0.0)}
    with ghosts.ComparisonVideo(logs, render.VideoOptions(**_SIZE)) as video:
        video.render_frame(0, decor=False)
        w, h = _SIZE["width"], _SIZE["height"]
        for plant in logs:
            col, row = video.project(_hull_centre(video, plant))
            assert 0.05 * w < col < 0.95 * w and 0.05 * h < row < 0.95 * h
        far = video.renderer.scene.camera[0].pos.copy()
    near_logs = {"mujoco": _log(x=0.0, z=10.0), "mujoco-6dof": _log(x=0.0, z=10.0)}
    with ghosts.ComparisonVideo(near_logs, render.VideoOptions(**_SIZE)) as video:
        video.render_frame(0, decor=False)
        near = video.renderer.scene.camera[0].pos.copy()
    # 6 m apart in depth: the camera backs off to starboard (world -y) by metres.
    assert far[1] < near[1] - 3.0


def test_comparison_mp4_decodes_with_the_expected_frame_count(tmp_path):
    n = 101  # 2 s of log at 0.02 s
    logs = {"mujoco": _log(n=n), "paper": _log(n=n, x=0.5)}
    options = render.VideoOptions(width=96, height=64, fps=10.0, speedup=2.0, camera="side")
    path = ghosts.render_comparison(logs, tmp_path / "c.mp4", options, title="test")
    frames = render.read_video(path)
    assert frames.shape == (options.frame_count(2.0), 64, 96, 3) == (11, 64, 96, 3)  # every 0.2 s of 2 s
    assert frames.std() > 5.0  # not a blank video


def test_bad_logs_or_camera_are_value_errors():
    with pytest.raises(ValueError, match="lacks column"):
        ghosts.ComparisonVideo({"mujoco": {"t": np.zeros(1)}}, render.VideoOptions(**_SIZE))
    with pytest.raises(ValueError, match="chase"):
        ghosts.ComparisonVideo({"mujoco": _log()}, render.VideoOptions(camera="chase", **_SIZE))
    with pytest.raises(ValueError, match="solid plant 'paper'"):
        ghosts.ComparisonVideo({"mujoco": _log()}, render.VideoOptions(**_SIZE), solid="paper")


def test_a_6dof_ghost_takes_its_heading_from_the_log():
    # Seen from starboard, a hull turned 90 deg in heading shows its round section, not its length.
    def width(yaw):
        logs = {"mujoco": _log(x=-2.5), "mujoco-6dof": _log(x=1.0, y=0.0, roll=0.0, yaw=yaw)}
        with ghosts.ComparisonVideo(logs, render.VideoOptions(**_SIZE)) as video:
            mask, _ = _mask(video)
        cols = np.flatnonzero(mask.any(axis=0))
        return cols.max() - cols.min()

    # Side on: 1.6 m of hull and propeller (74 px here). End on: the fins' span and the hull's
    # length seen in perspective, 25 px. A heading the ghost ignored would give equal widths.
    along, across = width(0.0), width(math.pi / 2)
    assert along > 60 and across < 0.5 * along


def test_a_plant_that_diverges_is_compared_up_to_its_divergence(tmp_path, monkeypatch):
    from xauv_mj.errors import DivergenceError
    from xauv_mj.experiments import simulate
    from xauv_mj.vehicle.paper_physics import PaperPhysics

    real_run_episode = simulate.run_episode

    def diverge(env, k, row):
        if k == 25:
            raise DivergenceError("test: the state left the finite numbers")

    def run_episode(env, policy, **kwargs):
        if isinstance(env.physics, PaperPhysics):
            # The paper plant "diverges" at 0.5 s: the executor keeps the rows it had in a .partial.npz.
            kwargs["on_step"] = diverge
        return real_run_episode(env, policy, **kwargs)

    monkeypatch.setattr(simulate, "run_episode", run_episode)
    options = render.VideoOptions(width=64, height=48, fps=4.0, speedup=1.0)
    episodes = [Episode("nominal", plant, "proposed", duration=1.0) for plant in ("mujoco", "paper")]
    res = compare.compare(episodes, out_dir=tmp_path, video=options)
    assert res.logs["paper"].n_steps == 26 and res.logs["mujoco"].n_steps == 51
    assert str(tmp_path / f"{episodes[1].name}.partial.npz") in res.files
    assert "diverged at t = 0.50 s" in res.diverged["paper"]
    assert "paper diverged at t = 0.50 s" in compare.report(res)
    assert res.gap.time <= 0.5 + 1e-9  # over the rows both plants have (k dt rounds)
    video = next(f for f in res.files if f.endswith(".mp4"))
    assert len(render.read_video(video)) == options.frame_count(0.5)  # 0, 0.25, 0.5 s


def _text_bottom(video, frame=0) -> int:
    """The lowest pixel row of the text panel: light pixels the decoration adds in the left part
    of the frame's upper part (the depth labels and lines lie lower or are not light)."""
    full = video.render_frame(frame, ghosts=False).astype(int)
    bare = video.render_frame(frame, ghosts=False, decor=False).astype(int)
    text = (np.abs(full - bare).sum(axis=2) > 40) & (full.min(axis=2) > 150)
    h, w = text.shape
    return int(np.nonzero(text[: int(0.6 * h), : int(0.45 * w)].any(axis=1))[0].max())


def test_a_vehicle_at_the_top_of_the_view_sits_below_the_text_panel():
    # A small frame, where the panel takes more than half the height: the ghost 3 m above the solid.
    logs = {"mujoco": _log(x=1.5, z=10.0), "paper": _log(x=-1.5, z=7.0)}
    with ghosts.ComparisonVideo(logs, render.VideoOptions(width=320, height=240)) as video:
        ghost, _ = _mask(video)
        top = int(np.nonzero(ghost.any(axis=1))[0].min())
        assert top > _text_bottom(video)  # 168 against 130 here


@pytest.mark.parametrize("depth", [11.0, 12.0, 13.0])
def test_depth_labels_stay_clear_of_the_text_panel(depth):
    logs = {"mujoco": _log(x=1.5, z=depth), "paper": _log(x=-1.5, z=depth + 0.5)}
    with ghosts.ComparisonVideo(logs, render.VideoOptions(width=320, height=240)) as video:
        bottom = _text_bottom(video)
        video.render_frame(0)  # the labels are in the scene of a decorated frame
        scene = video.renderer.scene
        rows = [
            video.project(scene.geoms[i].pos)[1]
            for i in range(scene.ngeom)
            if scene.geoms[i].type == mujoco.mjtGeom.mjGEOM_LABEL
        ]
        # A label's text rises about a line (16 px at 320x240) above its anchor.
        assert rows and min(rows) > bottom + 16


def test_the_inset_has_three_whole_second_time_ticks():
    with ghosts.ComparisonVideo({"mujoco": _log(), "paper": _log()}, render.VideoOptions(**_SIZE)) as video:
        figure = video._figure
        assert tuple(figure.gridsize) == (3, 5) and figure.xformat == "%.0f"  # "0 75 150", not "100150"


def test_plots_and_videos_give_a_plant_one_colour(tmp_path, monkeypatch):
    from xauv_mj.experiments import palette
    from xauv_mj.experiments.reproduction import figures

    seen = {}
    monkeypatch.setattr(
        figures, "trajectories", lambda path, logs, colours, title: seen.update(colours) or str(path)
    )
    monkeypatch.setattr(figures, "plant_overlay", lambda path, logs, title: str(path))
    logs = {"mujoco": _log(), "mujoco-6dof": _log(y=0.0, roll=0.0, yaw=0.0), "paper": _log()}
    compare._figures(logs, tmp_path, "x", "t")
    with ghosts.ComparisonVideo(logs, render.VideoOptions(**_SIZE)) as video:
        for plant in logs:
            assert seen[plant] == video.rgb[plant] == palette.PLANT_COLOURS[plant][0]


def test_writing_the_video_reports_its_frames_when_stderr_is_a_file(tmp_path, capsys):
    options = render.VideoOptions(width=64, height=48, fps=10.0, speedup=1.0)
    logs = {"mujoco": _log(n=51), "paper": _log(n=51)}  # 1 s: 11 frames at 10 per second
    with ghosts.ComparisonVideo(logs, options) as video:
        video.write(tmp_path / "ghosts.mp4")
    assert "ghosts.mp4: 11/11 frame" in capsys.readouterr().err
