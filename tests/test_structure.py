"""One way to run anything: every front end goes through the episode description and the policy
registry, one module builds environments, one builds pools, one keeps the cache; functions stay short.

The static tests read the package's source (ast); the walk runs every front end on tiny episodes
with spies on ``Episode.build`` / ``Episode.environment`` and ``registry.build``.
"""

from __future__ import annotations

import ast
import json
import pathlib

import gymnasium
import numpy as np
import pytest

from xauv_mj import cli, tasks
from xauv_mj import gym as xauv_gym
from xauv_mj.control import registry
from xauv_mj.experiments import episode as episode_module
from xauv_mj.experiments import executor, real_conditions, viewer
from xauv_mj.experiments.episode import Episode

ROOT = pathlib.Path(__file__).resolve().parent.parent
SOURCES = [p for p in (ROOT / "xauv_mj").rglob("*.py") if p.parts[-2] not in ("tasks", "models")]
SOURCES += list((ROOT / "tasks").rglob("*.py"))
MAX_LINES = 60  # a function's lines, docstring included; kernels (modules named *kernels*) excepted


def _calls(path: pathlib.Path) -> list[tuple[str, int]]:
    """(the dotted name called, line) of every call in ``path``."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call):
            f, parts = node.func, []
            while isinstance(f, ast.Attribute):
                parts.append(f.attr)
                f = f.value
            if isinstance(f, ast.Name):
                parts.append(f.id)
            out.append((".".join(reversed(parts)), node.lineno))
    return out


def _relative(path: pathlib.Path) -> str:
    return path.relative_to(ROOT).as_posix()


@pytest.mark.parametrize(
    "called, owners",
    [
        # environments are built from an Episode only (the tasks package builds its own)
        (("tasks.load",), ("xauv_mj/experiments/episode.py",)),
        # pools: the executor only
        (
            ("ProcessPoolExecutor", "ThreadPoolExecutor", "LocalCluster", "multiprocessing.Pool", "Client"),
            ("xauv_mj/experiments/executor.py",),
        ),
        # policies: the registry builds them; the control modules build their parts
        (
            (
                "ControllerPolicy",
                "InvertedFlightPolicy",
                "TiedPitchPolicy",
                "speed_burst_policy",
                "for_environment",
            ),
            ("xauv_mj/control/",),
        ),
        # stored results: written and read through the one cache module
        (
            ("save_json", "load_json", "save_log", "load_log", "np.savez", "np.savez_compressed"),
            (
                "xauv_mj/experiments/cache.py",
                "xauv_mj/experiments/executor.py",
                "xauv_mj/experiments/logs.py",
            ),
        ),
    ],
)
def test_each_mechanism_has_one_owner(called, owners):
    bad = []
    for path in SOURCES:
        where = _relative(path)
        if where.startswith("tasks/") or any(where.startswith(o) for o in owners):
            continue
        for name, line in _calls(path):
            if any(name == c or name.endswith("." + c) for c in called):
                bad.append(f"{where}:{line} calls {name}")
    assert not bad, "\n".join(bad)


def test_no_function_is_longer_than_sixty_lines_outside_the_kernels():
    long = []
    for path in SOURCES:
        if "kernels" in path.name:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_LINES:
                    long.append(f"{_relative(path)}:{node.lineno} {node.name}: {n} lines")
    assert not long, "\n".join(long)


def test_the_executor_takes_episode_descriptions_only():
    with pytest.raises(ValueError, match="expected Episode descriptions"):
        executor.execute([("nominal", "mujoco")])


# ----------------------------------------------------------------------------------------------
# The walk.


class Spy:
    """Counts what went through the Episode and the registry."""

    def __init__(self, monkeypatch):
        self.episodes: list[Episode] = []
        self.policies: list[str] = []
        build, environment, policy_build = Episode.build, Episode.environment, registry.build

        def spy_build(episode, *args, **kwargs):
            self.episodes.append(episode)
            return build(episode, *args, **kwargs)

        def spy_environment(episode, *args, **kwargs):
            self.episodes.append(episode)
            return environment(episode, *args, **kwargs)

        def spy_policy(plan, env):
            self.policies.append(plan.policy)
            return policy_build(plan, env)

        monkeypatch.setattr(Episode, "build", spy_build)
        monkeypatch.setattr(Episode, "environment", spy_environment)
        monkeypatch.setattr(registry, "build", spy_policy)

    def reset(self):
        self.episodes.clear()
        self.policies.clear()


@pytest.fixture
def spy(monkeypatch):
    return Spy(monkeypatch)


def _cli(*argv) -> int:
    return cli.main([str(a) for a in argv])


@pytest.mark.parametrize(
    "argv, policies",
    [
        (("run", "nominal", "--duration", 1, "--no-progress"), {"proposed"}),
        (("run", "case5", "--plant", "mujoco-6dof", "--duration", 1, "--no-progress"), {"inverted"}),
        (("compare", "nominal", "--plants", "mujoco,paper", "--duration", 1, "--no-progress"), {"proposed"}),
        (("montecarlo", "nominal", "--n", 1, "--duration", 1, "--jobs", 1), {"proposed"}),
        (("demo", "--duration", 1, "--no-video", "--no-progress"), {"proposed"}),
    ],
)
def test_every_command_goes_through_the_episode_and_the_registry(argv, policies, spy, tmp_path):
    assert _cli(*argv, "--out", tmp_path / "out") == 0
    assert spy.episodes and all(isinstance(e, Episode) for e in spy.episodes)
    assert set(spy.policies) == policies


def test_trim_goes_through_the_episode(spy, capsys):
    assert _cli("trim", "1:10") == 0  # case 5: no upright trim at 1 m/s, the inverted one
    assert "inverted trim" in capsys.readouterr().out
    assert [e.task for e in spy.episodes] == ["stuck"]


def test_view_goes_through_the_episode_and_the_registry(spy):
    class Handle:
        cam, user_scn = type("Cam", (), {})(), None

        def lock(self):
            import contextlib

            return contextlib.nullcontext()

        def is_running(self):
            return True

        def sync(self):
            pass

        def close(self):
            pass

    calls = []

    def launch(model, data, **kwargs):
        calls.append(model)
        handle = Handle()
        import mujoco

        handle.user_scn = mujoco.MjvScene(model, maxgeom=100)
        return handle

    summary = viewer.view(Episode("nominal", duration=0.1), speed=1e6, launch=launch)
    assert summary.steps == 5 and calls
    assert spy.policies == ["proposed"] and spy.episodes[0].task == "nominal"


def test_conditions_and_the_stall_study_go_through_the_episode_and_the_registry(spy, tmp_path, monkeypatch):
    monkeypatch.setattr(real_conditions, "STALL_TASKS", ("nominal",))
    conditions = real_conditions.CONDITIONS[:1]
    rows = real_conditions.run_conditions(tmp_path, n=1, duration=1.0, conditions=conditions)
    stall = real_conditions.stall_study(tmp_path)
    assert len(rows[conditions[0].name]) == 3 and len(stall) == 1
    assert set(spy.policies) == {"proposed", "smc", "pid"}
    assert all(isinstance(e, Episode) for e in spy.episodes)


def test_the_reproduction_goes_through_the_executor_with_episodes(monkeypatch, tmp_path):
    seen = []

    class Stop(Exception):
        pass

    def execute(episodes, **kwargs):
        seen.extend(episodes)
        raise Stop

    monkeypatch.setattr(executor, "execute", execute)
    with pytest.raises(Stop):
        from xauv_mj.experiments.reproduction import reproduce

        reproduce(tmp_path, quick=True, progress=False)
    assert seen and all(isinstance(e, Episode) for e in seen)
    assert {e.policy for e in seen} == {"proposed", "pid", "smc"}  # the paper's named laws, not auto


def test_gymnasium_goes_through_the_episode_and_the_registry(spy):
    env = gymnasium.make(xauv_gym.env_id("mujoco", "nominal"), task_kwargs={"time_limit": 0.1})
    policy = xauv_gym.make_policy("auto", env)
    obs, _ = env.reset(seed=0)
    assert np.all(np.isfinite(policy(obs)))
    assert [e.task for e in spy.episodes] == ["nominal"] and spy.policies == ["proposed"]


def test_python_goes_through_the_episode_and_the_registry(spy):
    env, policy = Episode("cross_current", "mujoco-6dof").build()
    assert policy.plan.policy == "proposed" and policy.plan.options == {"ilos_gain": 1.0}
    assert spy.policies == ["proposed"]
    with pytest.raises(ValueError, match="unknown policy 'lqr'"):
        registry.make_policy("lqr", env)


def test_results_are_keyed_by_the_description(tmp_path):
    episode = Episode("nominal", duration=0.5)
    (result,) = executor.execute([episode], store=tmp_path)
    stored = json.loads(str(np.load(result.path)["meta"]))
    assert stored["episode"] == episode.to_dict() and stored["name"] == episode.name
    assert episode_module.from_dict(stored["episode"]) == episode
    assert tasks.TASK_NAMES  # the description names a task of the suite
