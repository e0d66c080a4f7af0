"""`xauv view`: the closed loop in MuJoCo's passive viewer, without a display, with a stand-in
viewer, and for real under a virtual X server (Xvfb)."""

import contextlib
import os
import pathlib
import shutil
import struct
import subprocess
import sys
import time

import mujoco
import numpy as np
import pytest

from xauv_mj import cli
from xauv_mj.experiments import viewer
from xauv_mj.experiments.episode import Episode


class _FakeHandle:
    """The parts of mujoco.viewer.Handle that view() uses."""

    def __init__(self, model):
        self.cam = mujoco.MjvCamera()
        self.user_scn = mujoco.MjvScene(model, maxgeom=200)
        self.syncs = 0
        self.closed = False

    @contextlib.contextmanager
    def lock(self):
        yield

    def sync(self):
        self.syncs += 1

    def is_running(self):
        return True

    def close(self):
        self.closed = True


def _launch_fake(store):
    def launch(model, data, **kwargs):
        store.append(_FakeHandle(model))
        return store[-1]

    return launch


@pytest.mark.parametrize("plant", ["mujoco", "paper"])
def test_view_steps_the_closed_loop_and_draws_the_reference(plant):
    handles = []
    episode = Episode("nominal", plant, duration=0.5)
    summary = viewer.view(episode, speed=1000.0, launch=_launch_fake(handles))
    (handle,) = handles
    assert summary.steps == 25 == handle.syncs  # 0.5 s of 0.02 s control steps, one sync each
    assert summary.sim_time == pytest.approx(0.5)
    assert handle.closed
    scn = handle.user_scn
    assert scn.ngeom > 10
    # The path is the paper's sinusoid x_d = t, depth 10 + sin(0.1 t) in the vertical plane y = 0:
    # in MuJoCo's z-up world its points have y = 0 and z = -(10 + sin(0.1 x)).
    for g in scn.geoms[: scn.ngeom]:
        x, y, z = g.pos
        assert y == pytest.approx(0.0, abs=1e-12)
        assert -z == pytest.approx(10.0 + np.sin(0.1 * x), abs=0.02)  # chord midpoint of a 0.5 m segment
    assert handle.cam.trackbodyid >= 0


def test_view_flies_the_trim_schedule_on_request(monkeypatch):
    """--policy trim_schedule reaches the policy: case 4's allocator is then centred on its trim."""
    from xauv_mj.control import registry

    policies, calls = [], []
    build = registry.build

    def keep(plan, env):
        policies.append(build(plan, env))
        return policies[-1]

    monkeypatch.setattr(registry, "build", keep)
    episode = Episode("case4", "mujoco-6dof", "trim_schedule", duration=0.1)
    viewer.view(episode, speed=1000.0, launch=_launch_fake([]))
    (policy,) = policies
    assert policy.plan.policy == "trim_schedule"
    assert policy.trim_references is not None and policy.trim_references.feasible
    monkeypatch.setattr(viewer, "view", lambda *a, **k: calls.append(a) or viewer.ViewSummary(0, 0.0, 0.0))
    assert cli.main(["view", "case4", "--plant", "mujoco-6dof", "--policy", "trim_schedule"]) == 0
    ((shown,),) = calls
    assert (shown.task, shown.plant, shown.policy) == ("case4", "mujoco-6dof", "trim_schedule")


def test_without_a_display_view_exits_2_and_says_why(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert cli.main(["view", "nominal", "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert "no display" in err and "xvfb-run" in err


@pytest.mark.parametrize("speed", ["0", "-1", "nan", "inf"])
def test_bad_speed_is_a_usage_error_naming_it(speed, capsys):
    assert cli.main(["view", "nominal", "--speed", speed]) == 2
    assert "speed" in capsys.readouterr().err


def _read_xwd(path) -> np.ndarray:
    """RGB pixels of an XWD file (Xvfb's -fbdir screen image): header, colormap, then pixels."""
    raw = pathlib.Path(path).read_bytes()
    fields = struct.unpack(">25I", raw[:100])
    header_size, width, height = fields[0], fields[4], fields[5]
    byte_order, bytes_per_line, ncolors = fields[7], fields[12], fields[19]
    start = header_size + 12 * ncolors
    px = np.frombuffer(raw, np.uint8, count=height * bytes_per_line, offset=start).reshape(height, -1)
    px = px[:, : width * 4].reshape(height, width, 4)  # 24-bit depth in 32-bit pixels
    return px[..., [2, 1, 0]] if byte_order == 0 else px[..., [1, 2, 3]]


def _hull_pixels(rgb: np.ndarray) -> int:
    """Pixels of the hull's yellow (rgba 0.95 0.75 0.15, lit): red and green high, blue low."""
    r, g, b = (rgb[..., i].astype(int) for i in range(3))
    return int(np.count_nonzero((r > 150) & (g > 100) & (b < 90) & (r > g) & (g > b + 40)))


def test_viewer_opens_under_xvfb_and_shows_the_vehicle(tmp_path):
    if shutil.which("Xvfb") is None:
        if os.environ.get("CI"):
            pytest.fail("Xvfb is missing: .ci/run installs Debian's xvfb package")
        pytest.skip("Xvfb is not installed (apt install xvfb)")
    display = f":{100 + os.getpid() % 800}"
    xvfb = subprocess.Popen(
        ["Xvfb", display, "-screen", "0", "800x600x24", "-fbdir", str(tmp_path), "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        screen = tmp_path / "Xvfb_screen0"
        deadline = time.monotonic() + 20
        while not screen.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        env = dict(os.environ, DISPLAY=display)
        run = subprocess.Popen(
            [sys.executable, "-m", "xauv_mj.cli", "view", "nominal", "--duration", "8"],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        best, deadline = 0, time.monotonic() + 120  # 8 s of simulation; the rest is start-up under load
        while run.poll() is None and time.monotonic() < deadline:
            best = max(best, _hull_pixels(_read_xwd(screen)))
            time.sleep(0.25)
        if run.poll() is None:
            run.kill()
        out, err = run.communicate(timeout=30)
        assert run.returncode == 0, err
        assert "viewed 8.0 s of simulated time" in out
        # At the viewer's 6 m the 1.33 m hull spans a hundred pixels or more of the window.
        assert best > 500, f"the vehicle never appeared on the screen ({best} hull pixels)"
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=10)


def test_view_shows_the_time_the_error_and_the_policy_flown():
    class Texts(_FakeHandle):
        def __init__(self, model):
            super().__init__(model)
            self.texts = []

            self.locked = False

        @contextlib.contextmanager
        def lock(self):
            self.locked = True
            yield
            self.locked = False

        def set_texts(self, texts):  # mujoco.viewer.Handle.set_texts: (font, gridpos, left, right)
            # The real one takes the viewer's lock itself: called under it, it never returns.
            assert not self.locked, "set_texts under the viewer's lock deadlocks"
            self.texts.append(texts)

    handles = []

    def launch(model, data, **kwargs):
        handles.append(Texts(model))
        return handles[-1]

    viewer.view(Episode("nominal", "paper", duration=0.1), speed=1000.0, launch=launch)
    (handle,) = handles
    assert len(handle.texts) == 5  # one a control step
    font, gridpos, left, right = handle.texts[-1]
    assert gridpos == mujoco.mjtGridPos.mjGRID_TOPLEFT and left == "time\nerror\npolicy"
    time_text, error_text, policy = right.split("\n")
    assert time_text.strip() == "0.10 s" and error_text.strip().endswith("cm") and policy == "proposed"
