"""The 6-DOF section's scheduling: the map in chunks on the executor's pool, back in order; the
episodes started longest first, the results in the specs' order."""

import math

import pytest

from xauv_mj.errors import DivergenceError
from xauv_mj.experiments import executor
from xauv_mj.experiments.measures import SUMMARY
from xauv_mj.experiments.reproduction import six_dof

# Costs: the simulated time, 1.7 times over inverted or map-decided (auto): 600 s inverted (1020),
# 600 s (600), 100 s inverted (170), 100 s auto (170), 150 s (150), 100 s (100) twice.
SPECS = [
    {"stuck": {"1": 10.0}, "speed": 1.0, "time_limit": 100.0},
    {"stuck": {"1": 10.0}, "speed": 1.0, "time_limit": 150.0},
    {"stuck": {"1": 30.0}, "speed": 1.0, "time_limit": 100.0, "inverted": True},
    {"stuck": {"1": 10.0}, "speed": 1.0, "time_limit": 600.0},
    {"stuck": {"1": 20.0}, "speed": 1.0, "time_limit": 100.0},
    {"stuck": {"1": 30.0}, "speed": 1.0, "time_limit": 600.0, "inverted": True},
    {"stuck": {"1": -10.0}, "speed": 1.0, "time_limit": 100.0, "auto": True},
]
LONGEST_FIRST = [5, 3, 2, 6, 1, 0, 4]  # the ties in the specs' order (a stable sort)


class _RecordingExecutor:
    """An executor.execute that runs nothing: it records the episodes in the order it is given them
    and returns a SUMMARY-like row per episode whose numbers say which spec it was."""

    def __init__(self, flown_by_auto="trim_schedule", status="ok"):
        self.names = {six_dof.spec_episode(s).name: i for i, s in enumerate(SPECS)}
        self.flown_by_auto, self.status = flown_by_auto, status
        self.calls = []

    def __call__(self, episodes, *, measure=None, store=None, jobs=1):
        self.calls.append((list(episodes), measure, store, jobs))
        results = []
        for e in episodes:
            i = float(self.names[e.name])
            flown = self.flown_by_auto if e.policy == "auto" else e.policy
            row = {"name": e.name, "status": self.status, "message": "boom", "flown": flown, "AVE": i}
            row.update(AVE_150=i + 0.1, AVE_last_150=i + 0.2, MAX_y=i + 0.3, final_error=i + 0.4)
            row["AVE_vertical"] = i + 0.5
            results.append(executor.Result(e, row, None, False))
        return results


@pytest.fixture
def grid(monkeypatch):
    """six_dof_results on SPECS: no map computed, the episodes handed to a _RecordingExecutor."""
    monkeypatch.setattr(six_dof, "compute_map", lambda cache, jobs, quick: [{"feasible": True}])
    monkeypatch.setattr(six_dof, "map_specs", lambda rows, quick: SPECS[:4])
    monkeypatch.setattr(six_dof, "fixed_specs", lambda quick: SPECS[4:])

    def run(tmp_path, **recording):
        fake = _RecordingExecutor(**recording)
        monkeypatch.setattr(six_dof.executor, "execute", fake)
        return fake, six_dof.six_dof_results(tmp_path, jobs=2, quick=True)

    return run


def test_runs_start_longest_first_and_return_in_the_specs_order(grid, tmp_path):
    fake, results = grid(tmp_path)
    ((episodes, measure, store, jobs),) = fake.calls  # one executor call for every episode
    assert [fake.names[e.name] for e in episodes] == LONGEST_FIRST
    assert measure is SUMMARY and store == tmp_path / "cache" / "six_dof" and jobs == 2
    runs = results["runs"]
    assert [{k: r[k] for k in s} for r, s in zip(runs, SPECS)] == SPECS  # each run with its spec
    assert [r["mean"] for r in runs] == [float(i) for i in range(len(SPECS))]  # and its own numbers
    for r in runs:
        assert r["mean_to_150"] == pytest.approx(r["mean"] + 0.1)
        assert r["mean_last_150"] == pytest.approx(r["mean"] + 0.2)
        assert r["max_lateral"] == pytest.approx(r["mean"] + 0.3)
        assert r["final"] == pytest.approx(r["mean"] + 0.4)
        assert r["vertical_mean"] == pytest.approx(r["mean"] + 0.5)
    assert results["case_trims"] == []  # quick: no fast cases
    # the policy each spec is flown by
    policies = [six_dof.spec_episode(s).policy for s in SPECS]
    assert policies == ["trim_schedule"] * 2 + [
        "inverted",
        "trim_schedule",
        "trim_schedule",
        "inverted",
        "auto",
    ]


def test_a_map_decided_run_that_auto_flew_otherwise_is_an_error(grid, tmp_path):
    with pytest.raises(
        RuntimeError,
        match=r"auto flew 'proposed' \(level entry None\) on stuck_.* the map says 'trim_schedule'",
    ):
        grid(tmp_path, flown_by_auto="proposed")


def test_a_diverged_grid_run_is_a_divergence_naming_it(grid, tmp_path):
    with pytest.raises(DivergenceError, match="the 6-DOF grid run stuck_.* diverged: boom"):
        grid(tmp_path, status="diverged")


def test_map_chunks_come_back_in_order_whatever_order_they_finish_in(monkeypatch, tmp_path):
    """The map is computed in chunks (per speed, every _MAP_CHUNKS-th stuck set) on the executor's
    pool, which yields them as they finish; the rows are in the chunks' order all the same, and a
    second call reads the map back from the cache, computing nothing."""
    calls = []

    def finishing_backwards(function, items, *, jobs=1):
        calls.append(jobs)
        return iter([function(item) for item in reversed(items)])

    def trim_map(speeds, sets):
        return [{"speed": speeds[0], "stuck": s, "feasible": True} for s in sets]

    monkeypatch.setattr(six_dof, "trim_map", trim_map)
    monkeypatch.setattr(six_dof.executor, "map_unordered", finishing_backwards)
    rows = six_dof.compute_map(tmp_path, jobs=2, quick=False)
    sets = six_dof.stuck_sets()
    expected = [
        (u, s)
        for u in six_dof.SPEEDS
        for i in range(six_dof._MAP_CHUNKS)
        for s in sets[i :: six_dof._MAP_CHUNKS]
    ]
    assert [(r["speed"], {int(k): v for k, v in r["stuck"].items()}) for r in rows] == expected
    assert all(isinstance(k, str) for r in rows for k in r["stuck"])  # JSON's keys, as stored
    assert calls == [2]
    assert six_dof.compute_map(tmp_path, jobs=2, quick=False) == rows and calls == [2]  # cached


def test_the_pool_runs_every_item_once_in_this_process_or_in_workers():
    """map_unordered with one job runs in this process, in order; with two, on a process pool
    (spawned interpreters), every item once, in the order they finish."""
    items = list(range(12))
    assert list(executor.map_unordered(math.factorial, items, jobs=1)) == [math.factorial(k) for k in items]
    pooled = list(executor.map_unordered(math.factorial, items, jobs=2))
    assert sorted(pooled) == [math.factorial(k) for k in items]
    assert list(executor.map_unordered(math.factorial, [], jobs=2)) == []
    with pytest.raises(ValueError, match="jobs must be a whole number >= 1, got 0"):
        list(executor.map_unordered(math.factorial, items, jobs=0))
    with pytest.raises(ValueError, match="unknown backend 'ray'"):
        list(executor.map_unordered(math.factorial, items, backend="ray"))


def test_the_grid_is_the_map_decided_runs_then_the_fixed_ones():
    """grid_specs keeps its order (the report's): the map's singles and pairs, then the rest; the
    fixed part does not read the map (16 runs in full, the nominal and case-2 ones in --quick)."""
    rows = [
        {"stuck": {"1": 10.0}, "speed": 1.0, "feasible": True, "branch": "upright"},
        {"stuck": {"1": 30.0}, "speed": 1.0, "feasible": True, "branch": "inverted"},
        {"stuck": {"1": 0.0, "2": 15.0}, "speed": 1.0, "feasible": True, "branch": "upright"},
        {"stuck": {"1": 30.0, "2": 30.0}, "speed": 1.0, "feasible": False},
        {"stuck": {"1": 10.0}, "speed": 1.5, "feasible": True, "branch": "upright"},
    ]
    decided = six_dof.map_specs(rows, quick=False)
    assert [s["stuck"] for s in decided] == [{"1": 10.0}, {"1": 30.0}, {"1": 0.0, "2": 15.0}]
    assert [s.get("inverted", False) for s in decided] == [False, True, False]
    assert all(s["auto"] for s in decided)  # flown by auto, which takes the map's mode
    assert six_dof.grid_specs(rows, False) == decided + six_dof.fixed_specs(False)
    assert len(six_dof.fixed_specs(False)) == 16
    assert [s.get("disturbance") for s in six_dof.fixed_specs(True)] == [0, 2]
