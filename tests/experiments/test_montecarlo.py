"""Monte Carlo: resumes without repeating work, same rows with 1 and 2 jobs and on Dask, failures kept."""

import json
import math

import numpy as np
import pytest

from xauv_mj import cli
from xauv_mj.experiments import cache, executor, mc_summary
from xauv_mj.experiments import montecarlo as mc
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.measures import SUMMARY
from xauv_mj.experiments.simulate import simulate

DURATION = 50.5  # s: just past the 50 s start of the steady-state window, so AVE and MAX exist


def _episodes(n=2, policies=("proposed",)):
    return mc.plan("uncertain", n, policies=policies, duration=DURATION)


def _comparable(rows):
    """Rows without the wall time (the only field that depends on where an episode ran)."""
    return sorted(json.dumps({k: v for k, v in r.items() if k != "wall_time"}, sort_keys=True) for r in rows)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    return out, mc.run(_episodes(), out, jobs=1)


def test_resume_runs_only_the_missing_episodes(serial, tmp_path):
    out, rows = serial
    assert [r["status"] for r in rows] == ["ok", "ok"]
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / mc.EPISODE_DIR).iterdir()}
    new = []
    more = mc.run(_episodes(3), out, jobs=1, on_row=new.append)
    assert [r["seed"] for r in new] == [2]  # only the missing seed ran
    assert len(more) == 3 and _comparable(more[:2]) == _comparable(rows)
    for p in (out / mc.EPISODE_DIR).iterdir():
        if p.name in stamps:
            assert p.stat().st_mtime_ns == stamps[p.name]  # finished files were not rewritten
    # Seeds differ in what they draw, and the draw reaches the result.
    assert len({r["AVE"] for r in more}) == 3 and all(r["largest_perturbation"] > 0 for r in more)


def test_two_jobs_give_the_rows_of_one(serial, tmp_path):
    _, rows = serial
    assert _comparable(mc.run(_episodes(), tmp_path, jobs=2)) == _comparable(rows)


def test_dask_backend_on_a_real_local_cluster_gives_the_same_rows(serial, tmp_path):
    pytest.importorskip("distributed")
    _, rows = serial
    assert _comparable(mc.run(_episodes(), tmp_path, jobs=2, backend="dask")) == _comparable(rows)


def test_a_diverging_episode_is_a_failure_with_its_seed_and_the_others_finish(tmp_path):
    fine = Episode("nominal", "mujoco", "proposed", 0, DURATION)
    # launched pitching at 20 rad/s: the quadratic pitch damping's acceleration overflows in 0.02 s
    wild = Episode(
        "nominal", "mujoco", "proposed", 7, DURATION, options={"initial_state": (0, 10, 0, 1.5, 0, 20.0)}
    )
    rows = mc.run([wild, fine], tmp_path, jobs=1)
    by_seed = {r["seed"]: r for r in rows}
    assert by_seed[7]["status"] == "diverged" and "diverged" in by_seed[7]["message"]
    assert by_seed[0]["status"] == "ok"
    summary = mc_summary.summarize(rows)
    assert len(summary) == 1 and summary[0]["diverged_seeds"] == [7] and summary[0]["failure_rate"] == 0.5
    assert summary[0]["AVE_median"] == pytest.approx(by_seed[0]["AVE"])  # quantiles of the survivors only
    mc_summary.write_outputs(tmp_path, rows)
    assert "| 7 |" in (tmp_path / "summary.md").read_text()
    assert "diverged" in (tmp_path / "results.csv").read_text()


def test_summary_quantiles_and_failures_known_answer():
    rows = [
        dict(plant="p", task="t", policy="c", seed=k, status="ok", AVE=0.01 * (k + 1), MAX=0.01 * (k + 1))
        for k in range(100)
    ]
    rows[99]["MAX"] = 2.0  # lost the path: beyond one hull length
    (s,) = mc_summary.summarize(rows)
    assert s["failure_rate"] == 0.01 and s["failed_seeds"] == [99]
    # 99 survivors with AVE 0.01 .. 0.99: the median is the 50th, 0.50 m.
    assert s["AVE_median"] == pytest.approx(0.50)
    assert s["AVE_p95"] == pytest.approx(0.01 + 0.95 * 0.98)  # numpy's linear interpolation
    assert math.isclose(s["MAX_p99"], 0.01 + 0.99 * 0.98)


@pytest.mark.parametrize(
    "argv, named",
    [
        (["montecarlo", "nominal", "--n", "0"], "0"),
        (["montecarlo", "nominal", "--n", "2", "--uncertainty", "1.5"], "1.5"),
        (["montecarlo", "nominal", "--n", "2", "--current", "nan,0,0"], "nan"),
        (["montecarlo", "nominal", "--n", "2", "--jobs", "0"], "0"),
    ],
)
def test_bad_input_exits_2_naming_the_value(argv, named, tmp_path, capsys):
    assert cli.main([*argv, "--out", str(tmp_path), "--duration", "1"]) == 2
    assert named in capsys.readouterr().err


def test_the_episode_errors_are_the_true_ones_under_realistic_sensors():
    # With realistic sensors the observed position is a noisy estimate (0.2 m acoustic fix); the
    # Monte Carlo's e_x, e_z must come from the physics, so on the planar plant their norm is the
    # task's true error to rounding, where the observed ones would differ by centimetres.
    (episode,) = mc.plan(
        "nominal", 1, plants=("mujoco",), policies=("proposed",), sensors="realistic", duration=5.0
    )
    arrays = simulate(episode, record="tracking").tracking
    np.testing.assert_allclose(np.hypot(arrays["e_x"], arrays["e_z"]), arrays["error"], atol=1e-12)


def test_a_row_with_a_sensor_preset_option_is_stored_as_json(tmp_path):
    # A sweep passes a SensorPreset (with an infinite servo limit) as the episodes' sensors; its row
    # is written as JSON with the preset's fields, and a rerun finds it (resume).
    from xauv_mj.sensors.presets import scaled_noise

    preset = scaled_noise("realistic", 0.1, servo_rate_limit=math.inf)
    episodes = mc.plan("nominal", 1, policies=("proposed",), sensors=preset, duration=0.5)
    (row,) = mc.run(episodes, tmp_path)
    assert row["status"] == "ok"
    assert row["episode"]["sensors"]["fix_noise"] == pytest.approx(0.02)
    assert row["episode"]["sensors"]["servo_rate_limit"] == "inf"
    assert mc.stored(tmp_path, episodes) == 1


def test_rows_name_the_policy_and_what_it_flew(serial):
    _, rows = serial
    for row in rows:
        assert row["policy"] == "proposed" and row["flown"] == "proposed" and "controller" not in row
        assert row["options"] == {} and row["task"] == "uncertain" and row["plant"] == "mujoco"
    (auto,) = mc.plan("uncertain", 1, duration=DURATION)  # the default policy is auto
    assert auto.policy == "auto"


def _not_json(store, episode, row):
    store.path(episode).write_text("{not json")


def _other_version(store, episode, row):
    cache.save_json(store.path(episode), store.key(episode), "another version", row)


def _other_key(store, episode, row):
    cache.save_json(store.path(episode), store.key(episode.replace(seed=99)), store.version, row)


def _not_a_row(store, episode, row):
    cache.save_json(store.path(episode), store.key(episode), store.version, dict(row, AVE="small"))


def _truncated(store, episode, row):
    cache.save_json(store.path(episode), store.key(episode), store.version, row)
    with open(store.path(episode), "r+b") as f:
        f.truncate(40)  # a write cut short: `truncate -s 40`


def _empty(store, episode, row):
    store.path(episode).write_bytes(b"")


def _an_empty_object(store, episode, row):
    store.path(episode).write_text("{}")


def _nan_error(store, episode, row):
    assert row["samples"] > 0  # NaN is a row's value only where its window is empty
    cache.save_json(store.path(episode), store.key(episode), store.version, dict(row, AVE=math.nan))


def _seed_edited(store, episode, row):
    """The row's seed changed by hand, its key left: it would count as the other seed's result."""
    edited = dict(row, seed=row["seed"] + 1, episode=dict(row["episode"], seed=row["seed"] + 1))
    cache.save_json(store.path(episode), store.key(episode), store.version, edited)


@pytest.mark.parametrize(
    "damage",
    [
        _not_json,
        _other_version,
        _other_key,
        _not_a_row,
        _truncated,
        _empty,
        _an_empty_object,
        _nan_error,
        _seed_edited,
    ],
)
def test_a_bad_stored_row_is_recomputed_with_a_warning_naming_it(serial, tmp_path, damage, capsys):
    """Rows are cache entries: one written through the Store is read back, not run; one that does not
    decode, is for another code version or episode, or is no SUMMARY row is run again, with one
    warning line naming its file."""
    _, rows = serial
    episodes = _episodes()
    store = executor.Store(tmp_path / mc.EPISODE_DIR, SUMMARY)
    store.save(episodes[0], rows[0])
    damage(store, episodes[1], rows[1])
    capsys.readouterr()
    assert mc.stored(tmp_path, episodes) == 1  # counted as missing, and named once, when read to run
    new = []
    again = mc.run(episodes, tmp_path, on_row=new.append)
    err = capsys.readouterr().err
    assert [r["seed"] for r in new] == [1]  # only the damaged row ran
    assert err.count("\n") == 1 and str(store.path(episodes[1])) in err
    assert "xauv: warning: recomputing a bad stored result" in err
    assert _comparable(again) == _comparable(rows)
    assert mc.stored(tmp_path, episodes) == 2 and capsys.readouterr().err == ""
