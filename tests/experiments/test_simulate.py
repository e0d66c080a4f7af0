"""One episode run (simulate.py), many run and stored (executor.py), described (episode.py): complete
logs, the paper's statistics, .npz files, partial logs on interruption, atomic and incremental writes,
memory that grows with the steps run, bad input named."""

import math

import numpy as np
import pytest

from xauv_mj import cli
from xauv_mj.control import registry
from xauv_mj.experiments import executor, simulate
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.logs import EpisodeLog, steady_state_statistics
from xauv_mj.tasks import CONTROL_TIMESTEP, SWEEP_ANGLES_DEG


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
    assert "AVE_y" not in s  # a vertical-plane log has no lateral deviation
    short = steady_state_statistics({k: v[t < 10] for k, v in log.items()}, 50.0)
    assert short["samples"] == 0 and math.isnan(short["AVE"])


def test_a_stored_episode_logs_every_signal_and_is_one_npz(tmp_path):
    episode = Episode("case1", "paper", "proposed", duration=2.0)
    (result,) = executor.execute([episode], store=tmp_path)
    log = result.value
    assert not result.cached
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
    saved = EpisodeLog.load(result.path)
    assert set(saved) == set(log)
    np.testing.assert_array_equal(saved["fins"], log["fins"])
    meta = saved.meta
    assert meta["task"] == "case1" and meta["plant"] == "paper" and meta["complete"] is True
    assert meta["policy"] == "proposed" and meta["flown"]["policy"] == "proposed"
    assert meta["statistics"]["samples"] == 0  # 2 s: no steady-state window
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "case1_seed0_T2s_proposed_paper.npz"
    ]  # no temp files left


class _Interrupting:
    """Wraps a policy and raises KeyboardInterrupt at step ``k``, as Ctrl-C would."""

    def __init__(self, policy, k):
        self.policy, self.k, self.n = policy, k, 0

    @property
    def plan(self):
        return self.policy.plan

    def __call__(self, ts):
        self.n += 1
        if self.n > self.k:
            raise KeyboardInterrupt
        return self.policy(ts)

    def diagnostics(self):
        return self.policy.diagnostics()


@pytest.fixture
def interrupting(monkeypatch):
    """Every policy the registry builds is interrupted at its 31st step."""
    original = registry.build
    monkeypatch.setattr(registry, "build", lambda plan, env: _Interrupting(original(plan, env), 30))


def test_an_interrupted_episode_keeps_what_it_finished(tmp_path, interrupting):
    episode = Episode("nominal", "paper", "pid", duration=5.0)
    with pytest.raises(KeyboardInterrupt):
        executor.execute([episode], store=tmp_path)
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == ["nominal_seed0_T5s_pid_paper.partial.npz"]
    assert tmp_path / files[0] == executor.Store(tmp_path).partial_path(episode)
    part = EpisodeLog.load(tmp_path / files[0])
    assert part.n_steps == 30 and part.meta["complete"] is False
    assert part.meta["error"].startswith("KeyboardInterrupt")
    assert part["t"][-1] == pytest.approx(29 * CONTROL_TIMESTEP)


def test_simulate_hands_the_partial_log_to_on_partial(interrupting):
    kept = []
    with pytest.raises(KeyboardInterrupt):
        simulate.simulate(Episode("nominal", "paper", "pid", duration=5.0), on_partial=kept.append)
    (part,) = kept
    assert part.n_steps == 30 and part.meta["complete"] is False and part.meta["name"].startswith("nominal")


def test_a_finished_episode_replaces_its_partial_log(tmp_path):
    """A rerun that finishes removes the partial log an interrupted run left."""
    episode = Episode("nominal", "paper", "pid", duration=0.5)
    store = executor.Store(tmp_path)
    store.partial_path(episode).write_bytes(b"the rows of an earlier interrupted run")
    (result,) = executor.execute([episode], store=store)
    assert sorted(p.name for p in tmp_path.iterdir()) == [result.path.name]


def test_results_are_stored_as_each_finishes_and_a_rerun_reads_them_back(tmp_path):
    episodes = [
        Episode("nominal", "paper", "pid", duration=1.0),
        Episode("case4", "paper", "pid", duration=1.0),
    ]
    seen = []

    def arrived(result):
        assert result.path.exists()  # written before the next episode starts
        seen.append((result.episode.name, result.cached))

    results = executor.execute(episodes, store=tmp_path, on_result=arrived)
    names = ["nominal_seed0_T1s_pid_paper", "case4_seed0_T1s_pid_paper"]
    assert seen == [(n, False) for n in names]
    assert [r.episode for r in results] == episodes  # in the episodes' order
    stamps = {p.name: p.stat().st_mtime_ns for p in tmp_path.iterdir()}
    assert sorted(stamps) == sorted(f"{n}.npz" for n in names)
    # A second call finds both logs and runs nothing.
    seen.clear()
    again = executor.execute(episodes, store=tmp_path, on_result=arrived)
    assert seen == [(n, True) for n in names] and all(r.cached for r in again)
    for r, first in zip(again, results):
        np.testing.assert_array_equal(r.value["error"], first.value["error"])
    assert {p.name: p.stat().st_mtime_ns for p in tmp_path.iterdir()} == stamps  # nothing rewritten


def test_the_stuck_sweep_covers_the_fin_range():
    """``xauv run stuck_sweep`` without --angle: one episode per angle of the sweep, each named apart."""
    args = cli.build_parser().parse_args(["run", "stuck_sweep", "--plant", "paper"])
    episodes = cli._run_episodes(args)
    angles = [dict(e.options)["angle_deg"] for e in episodes]
    assert angles == [float(a) for a in SWEEP_ANGLES_DEG]
    assert angles[0] == -30.0 and angles[-1] == 30.0 and len({e.name for e in episodes}) == len(episodes)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(task="nominal", policy="lqr", plant="paper"), "'lqr'"),
        (dict(task="nominal", policy="pid", plant="mars"), "'mars'"),
        (dict(task="case42", policy="pid", plant="paper"), "'case42'"),
    ],
)
def test_bad_names_are_rejected_before_anything_is_written(tmp_path, kwargs, match):
    with pytest.raises(ValueError, match=match):
        Episode(duration=1.0, **kwargs)
    # the executor takes only episode descriptions, and checks them before it makes its folder
    with pytest.raises(ValueError, match="expected Episode descriptions"):
        executor.execute([("nominal", "pid", "paper")], store=tmp_path / "out")
    assert list(tmp_path.iterdir()) == []


def test_unwritable_output_folder_is_named(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ValueError, match="cannot be created|not a writable folder"):
        executor.execute([Episode("nominal", "paper", "pid", duration=1.0)], store=blocker / "sub")


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"duration": "5"}, "time_limit must be a finite number, got '5'"),
        ({"duration": 1e308}, "time_limit must be in (0, 1e+07] s, got 1e+308"),
        ({"seed": "a"}, "seed must be None or an integer 0..4294967295, got 'a'"),
        ({"seed": -1}, "got -1"),
        ({"policy_options": {"gain": 2.0}}, "policy 'pid' takes no option(s) ['gain']"),
        ({"policy_options": {"scenario": None}}, "policy 'pid' takes no option(s) ['scenario']"),
        ({"options": {"dt": 0.1}}, "task 'nominal' takes no option(s) ['dt']"),
        ({"options": {"random": 5}}, "the task option 'random' is the episode's seed"),
        ({"options": {"time_limit": 5.0}}, "the task option 'time_limit' is the episode's duration"),
        ({"options": {"fin": 3}}, "task 'nominal' takes no option(s) ['fin']"),
    ],
)
def test_bad_values_are_a_value_error_naming_them(kwargs, message, tmp_path):
    with pytest.raises(ValueError) as info:
        executor.execute([Episode("nominal", "paper", "pid", **{"duration": 0.2, **kwargs})], store=tmp_path)
    assert message in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_bad_environment_keywords_are_a_value_error_naming_them(tmp_path):
    with pytest.raises(ValueError, match=r"environment_kwargs .*\['dt'\]"):
        executor.execute(
            [Episode("nominal", "paper", "pid", 0, 0.2, options={"environment_kwargs": {"dt": 0.1}})],
            store=tmp_path,
        )


def test_values_checked_when_the_episode_is_built_are_named_and_nothing_is_stored(tmp_path):
    with pytest.raises(ValueError, match=r"fin number must be an integer 1\.\.4, got 1\.5"):
        executor.execute(
            [Episode("stuck_sweep", "paper", "proposed", 0, 0.2, options={"fin": 1.5})], store=tmp_path
        )
    with pytest.raises(ValueError, match="record must be one of"):
        simulate.simulate(Episode("nominal", "paper", "pid", duration=0.2), record="video")
    assert list(tmp_path.iterdir()) == []


def test_episode_names_identify_seed_duration_and_every_option():
    assert Episode("nominal", "paper", "pid").name == "nominal_seed0_pid_paper"
    assert Episode("random_start", "paper", "pid", seed=2, duration=2.0).name == (
        "random_start_seed2_T2s_pid_paper"
    )
    name = Episode("stuck_sweep", "mujoco", "proposed", None, options={"angle_deg": -20.0, "fin": 3}).name
    assert name == "stuck_sweep_angle_deg-20_fin3_seedNone_proposed_mujoco"
    assert Episode("nominal", "paper", "pid", seed=5, duration=9.5).name == "nominal_seed5_T9.5s_pid_paper"
    # a policy option names its own files, so they never overwrite the default policy's
    assert Episode("nominal", "paper", "pid", policy_options={"ilos_gain": 1.0}).name == (
        "nominal_seed0_pid_ilos_gain+1_paper"
    )
    # odd values are hashed
    from xauv_mj.vehicle.params import VehicleParams

    odd = Episode("nominal", "paper", "pid", options={"params": VehicleParams(x_b=-0.611)}).name
    assert odd.startswith("nominal_params-") and "/" not in odd and " " not in odd
    assert Episode("nominal", "paper", "pid", seed=1).name != Episode("nominal", "paper", "pid", seed=2).name


def test_a_long_horizon_allocates_for_the_steps_run_not_for_the_horizon():
    """A 1e6 s horizon (5e7 steps, 15 GB preallocated before) interrupted after 5000 steps."""
    env, policy = Episode("nominal", "paper", "pid", duration=1e6).build()
    recorder = simulate.new_recorder(env)
    assert recorder.n_max == 4096

    def stop(env, k, row):
        if k == 5000:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        simulate.run_episode(env, policy, recorder=recorder, on_step=stop)
    assert recorder.n == 5001 and recorder.n_max == 8192  # grown once, by one chunk
    log = recorder.arrays()
    assert log["t"][-1] == pytest.approx(5000 * CONTROL_TIMESTEP, abs=1e-9)
    assert np.all(np.isfinite(log["error"]))


def test_run_tracking_keeps_the_logs_errors_at_the_logs_times():
    """run_tracking is run_episode without the log: the same episode gives the same t, e_x, e_z,
    lateral deviation y and 3-D error, bit for bit (both read the true position at the same steps;
    the lighter loop only records less)."""
    episode = Episode("case5", "mujoco-6dof", "proposed", duration=2.0)
    log = simulate.run_episode(*episode.build())
    tracked = simulate.run_tracking(*episode.build())
    assert sorted(tracked) == ["e_x", "e_y", "e_z", "error", "t"]
    assert tracked["t"].shape == (101,)  # 2 s at 0.02 s and the start
    for mine, theirs in (("t", "t"), ("e_x", "e_x"), ("e_z", "e_z"), ("e_y", "y"), ("error", "error")):
        np.testing.assert_array_equal(tracked[mine], log[theirs])
    assert np.max(np.abs(tracked["e_y"])) > 0.0  # the 6-DOF plant's lateral deviation is logged
    # the 6-DOF error is the 3-D distance, the lateral deviation included
    np.testing.assert_allclose(
        log["error"], np.sqrt(log["e_x"] ** 2 + log["y"] ** 2 + log["e_z"] ** 2), rtol=1e-14, atol=1e-15
    )
