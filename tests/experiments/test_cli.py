"""The xauv command: exit codes, messages, files."""

import os
import select
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from xauv_mj import cli
from xauv_mj.experiments import signals
from xauv_mj.experiments.logs import EpisodeLog


def test_list_names_every_task_and_plant(capsys):
    assert cli.main(["list"]) == 0
    out = capsys.readouterr().out
    for name in (
        "nominal",
        "case3",
        "case8_xi1",
        "stuck_sweep",
        "random_start",
        "mujoco-6dof",
        "paper",
        "smc",
    ):
        assert name in out
    assert cli.main(["list", "--tag", "disturbance"]) == 0
    out = capsys.readouterr().out
    assert "case2" in out and "case5" not in out


def test_run_prints_the_summary_table_and_writes_the_log(tmp_path, capsys):
    code = cli.main(
        [
            "run",
            "case4",
            "--plant",
            "paper",
            "--controller",
            "pid",
            "--duration",
            "1",
            "--out",
            str(tmp_path),
            "--no-progress",
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "AVE cm" in out and "case4" in out and "pid" in out
    assert "need t >= 50 s" in out  # a 1 s run has no steady state, and says so
    log = EpisodeLog.load(tmp_path / "case4_seed0_T1s_pid_paper.npz")  # --controller: --policy's alias
    assert log.n_steps == 51 and log.meta["policy"] == "pid" and log.meta["flown"]["policy"] == "pid"


def test_run_the_stuck_sweep_at_one_angle(tmp_path, capsys):
    code = cli.main(
        [
            "run",
            "stuck_sweep",
            "--angle",
            "-20",
            "--plant",
            "paper",
            "--duration",
            "0.5",
            "--out",
            str(tmp_path),
            "--no-progress",
        ]
    )
    assert code == 0
    log = EpisodeLog.load(next(tmp_path.glob("stuck_sweep*.npz")))
    assert log["fins"][0, 0] == pytest.approx(np.radians(-20.0))


def test_run_with_the_trim_schedule_keeps_its_own_log(tmp_path, capsys):
    """--policy trim_schedule flies ControllerPolicy(trim_schedule=True): case 4 (fin 1 stuck at 0
    deg) settles toward its trim, whose free fins differ from the proposed controller's hold, under
    its own file name."""
    argv = [
        "run",
        "case4",
        "--plant",
        "mujoco-6dof",
        "--duration",
        "2",
        "--out",
        str(tmp_path),
        "--no-progress",
    ]
    assert cli.main(argv + ["--policy", "proposed"]) == 0
    capsys.readouterr()
    assert cli.main(argv + ["--policy", "trim_schedule"]) == 0
    row = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("case4"))
    assert row.split()[:3] == ["case4", "mujoco-6dof", "trim_schedule"]  # task, plant, policy
    today = EpisodeLog.load(tmp_path / "case4_seed0_T2s_proposed_mujoco-6dof.npz")
    trimmed = EpisodeLog.load(tmp_path / "case4_seed0_T2s_trim_schedule_mujoco-6dof.npz")
    assert trimmed.meta["flown"]["policy"] == "trim_schedule"
    # the allocator's centre moved to the trim's fins: the commanded fins differ by more than
    # rounding (exact equality would mean the flag was dropped on the way)
    assert np.max(np.abs(trimmed["fins"] - today["fins"])) > 1e-4


@pytest.mark.parametrize(
    "argv,message",
    [
        (["run", "case9", "--plant", "paper"], "unknown task 'case9'"),
        (["run", "nominal", "--plant", "ocean"], "Plant 'ocean' does not exist"),
        (["run", "nominal", "--plant", "paper", "--controller", "lqr"], "unknown policy 'lqr'"),
        (["run", "nominal", "--plant", "paper", "--duration", "-3"], "must be in (0, 1e+07] s, got -3.0"),
        (
            ["run", "nominal", "--plant", "paper", "--angle", "10"],
            "--angle applies to the tasks ['stuck_sweep'] only, not to 'nominal'",
        ),
        (["run", "stuck_sweep", "--plant", "paper", "--angle", "45"], "[-30, 30]"),
        (
            ["run", "case4", "--plant", "paper", "--policy", "trim_schedule"],
            "policy 'trim_schedule' flies the 6-DOF plant only",
        ),
        (["list", "--tag", "fast"], "unknown tag 'fast'"),
        (["fly"], "invalid choice"),
    ],
)
def test_bad_input_exits_2_with_a_message(argv, message, capsys, tmp_path):
    code = cli.main(argv + (["--out", str(tmp_path)] if argv[0] == "run" else []))
    assert code == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # nothing half-written


def test_no_command_exits_2_with_help(capsys):
    assert cli.main([]) == 2
    assert "COMMAND" in capsys.readouterr().err


def test_unwritable_output_folder_exits_2(tmp_path, capsys):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("")
    code = cli.main(["run", "nominal", "--plant", "paper", "--duration", "0.1", "--out", str(blocker / "x")])
    assert code == 2
    assert str(blocker / "x") in capsys.readouterr().err


def test_console_script_entry_point_runs(tmp_path):
    # Run outside the checkout: there `python -m` would put the source tree first on sys.path, and
    # the source tree keeps tasks/ beside xauv_mj/ (pyproject installs it inside the package).
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "xauv_mj.cli",
            "run",
            "nominal",
            "--plant",
            "paper",
            "--duration",
            "0.2",
            "--out",
            str(tmp_path),
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    assert "wrote" in proc.stdout


def test_demo_writes_video_plot_and_log_and_says_where(tmp_path, capsys):
    code = cli.main(
        [
            "demo",
            "--out",
            str(tmp_path),
            "--duration",
            "0.4",
            "--width",
            "96",
            "--height",
            "64",
            "--fps",
            "10",
            "--speedup",
            "1",
            "--no-progress",
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    names = sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("nominal_"))
    stem = "nominal_seed0_T0.4s_auto_mujoco"
    assert names == [f"{stem}.mp4", f"{stem}.npz", f"{stem}_tracking.png"]
    for name in names:
        assert str(tmp_path / name) in out
    from xauv_mj.experiments.render import read_video

    assert read_video(tmp_path / f"{stem}.mp4").shape == (5, 64, 96, 3)  # t = 0, 0.1, ..., 0.4 s
    # The second clip: case 5 on three plants, as long as --duration.
    clip = tmp_path / "compare_case5_seed0_T0.4s_auto_mujoco+mujoco-6dof+paper.mp4"
    assert str(clip) in out
    assert read_video(clip).shape == (5, 64, 96, 3)
    assert (tmp_path / f"{stem}_tracking.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_run_with_video_on_the_paper_plant(tmp_path, capsys):
    code = cli.main(
        [
            "run",
            "case1",
            "--plant",
            "paper",
            "--video",
            "--duration",
            "0.2",
            "--width",
            "64",
            "--height",
            "48",
            "--fps",
            "10",
            "--speedup",
            "1",
            "--out",
            str(tmp_path),
            "--no-progress",
        ]
    )
    assert code == 0
    assert (tmp_path / "case1_seed0_T0.2s_auto_paper.mp4").exists()
    assert "case1_seed0_T0.2s_auto_paper.mp4" in capsys.readouterr().out


def test_unknown_camera_exits_2_and_leaves_nothing(tmp_path, capsys):
    code = cli.main(
        [
            "run",
            "nominal",
            "--plant",
            "paper",
            "--video",
            "--camera",
            "periscope",
            "--duration",
            "0.2",
            "--out",
            str(tmp_path),
            "--no-progress",
        ]
    )
    assert code == 2
    assert "periscope" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_a_plugin_module_adds_its_subcommand(monkeypatch, capsys):
    import types

    fake = types.ModuleType("xauv_mj.experiments.reproduction")

    def add_subcommand(sub):
        p = sub.add_parser("reproduce", help="reproduce the paper")
        p.set_defaults(func=lambda args: print("reproduced") or 0)

    fake.add_subcommand = add_subcommand
    monkeypatch.setitem(sys.modules, "xauv_mj.experiments.reproduction", fake)
    assert cli.main(["reproduce"]) == 0
    assert "reproduced" in capsys.readouterr().out


def _xauv(*argv, **kwargs):
    """``python -m xauv_mj.cli ARGV`` as a child process (outside the checkout, see above)."""
    return subprocess.Popen([sys.executable, "-m", "xauv_mj.cli", *argv], text=True, **kwargs)


@pytest.mark.parametrize("signum,code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129), (signal.SIGINT, 130)])
def test_a_stop_signal_keeps_the_partial_log_says_where_and_exits_128_plus_signal(tmp_path, signum, code):
    proc = _xauv(
        "run", "nominal", "--plant", "paper", "--duration", "10000", "--out", str(tmp_path),
        stderr=subprocess.PIPE, stdout=subprocess.PIPE, cwd=tmp_path,
    )  # fmt: skip
    # The progress bar's first output comes once the handlers are in place and the episode runs.
    ready, _, _ = select.select([proc.stderr], [], [], 60)
    assert ready, "no progress bar within 60 s"
    time.sleep(1.0)
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    partial = tmp_path / "nominal_seed0_T10000s_auto_paper.partial.npz"
    assert f"the episode in progress is kept in {partial}" in err
    assert f"interrupted ({signal.Signals(signum).name})" in err and "Traceback" not in err
    log = EpisodeLog.load(partial)
    assert log.n_steps > 10 and log.meta["complete"] is False and log.meta["seed"] == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [partial.name]


def test_main_restores_the_signal_handlers_it_found(tmp_path):
    def mine(signum, frame):
        pass

    previous = {s: signal.signal(s, mine) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        seen = {}

        def spy(args):
            seen.update({s: signal.getsignal(s) for s in previous})
            return 0

        parser = cli.build_parser()
        args = parser.parse_args(["list"])
        args.func = spy
        with signals.stopping():
            assert cli._run_command(args) == 0
        assert all(h is not mine for h in seen.values())  # in force while the command ran
        assert cli.main(["list"]) == 0
        assert all(signal.getsignal(s) is mine for s in previous)
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def test_a_closed_stdout_is_quiet_and_exits_141(tmp_path):
    read_end, write_end = os.pipe()
    os.close(read_end)  # like `xauv list | head -1` once head has gone
    proc = _xauv("list", stdout=write_end, stderr=subprocess.PIPE, cwd=tmp_path)
    os.close(write_end)
    _, err = proc.communicate(timeout=60)
    assert (proc.returncode, err) == (141, "")


def _run(tmp_path, *extra):
    return cli.main(["run", *extra, "--plant", "paper", "--out", str(tmp_path), "--no-progress"])


def test_runs_with_other_seeds_leave_their_own_files(tmp_path, capsys):
    assert _run(tmp_path, "random_start", "--seed", "1", "--duration", "0.2") == 0
    assert _run(tmp_path, "random_start", "--seed", "2", "--duration", "0.2") == 0
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == [f"random_start_seed{s}_T0.2s_auto_paper.npz" for s in (1, 2)]
    logs = [EpisodeLog.load(tmp_path / n) for n in names]
    assert [log.meta["seed"] for log in logs] == [1, 2]
    assert logs[0]["z"][0] != logs[1]["z"][0]  # two random starts, not one file twice


def test_a_short_run_keeps_the_partial_log_of_another_run(tmp_path, monkeypatch, capsys):
    from xauv_mj.experiments import simulate

    def interrupt(env, k, row):
        if k == 20:
            raise KeyboardInterrupt

    original = simulate.run_episode
    monkeypatch.setattr(
        simulate,
        "run_episode",
        lambda env, policy, **kw: original(env, policy, **{**kw, "on_step": interrupt}),
    )
    assert _run(tmp_path, "nominal") == 130  # the default 150 s run, interrupted
    partial = tmp_path / "nominal_seed0_auto_paper.partial.npz"
    assert f"kept in {partial}" in capsys.readouterr().err
    monkeypatch.setattr(simulate, "run_episode", original)
    assert _run(tmp_path, "nominal", "--duration", "2") == 0
    assert EpisodeLog.load(partial).n_steps == 21
    assert (tmp_path / "nominal_seed0_T2s_auto_paper.npz").exists()


@pytest.mark.parametrize(
    "extra,message",
    [
        (["--seed", "-1"], "argument --seed: seed must be None or an integer 0..4294967295, got -1"),
        (["--seed", "x"], "argument --seed: expected a whole number 0..2**32-1, got 'x'"),
        (["--duration", "1e308"], "argument --duration: time_limit must be in (0, 1e+07] s, got 1e+308"),
    ],
)
def test_bad_values_exit_2_naming_the_option_and_value(tmp_path, extra, message, capsys):
    assert _run(tmp_path, "nominal", *extra) == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_an_empty_out_is_a_usage_error(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["run", "nominal", "--plant", "paper", "--duration", "0.2", "--out", ""]) == 2
    assert "argument --out: output folder must be a name, got ''" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_a_target_that_is_a_folder_exits_1_naming_it(tmp_path, capsys):
    target = tmp_path / "nominal_seed0_T0.2s_auto_paper.npz"
    target.mkdir()
    assert _run(tmp_path, "nominal", "--duration", "0.2") == 1
    err = capsys.readouterr().err
    assert str(target) in err and "Is a directory" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]  # no temporary left


def test_sweep_summaries_of_other_durations_are_separate_files(tmp_path, monkeypatch, capsys):
    from xauv_mj import tasks

    monkeypatch.setattr(tasks, "SWEEP_ANGLES_DEG", (-10, 10))  # two angles keep it short
    assert _run(tmp_path, "stuck_sweep", "--duration", "0.2") == 0
    assert _run(tmp_path, "stuck_sweep", "--duration", "0.4", "--seed", "3") == 0
    summaries = sorted(p.name for p in tmp_path.glob("*_summary.csv"))
    assert summaries == [
        "stuck_sweep_seed0_T0.2s_auto_paper_summary.csv",
        "stuck_sweep_seed3_T0.4s_auto_paper_summary.csv",
    ]
    assert len(list(tmp_path.glob("stuck_sweep_angle_deg*.npz"))) == 4
