"""Input that every front end refuses before it runs anything: exit 2 naming the value on the
command line, ValueError naming it in Python, and no folder, banner or episode left behind."""

import pytest

from xauv_mj import cli, tasks
from xauv_mj.control.policy import ControllerPolicy
from xauv_mj.experiments import executor, real_conditions
from xauv_mj.experiments import montecarlo as mc
from xauv_mj.experiments.episode import Episode


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["montecarlo", "nominal", "--n", "2", "--out", ""],
            "argument --out: output folder must be a name, got ''",
        ),
        (["conditions", "--n", "1", "--out", ""], "argument --out: output folder must be a name, got ''"),
        (["reproduce", "--out", ""], "argument --out: output folder must be a name, got ''"),
        (["montecarlo", "nominal", "--n", "2", "--plant", ""], "Plant '' does not exist"),
        (["montecarlo", "nominal", "--n", "2", "--controller", ","], "unknown policy ''"),
        (["trim", "1:10", "--speed", "1e9"], "speed must be at most 10 m/s, got 1000000000.0 m/s"),
        (["run", "nominal", "--video", "--fps", "1e9"], "video fps must be at most 240 frames per second"),
        (
            ["run", "fin_jam", "--fault-time", "-5", "--duration", "1"],
            "fault time -5.0 s is outside the episode",
        ),
        (["montecarlo", "nominal", "--n", "1", "--backend", "ray"], "unknown backend 'ray'"),
        (
            ["montecarlo", "nominal", "--n", "1", "--scheduler", "tcp://host:8786"],
            "a scheduler address ('tcp://host:8786') needs the dask backend",
        ),
        (["conditions", "--n-sweep", "-1"], "--n-sweep must be a whole number >= 1, got -1"),
        (
            ["montecarlo", "nominal", "--n", "1", "--current", "1e300,0,0"],
            "current velocity must be at most 10 m/s",
        ),
    ],
)
def test_bad_command_lines_exit_2_naming_the_value_before_anything_runs(
    argv, message, tmp_path, capsys, monkeypatch
):
    monkeypatch.chdir(tmp_path)  # a default output folder would appear here
    out = ["--out", str(tmp_path / "out")] if "--out" not in argv and argv[0] != "trim" else []
    assert cli.main([*argv, *out]) == 2
    captured = capsys.readouterr()
    assert message in captured.err
    assert captured.out == ""  # no banner of a run that does not happen
    assert [p for p in tmp_path.rglob("*") if p.is_file()] == []  # nothing half-written
    if argv[0] != "run":  # (run makes its --out folder before it builds the episode)
        assert list(tmp_path.iterdir()) == []  # no output folder made before the error


def test_report_only_runs_no_episode_and_names_a_missing_folder(tmp_path, capsys, monkeypatch):
    def no_episodes(*args, **kwargs):
        raise AssertionError("--report-only ran episodes")

    monkeypatch.setattr(executor, "execute", no_episodes)
    missing = tmp_path / "missing"
    assert cli.main(["conditions", "--report-only", "--out", str(missing)]) == 2
    assert f"{str(missing)!r} is not a folder" in capsys.readouterr().err and not missing.exists()
    # An earlier run's folder with nothing in it: a report of no episodes, the stall study not run.
    missing.mkdir()
    assert cli.main(["conditions", "--report-only", "--n-sweep", "0", "--out", str(missing)]) == 0
    report = (missing / "REPORT.md").read_text()
    assert "0 episodes of the report" in report and "0 of them run by this command" in report


def test_trim_of_the_healthy_vehicle_says_no_stuck_fin(capsys):
    assert cli.main(["trim", "--speed", "1.5"]) == 0
    assert capsys.readouterr().out.startswith("no stuck fin at 1.5 m/s: upright trim:")


def test_a_dask_run_of_one_episode_starts_one_worker(monkeypatch):
    distributed = pytest.importorskip("distributed")
    started = {}

    class Refused(Exception):
        pass

    def cluster(**kwargs):
        started.update(kwargs)
        raise Refused  # the size is all this test needs: no cluster is started

    monkeypatch.setattr(distributed, "LocalCluster", cluster)
    with pytest.raises(Refused):
        list(executor.map_unordered(abs, [-1], jobs=8, backend="dask"))
    assert started["n_workers"] == 1 and started["threads_per_worker"] == 1


@pytest.mark.parametrize(
    "call, message",
    [
        (
            lambda: ControllerPolicy.for_environment(None),
            "expected a dm_control environment of xauv_mj.tasks, got None",
        ),
        (lambda: tasks.load(["mujoco"], "nominal"), "Plant ['mujoco'] does not exist"),
        (lambda: mc.plan("nominal", 1, policies="proposed"), "got the string 'proposed'"),
        (lambda: mc.plan("nominal", 1, plants=()), "plants must name at least one"),
        (lambda: Episode("nominal", options={"current": (1e300, 0, 0)}).build(), "at most 10 m/s"),
        (lambda: real_conditions.run_conditions("", n=1), "output folder must be a name"),
    ],
)
def test_the_python_api_names_bad_input(call, message):
    with pytest.raises(ValueError) as info:
        call()
    assert message in str(info.value)


def test_a_policy_given_no_timestep_names_what_it_got():
    _, policy = Episode("nominal", "paper", "proposed", duration=1.0).build()
    with pytest.raises(ValueError, match="a policy acts on a dm_env TimeStep, got None"):
        policy(None)
