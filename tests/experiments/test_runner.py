"""The runner: complete logs, the paper's statistics, .npz files, incremental and atomic writes."""

import math

import numpy as np
import pytest

from xauv_mj.control.policy import ControllerPolicy
from xauv_mj.experiments import runner
from xauv_mj.experiments.logs import EpisodeLog, steady_state_statistics
from xauv_mj.experiments.runner import Job
from xauv_mj.tasks import CONTROL_TIMESTEP


def test_statistics_of_a_known_error_signal():
    t = np.arange(0.0, 150.0 + 1e-9, 0.02)
    # e_x = 0.03 + 0.01 sin(t), e_z = 0: after t = 50 the error's mean is 0.03 (whole periods up to
    # rounding of the window), max 0.04, and the standard deviation of a sine 0.01/sqrt(2).
    e_x = 0.03 + 0.01 * np.sin(2 * np.pi * t / 10.0)
    e_x[t < 50.0] = 5.0  # the transient must not count
    log = {"t": t, "e_x": e_x, "e_z": np.zeros_like(t), "error": np.abs(e_x)}
    s = steady_state_statistics(log, 50.0)
    assert s["samples"] == 5001
    assert s["AVE"] == pytest.approx(0.03, abs=1e-6)
    assert s["MAX"] == pytest.approx(0.04, abs=1e-9)
    assert s["STDEV"] == pytest.approx(0.01 / math.sqrt(2), rel=1e-3)
    assert s["AVE_z"] == 0.0 and s["MAX_z"] == 0.0
    short = steady_state_statistics({k: v[t < 10] for k, v in log.items()}, 50.0)
    assert short["samples"] == 0 and math.isnan(short["AVE"])


def test_run_logs_every_signal_and_saves_npz(tmp_path):
    res = runner.run("case1", "proposed", "paper", time_limit=2.0, out_dir=tmp_path)
    log = res.log
    n = round(2.0 / CONTROL_TIMESTEP) + 1
    for key in (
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
        "u_hat",
        "w_hat",
        "d_u_hat",
        "d_w_hat",
        "d_q_hat",
        "u_d",
        "q_d",
        "tau_qd",
    ):
        assert log[key].shape == (n,), key
        assert np.all(np.isfinite(log[key])), key
    assert log["fins"].shape == (n, 4) and log["fins_cmd"].shape == (n, 4)
    # True velocities are logged although the controller never sees them: the paper's start.
    assert log["u"][0] == pytest.approx(0.1) and log["w"][0] == 0.0
    # The applied disturbance is case 1's formula at the logged time and state.
    assert log["d_u"][10] == pytest.approx(0.01 * math.sin(0.1 * log["t"][10]) + 0.01, abs=1e-15)
    np.testing.assert_allclose(log["error"], np.hypot(log["e_x"], log["e_z"]), atol=1e-15)
    assert np.all((log["reward"] >= 0) & (log["reward"] <= 1))
    saved = EpisodeLog.load(res.files["log"])
    assert set(saved) == set(log)
    np.testing.assert_array_equal(saved["fins"], log["fins"])
    assert saved.meta["task"] == "case1" and saved.meta["plant"] == "paper" and saved.meta["complete"] is True
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "case1_seed0_T2s_proposed_paper.npz"
    ]  # no temp files left


class _Interrupting:
    """Wraps a policy and raises KeyboardInterrupt at step ``k``, as Ctrl-C would."""

    def __init__(self, policy, k):
        self.policy, self.k, self.n = policy, k, 0

    def __call__(self, ts):
        self.n += 1
        if self.n > self.k:
            raise KeyboardInterrupt
        return self.policy(ts)

    def diagnostics(self):
        return self.policy.diagnostics()


def test_an_interrupted_run_keeps_what_it_finished(tmp_path, monkeypatch):
    from xauv_mj.control import policy as policy_mod

    original = policy_mod.ControllerPolicy.for_environment

    def interrupting(env, controller="proposed", **kw):
        return _Interrupting(original(env, controller, **kw), 30)

    monkeypatch.setattr(policy_mod.ControllerPolicy, "for_environment", staticmethod(interrupting))
    with pytest.raises(KeyboardInterrupt):
        runner.run("nominal", "pid", "paper", time_limit=5.0, out_dir=tmp_path)
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == ["nominal_seed0_T5s_pid_paper.partial.npz"]
    part = EpisodeLog.load(tmp_path / files[0])
    assert part.n_steps == 30 and part.meta["complete"] is False
    assert part["t"][-1] == pytest.approx(29 * CONTROL_TIMESTEP)


def test_batch_writes_summary_after_each_episode_and_resumes(tmp_path):
    jobs = [Job("nominal", "pid", "paper", time_limit=1.0), Job("case4", "pid", "paper", time_limit=1.0)]
    seen = []
    rows = runner.run_batch(jobs, tmp_path, on_result=lambda job, res: seen.append(job.name))
    assert seen == ["nominal_seed0_T1s_pid_paper", "case4_seed0_T1s_pid_paper"]
    assert [r["name"] for r in rows] == seen
    text = (tmp_path / "summary.csv").read_text().splitlines()
    assert text[0].startswith("name,task,controller,plant") and len(text) == 3
    # A second call finds both logs and runs nothing.
    seen.clear()
    again = runner.run_batch(jobs, tmp_path, on_result=lambda job, res: seen.append(job.name))
    assert seen == [] and [r["name"] for r in again] == [r["name"] for r in rows]


def test_sweep_jobs_cover_the_fin_range():
    jobs = runner.sweep_jobs(plant="paper")
    angles = [dict(j.task_kwargs)["angle_deg"] for j in jobs]
    assert angles[0] == -30.0 and angles[-1] == 30.0 and len({j.name for j in jobs}) == len(jobs)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(task="nominal", controller="lqr", plant="paper"), "'lqr'"),
        (dict(task="nominal", controller="pid", plant="mars"), "'mars'"),
        (dict(task="case42", controller="pid", plant="paper"), "'case42'"),
    ],
)
def test_bad_names_are_rejected_before_anything_is_written(tmp_path, kwargs, match):
    with pytest.raises(ValueError, match=match):
        runner.run(out_dir=tmp_path, time_limit=1.0, **kwargs)
    assert list(tmp_path.iterdir()) == []


def test_unwritable_output_folder_is_named(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ValueError, match="cannot be created|not a writable folder"):
        runner.run("nominal", "pid", "paper", time_limit=1.0, out_dir=blocker / "sub")


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"time_limit": "5"}, "time_limit must be a finite number, got '5'"),
        ({"time_limit": 1e308}, "time_limit must be in (0, 1e+07] s, got 1e+308"),
        ({"seed": "a"}, "seed must be None or an integer 0..4294967295, got 'a'"),
        ({"seed": -1}, "got -1"),
        ({"policy_kwargs": {"gain": 2.0}}, "policy_kwargs has unknown keyword(s) ['gain']"),
        ({"policy_kwargs": {"scenario": None}}, "policy_kwargs has unknown keyword(s) ['scenario']"),
        ({"environment_kwargs": {"dt": 0.1}}, "environment_kwargs has unknown keyword(s) ['dt']"),
    ],
)
def test_run_rejects_bad_values_with_a_value_error_naming_them(kwargs, message, tmp_path):
    with pytest.raises(ValueError) as info:
        runner.run("nominal", "pid", "paper", **{"time_limit": 0.2, "out_dir": tmp_path, **kwargs})
    assert message in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_sweep_jobs_reject_a_fractional_fin():
    with pytest.raises(ValueError, match=r"fin number must be an integer 1\.\.4, got 1\.5"):
        runner.sweep_jobs(plant="paper", fin=1.5)


def test_run_names_identify_seed_duration_and_every_task_option():
    assert runner.run_name("nominal", "pid", "paper") == "nominal_seed0_pid_paper"
    assert runner.run_name("random_start", "pid", "paper", seed=2, time_limit=2.0) == (
        "random_start_seed2_T2s_pid_paper"
    )
    name = runner.run_name("stuck_sweep", "proposed", "mujoco", {"angle_deg": -20.0, "fin": 3}, None)
    assert name == "stuck_sweep_angle_deg-20_fin3_seedNone_proposed_mujoco"
    # task_kwargs' own random and time_limit are the seed and the duration; odd values are hashed.
    assert runner.run_name("nominal", "pid", "paper", {"random": 5, "time_limit": 9.5}) == (
        "nominal_seed5_T9.5s_pid_paper"
    )
    odd = runner.run_name("nominal", "pid", "paper", {"trajectory": object()})
    assert odd.startswith("nominal_trajectory-") and "/" not in odd and " " not in odd
    assert Job("nominal", "pid", "paper", seed=1).name != Job("nominal", "pid", "paper", seed=2).name


def test_a_long_horizon_allocates_for_the_steps_run_not_for_the_horizon():
    """A 1e6 s horizon (5e7 steps, 15 GB preallocated before) interrupted after 5000 steps."""
    env = runner.make_environment("nominal", "paper", time_limit=1e6)
    policy = runner.ControllerPolicy.for_environment(env, "pid")
    recorder = runner.new_recorder(env)
    assert recorder.n_max == 4096

    def stop(env, k, row):
        if k == 5000:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        runner.run_episode(env, policy, recorder=recorder, on_step=stop)
    assert recorder.n == 5001 and recorder.n_max == 8192  # grown once, by one chunk
    log = recorder.arrays()
    assert log["t"][-1] == pytest.approx(5000 * CONTROL_TIMESTEP, abs=1e-9)
    assert np.all(np.isfinite(log["error"]))


def test_run_tracking_keeps_the_logs_errors_at_the_logs_times():
    """run_tracking is run_episode without the log: the same episode gives the same t, e_x, e_z and
    lateral deviation y, bit for bit (both read the true position at the same steps; the lighter
    loop only records less)."""
    make = lambda: runner.make_environment("case5", "mujoco-6dof", time_limit=2.0)  # noqa: E731
    env = make()
    log = runner.run_episode(env, ControllerPolicy.for_environment(env, "proposed"))
    env = make()
    tracked = runner.run_tracking(env, ControllerPolicy.for_environment(env, "proposed"))
    assert sorted(tracked) == ["e_x", "e_y", "e_z", "t"]
    assert tracked["t"].shape == (101,)  # 2 s at 0.02 s and the start
    for mine, theirs in (("t", "t"), ("e_x", "e_x"), ("e_z", "e_z"), ("e_y", "y")):
        np.testing.assert_array_equal(tracked[mine], log[theirs])
    assert np.max(np.abs(tracked["e_y"])) > 0.0  # the 6-DOF plant's lateral deviation is logged
