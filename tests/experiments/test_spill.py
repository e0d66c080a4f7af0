"""Long logs kept on disk (spill.py): the same log, statistics and file as one held in memory,
with memory bounded by the rows held (the 20,000 s figure is in docs/benchmarks.md)."""

import pickle

import numpy as np
import pytest

from xauv_mj.experiments import executor, spill
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.logs import EpisodeLog, EpisodeRecorder, steady_state_statistics


@pytest.fixture(scope="module")
def held():
    """A 60 s episode (3001 rows, the steady-state window from 50 s) logged in memory."""
    (result,) = executor.execute([Episode("case1", "paper", "proposed", duration=60.0)])
    return result.value


def test_a_spilled_episode_saves_the_log_and_statistics_of_one_in_memory(held, tmp_path, monkeypatch):
    # 200 rows in memory, chunks of 333 rows read back: the rows cross both boundaries many times.
    monkeypatch.setattr(EpisodeRecorder, "SPILL_ROWS", 200)
    monkeypatch.setattr(EpisodeRecorder, "CHUNK", 64)
    monkeypatch.setattr(spill, "CHUNK_ROWS", 333)
    (result,) = executor.execute([Episode("case1", "paper", "proposed", duration=60.0)], store=tmp_path)
    spilled = result.value
    assert isinstance(spilled.data, spill.SpilledColumns) and spilled.n_steps == held.n_steps == 3001
    saved = EpisodeLog.load(result.path)  # np.load reads the streamed file as any other
    assert sorted(saved) == sorted(held)
    for name in held:
        np.testing.assert_array_equal(saved[name], held[name], err_msg=name)  # the same floats
    # Chunked sums differ from numpy's pairwise ones in the last bits only: 1e-12 relative.
    ours, theirs = spilled.meta["statistics"], held.meta["statistics"]
    assert ours.keys() == theirs.keys()
    for key, value in theirs.items():
        assert ours[key] == pytest.approx(value, rel=1e-12, abs=1e-15), key
    assert steady_state_statistics(spilled) == pytest.approx(steady_state_statistics(held), rel=1e-12)


def test_in_memory_statistics_are_numpys_exactly(held):
    t, error = held["t"], held["error"]
    window = error[t >= 50.0 - 1e-9]
    s = steady_state_statistics(held, 50.0)
    assert s["AVE"] == float(np.mean(window)) and s["STDEV"] == float(np.std(window))
    assert s["MAX"] == float(window.max()) and s["final_error"] == float(error[-1])


def test_spilled_columns_append_read_back_and_travel_as_arrays():
    columns = spill.SpilledColumns({"t": (), "fins": (4,)})
    for start in (0, 5):
        columns.append({"t": np.arange(start, start + 5.0), "fins": np.ones((5, 4)) * start})
    np.testing.assert_array_equal(columns["t"], np.arange(10.0))
    assert columns["fins"].shape == (10, 4) and columns["fins"][7, 2] == 5.0
    chunks = list(columns.chunks(["t"], rows=4))
    assert [len(c["t"]) for c in chunks] == [4, 4, 2]
    copied = pickle.loads(pickle.dumps(columns))  # a pool worker's result: plain arrays
    assert isinstance(copied, dict) and np.array_equal(copied["t"], columns["t"])
    with pytest.raises(ValueError, match="every column"):
        columns.append({"t": np.zeros(2)})
