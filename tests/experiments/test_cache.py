"""The one cache (experiments/cache.py, executor.Store): a bad entry is recomputed with one warning line
naming it; writers never collide."""

import json
import math

import numpy as np
import pytest

from xauv_mj.experiments import cache, executor
from xauv_mj.experiments.reproduction.scenarios import Run, check_errata
from xauv_mj.tasks.scenarios import scenario

RUN = Run(scenario("nominal").with_time_limit(1.0), "pid", "paper").episode  # 51 rows, a few ms to run


def _execute(store):
    """RUN through the executor on ``store``: (its log, whether it ran)."""
    (result,) = executor.execute([RUN], store=store)
    assert result.path == store.path(RUN)
    return result.value, not result.cached


@pytest.fixture
def cached(tmp_path):
    """The reproduction's store (uncompressed logs) holding RUN's valid entry, that entry's path
    and the log."""
    store = executor.Store(tmp_path, compress=False)
    log, ran = _execute(store)
    assert ran
    return store, store.path(RUN), log


def _damage_truncate(path):
    path.write_bytes(path.read_bytes()[:100])


def _damage_empty(path):
    path.write_bytes(b"")


def _damage_overwrite(path):
    path.write_bytes(b"not a zip file at all " * 50)


def _damage_pickled(path):
    np.save(path.open("wb"), np.array([{"a": 1}], dtype=object), allow_pickle=True)


def _resave(path, change):
    with np.load(path) as f:
        data = {k: f[k] for k in f.files}
    change(data)
    np.savez_compressed(path.open("wb"), **data)


def _damage_nan(path):
    def put_nan(data):
        data["error"] = data["error"].copy()
        data["error"][30] = np.nan

    _resave(path, put_nan)


def _damage_short(path):
    _resave(path, lambda data: data.update({k: v[:-1] for k, v in data.items() if v.ndim}))


def _damage_no_column(path):
    _resave(path, lambda data: data.pop("e_z"))


def _entry(key=None, version=None):
    """A damage: the log's cache entry (in its metadata) set to another key or version."""

    def change(data):
        meta = json.loads(str(data["meta"]))
        entry = meta[cache.ENTRY]
        meta[cache.ENTRY] = {"key": key or entry["key"], "version": version or entry["version"]}
        data["meta"] = np.array(json.dumps(meta))

    return lambda path: _resave(path, change)


_damage_other_key = _entry(key="x")
_damage_other_version = _entry(version="y")


def _damage_no_meta(path):
    _resave(path, lambda data: data.pop("meta"))


@pytest.mark.parametrize(
    "damage",
    [
        _damage_truncate,
        _damage_empty,
        _damage_overwrite,
        _damage_pickled,
        _damage_nan,
        _damage_short,
        _damage_no_column,
        _damage_other_key,
        _damage_other_version,
        _damage_no_meta,
    ],
)
def test_a_bad_episode_entry_is_recomputed_with_one_warning_naming_it(cached, damage, capsys):
    store, path, good = cached
    damage(path)
    capsys.readouterr()
    log, ran = _execute(store)
    err = capsys.readouterr().err
    assert ran
    assert (
        err.count("\n") == 1 and str(path) in err and "xauv: warning: recomputing a bad stored result" in err
    )
    for k, v in good.items():
        np.testing.assert_array_equal(log[k], v, err_msg=k)
    # The entry is whole again: the next run reads it silently.
    again, ran = _execute(store)
    assert not ran and capsys.readouterr().err == ""
    np.testing.assert_array_equal(again["error"], good["error"])


def _errata_row(label, ave=0.01):
    return {"reading": label, "AVE": ave, "MAX": 0.02, "final_error": 0.0, "diverged": None}


@pytest.mark.parametrize(
    "content",
    [
        "",
        "{not json",
        json.dumps({"cache_entry": {"key": "errata_T60", "version": "other"}, "value": []}),
        "NaN",  # valid JSON for Python, holding NaN
        "nan-rows",
    ],
)
def test_a_bad_errata_entry_is_recomputed_with_one_warning_naming_it(tmp_path, content, capsys):
    from xauv_mj.experiments.reproduction.scenarios import ERRATA_READINGS

    good = [_errata_row(r.label) for r in ERRATA_READINGS]
    path = tmp_path / "errata_T60_v1.json"
    if content == "nan-rows":
        rows = [dict(r) for r in good]
        rows[3]["AVE"] = float("nan")
        content = json.dumps({"cache_entry": {"key": "errata_T60", "version": "v1"}, "value": rows})
    path.write_text(content)
    value = cache.cached_json(path, "errata_T60", "v1", lambda: good, check_errata)
    err = capsys.readouterr().err
    assert value == good
    assert err.count("\n") == 1 and str(path) in err
    assert (
        cache.cached_json(path, "errata_T60", "v1", lambda: pytest.fail("recomputed"), check_errata) == good
    )
    assert capsys.readouterr().err == ""


def test_an_entry_that_cannot_be_replaced_exits_1_naming_it(tmp_path, capsys):
    """A folder where the first episode's entry belongs: warned about, recomputed, then unwritable."""
    from xauv_mj import cli
    from xauv_mj.experiments.reproduction.scenarios import paper_runs, paper_scenarios

    first = paper_runs(paper_scenarios(quick=True), ("paper",))[0]
    blocker = executor.Store(tmp_path / "cache", compress=False).path(first.episode)
    (blocker / "inside").mkdir(parents=True)
    argv = ["reproduce", "--quick", "--plant", "paper", "--jobs", "1", "--out", str(tmp_path)]
    assert cli.main(argv) == 1
    err = capsys.readouterr().err
    assert f"xauv: warning: recomputing a bad stored result: {blocker} does not decode" in err
    assert "xauv: error: [Errno 21] Is a directory" in err and f"-> '{blocker}'" in err
    assert sorted(p.name for p in (tmp_path / "cache").iterdir()) == [blocker.name]  # no temporary left


def test_writers_and_readers_of_one_key_never_collide(cached):
    """Four threads rewrite one entry 100 times each while the main thread reads it back 200 times."""
    import threading

    store, path, good = cached
    key, version = store.key(RUN), store.version
    failures = []

    def write():
        try:
            for _ in range(100):
                cache.save_log(path, good, key, version)
        except Exception as e:  # a shared temporary name shows as FileNotFoundError here
            failures.append(e)

    threads = [threading.Thread(target=write) for _ in range(4)]
    for t in threads:
        t.start()
    for _ in range(200):
        np.testing.assert_array_equal(cache.load_log(path, key, version)["error"], good["error"])
    for t in threads:
        t.join()
    assert failures == []
    assert sorted(p.name for p in store.folder.iterdir()) == [path.name]


def test_the_errata_readings_give_the_same_rows_in_two_processes(tmp_path):
    """errata_effects(jobs=2) runs the readings in a pool: the rows, in ERRATA_READINGS' order, are
    the serial ones exactly (each reading is one deterministic episode; 4 s keeps it short, and
    leaves the steady-state AVE and MAX NaN: the JSON text compares them too), and so are the rows
    read back from the store."""
    from xauv_mj.experiments.reproduction.scenarios import ERRATA_READINGS, errata_effects

    serial, pooled = errata_effects(tmp_path / "one", 4.0), errata_effects(tmp_path / "two", 4.0, jobs=2)
    assert [r["reading"] for r in pooled] == [r.label for r in ERRATA_READINGS]
    assert json.dumps(pooled) == json.dumps(serial)
    assert len(list((tmp_path / "two").glob("*.json"))) == len(ERRATA_READINGS)
    assert json.dumps(errata_effects(tmp_path / "two", 4.0)) == json.dumps(serial)
    assert all(math.isfinite(r["final_error"]) for r in pooled if r["diverged"] is None)


def test_stored_errata_readings_are_read_back_silently(tmp_path, capsys):
    """A second errata_effects on the same store runs nothing and warns about nothing (55 s: a
    stored reading's statistics must be finite, and the window opens at 50 s)."""
    from xauv_mj.experiments.reproduction.scenarios import errata_effects

    first = errata_effects(tmp_path, 55.0)
    stamps = {p.name: p.stat().st_mtime_ns for p in tmp_path.iterdir()}
    capsys.readouterr()
    again = errata_effects(tmp_path, 55.0)
    assert capsys.readouterr().err == ""
    assert {p.name: p.stat().st_mtime_ns for p in tmp_path.iterdir()} == stamps  # nothing rewritten
    assert json.dumps(again) == json.dumps(first)
