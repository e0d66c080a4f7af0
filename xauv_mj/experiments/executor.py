"""The one executor: episode descriptions run in this process, on a local process pool or on Dask.

:func:`execute` runs a list of :class:`~xauv_mj.experiments.episode.Episode`, keeping of each
either its whole log or a :class:`~xauv_mj.experiments.measures.Measure` of it, and stores every
result in a folder as it finishes (one file per episode, named by it, holding its key and the
code version: xauv_mj/experiments/cache.py). Rerun, it reads back what is stored and valid and
runs only the rest (``resume``). :func:`map_unordered` is the one place that builds a pool: a
``multiprocessing`` pool of fresh interpreters, terminated when the run stops, or a Dask cluster (``pip install
".[cluster]"``: an existing scheduler at ``scheduler``, e.g. ``tcp://host:8786``, or a
``LocalCluster`` of ``jobs`` single-threaded workers). Dask rather than Ray: pure-Python wheels
of a few MB, a LocalCluster that starts in seconds on a 2-core machine and in CI, and a futures
API (map, as_completed, cancel), so both backends are one loop over results as they finish.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import numbers
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from xauv_mj.experiments import cache, progress, signals
from xauv_mj.experiments.episode import Episode, from_dict
from xauv_mj.experiments.files import ensure_writable_dir
from xauv_mj.experiments.logs import EpisodeLog
from xauv_mj.experiments.measures import Measure
from xauv_mj.experiments.simulate import simulate

BACKENDS = ("local", "dask")


def check_jobs(jobs) -> int:
    """``jobs`` as an int >= 1; ValueError naming it otherwise."""
    if isinstance(jobs, bool) or not isinstance(jobs, numbers.Integral) or jobs < 1:
        raise ValueError(f"jobs must be a whole number >= 1, got {jobs!r}")
    return int(jobs)


def check_backend(backend: str, scheduler: str | None = None) -> str:
    """``backend`` if it is one of :data:`BACKENDS` and ``scheduler`` fits it; else ValueError."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; expected one of {list(BACKENDS)}")
    if scheduler is not None and backend != "dask":
        raise ValueError(f"a scheduler address ({scheduler!r}) needs the dask backend")
    return backend


def map_unordered(
    function: Callable[[Any], Any],
    items: Sequence[Any],
    *,
    jobs: int = 1,
    backend: str = "local",
    scheduler: str | None = None,
) -> Iterator[Any]:
    """``function(item)`` for every item, yielded in the order they finish: in this process
    (``local`` with one job), on a process pool or on Dask."""
    jobs = check_jobs(jobs)
    check_backend(backend, scheduler)
    if not items:
        return
    if backend == "dask":
        yield from _dask(function, items, jobs, scheduler)
    elif jobs == 1:
        for item in items:
            yield function(item)
    else:
        yield from _processes(function, items, jobs)


def _processes(function, items: Sequence[Any], jobs: int) -> Iterator[Any]:
    """``function`` over ``items`` on a pool of fresh interpreters (spawn: no MuJoCo or GL state
    inherited through fork) that ends with the loop: stopped or finished, the workers are
    terminated at once (queued items are dropped; what was kept is kept), and a worker ends by
    itself if this process dies (xauv_mj/experiments/signals.py)."""
    context = multiprocessing.get_context("spawn")
    pool = context.Pool(min(jobs, len(items)), initializer=signals.worker_started, initargs=(os.getpid(),))
    try:
        yield from pool.imap_unordered(function, items, chunksize=1)
    finally:
        pool.terminate()
        pool.join()


def _dask(function, items, jobs: int, scheduler: str | None) -> Iterator[Any]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ModuleNotFoundError:
        raise ValueError('the dask backend needs Dask distributed: pip install ".[cluster]"') from None
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=min(jobs, len(items)),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=40,
        )
    client = Client(cluster if cluster is not None else scheduler)
    futures = []
    try:
        _await_workers(client, scheduler)
        futures = client.map(function, items, pure=False)
        for future in as_completed(futures):
            yield future.result()
            future.release()
    finally:
        client.cancel(futures)  # stopped: the queued items are dropped; what was kept is kept
        client.close()
        if cluster is not None:
            cluster.close()


def _await_workers(client, scheduler: str | None, every: float = progress.LINE_SECONDS) -> None:
    """Wait for the cluster to have a worker, saying every ``every`` s that it has none."""
    while True:
        try:
            client.wait_for_workers(1, timeout=every)
            return
        except TimeoutError:  # distributed's WorkerStartTimeoutError is one
            where = scheduler or "the local cluster"
            print(f"xauv: waiting for a Dask worker at {where}", file=sys.stderr, flush=True)


# ----------------------------------------------------------------------------------------------
# Stored results.


@dataclasses.dataclass(frozen=True)
class Store:
    """A folder of results, one file per episode named by it: logs (``<name>.npz``) or the values
    of ``measure`` (``<name>.json``), each holding its key and the code version that made it."""

    folder: Path
    measure: Measure | None = None
    compress: bool = True  # logs: compressed (results to keep) or not (a cache written while workers run)
    version: str = dataclasses.field(init=False)  # the code version its results are valid for

    def __post_init__(self):
        object.__setattr__(self, "folder", ensure_writable_dir(self.folder))
        module = () if self.measure is None else (self.measure.compute.__module__,)
        object.__setattr__(self, "version", cache.code_version(*module))

    def path(self, episode: Episode) -> Path:
        return self.folder / f"{episode.name}.{'npz' if self.measure is None else 'json'}"

    def partial_path(self, episode: Episode) -> Path:
        """Where an interrupted episode's log keeps the rows it had."""
        return self.folder / f"{episode.name}.partial.npz"

    def key(self, episode: Episode) -> str:
        return f"{episode.key}|{'log' if self.measure is None else self.measure.name}"

    def load(self, episode: Episode, *, warn: bool = True) -> Any:
        """The stored, valid result of ``episode``, or None (with a warning line naming a bad file
        there, unless ``warn`` is False: the next load will say it)."""
        path = self.path(episode)
        if not path.exists():
            return None
        try:
            if self.measure is None:
                return cache.load_log(path, self.key(episode), self.version)
            value = cache.load_json(path, self.key(episode), self.version, self.measure.check)
            _check_names(path, value, episode)
            return value
        except cache.CacheEntryError as e:
            if warn:
                cache.warn_recompute(e)
            return None

    def save(self, episode: Episode, value: Any) -> Path:
        """Store ``value``, the result of ``episode``; a partial log it left is removed."""
        path = self.path(episode)
        if self.measure is None:
            cache.save_log(path, value, self.key(episode), self.version, compress=self.compress)
        else:
            cache.save_json(path, self.key(episode), self.version, value)
        self.partial_path(episode).unlink(missing_ok=True)
        return path


def _check_names(path: Path, value: Any, episode: Episode) -> None:
    """CacheEntryError unless a stored row's own fields name ``episode`` (a row edited by hand
    or copied from another episode's file is not its result)."""
    if not isinstance(value, dict):
        return
    expected = dict(name=episode.name, plant=episode.plant, task=episode.task, policy=episode.policy)
    expected["seed"] = episode.seed
    for key, want in expected.items():
        if key in value and value[key] != want:
            raise cache.CacheEntryError(f"{path} holds {key} {value[key]!r}, not this episode's {want!r}")
    if "episode" in value:
        try:
            stored = from_dict(value["episode"])
        except ValueError as e:
            raise cache.CacheEntryError(f"{path}: {e}") from None
        if stored != episode:
            raise cache.CacheEntryError(f"{path} describes {stored!r}, not {episode!r}")


@dataclasses.dataclass(frozen=True)
class Result:
    """One episode's result: the log (no measure) or the measure's value, its file and whether it
    was read back from the store instead of run."""

    episode: Episode
    value: Any
    path: Path | None
    cached: bool


def _work(args: tuple[Episode, Measure | None, str]) -> Any:
    """Run one episode (in a worker): its log, or ``measure`` of it."""
    episode, measure, errors = args
    record = "log" if measure is None else measure.record
    outcome = simulate(episode, record=record, errors=errors)
    return outcome.log if measure is None else measure.compute(outcome)


def _check_unique(episodes: Sequence[Episode]) -> None:
    """ValueError if two different episodes share a name (their results would overwrite each other)."""
    seen: dict[str, Episode] = {}
    for e in episodes:
        if not isinstance(e, Episode):
            raise ValueError(f"expected Episode descriptions, got {e!r}")
        other = seen.setdefault(e.name, e)
        if other != e:
            raise ValueError(f"two episodes share the name {e.name!r}: {other!r} and {e!r}")


def execute(
    episodes: Sequence[Episode],
    *,
    measure: Measure | None = None,
    store: str | os.PathLike | Store | None = None,
    resume: bool = True,
    jobs: int = 1,
    backend: str = "local",
    scheduler: str | None = None,
    progress: bool = False,
    on_result: Callable[[Result], None] | None = None,
    video: Any = None,
) -> list[Result]:
    """Run ``episodes``, keeping each one's log or its ``measure``; the results in their order.

    ``store`` (a folder) keeps every result as it finishes; with ``resume`` the valid ones already
    there are read back instead of run. ``progress`` shows a bar on stderr (of the steps for one
    episode in this process, else of the episodes); ``on_result`` is called as each result
    arrives. Without a measure an episode that diverges raises DivergenceError (its rows kept in
    the store as ``<name>.partial.npz``); with one it is a result of status "diverged".
    ``video`` (VideoOptions) films every episode into the store (in this process).
    """
    _check_unique(episodes)
    jobs = check_jobs(jobs)
    check_backend(backend, scheduler)
    if video is not None and store is None:
        raise ValueError("a video needs an output folder (store)")
    if store is not None and not isinstance(store, Store):
        store = Store(Path(store), measure)
    results: dict[str, Result] = {}
    todo = []
    for e in dict.fromkeys(episodes):
        value = store.load(e) if store is not None and resume else None
        if value is None:
            todo.append(e)
        else:
            results[e.name] = Result(e, value, store.path(e), True)
            if on_result is not None:
                on_result(results[e.name])

    def keep(e: Episode, value: Any, path: Path | None = None) -> None:
        if store is not None and path is None:
            with signals.held():  # a finished result is written whole, whatever signal comes
                path = store.save(e, value)
        results[e.name] = Result(e, value, path, False)
        if on_result is not None:
            on_result(results[e.name])

    if jobs == 1 and backend == "local":
        _in_process(todo, measure, store, progress, video, keep)
    else:
        _in_pool(todo, measure, jobs, backend, scheduler, progress, keep)
    return [results[e.name] for e in episodes]


def _in_process(todo, measure, store, show: bool, video, keep) -> None:
    """Run ``todo`` one after another in this process (partial logs kept, a step bar for one)."""
    bar = progress.bar(len(todo), "episodes", "ep") if show and len(todo) > 1 else None
    try:
        for e in todo:
            _run_here(e, measure, store, show and len(todo) == 1, video, keep)
            if bar is not None:
                bar.update()
    finally:
        if bar is not None:
            bar.close()


def _run_here(e: Episode, measure, store, step_bar: bool, video, keep) -> None:
    """One episode in this process: its measure, or its log, kept the moment its last step is
    done (the statistics and the file with the stop signals held) and its rows kept as
    ``<name>.partial.npz`` where it is interrupted or fails before."""
    if measure is not None:
        keep(e, _work((e, measure, "record")))
        return
    on_partial = on_log = None
    if store is not None:

        def on_partial(log: EpisodeLog) -> None:
            log.save(store.partial_path(e))

        def on_log(log: EpisodeLog) -> None:
            keep(e, log, store.save(e, log))

    film = None if video is None else (video, store.folder / f"{e.name}.mp4")
    outcome = simulate(e, record="log", video=film, progress=step_bar, on_partial=on_partial, on_log=on_log)
    if store is None:
        keep(e, outcome.log)


def _in_pool(todo, measure, jobs, backend, scheduler, show: bool, keep) -> None:
    """Run ``todo`` on a pool; each result kept as it arrives."""
    bar = progress.bar(len(todo), "episodes", "ep") if show and todo else None
    errors = "raise" if measure is None else "record"
    by_name = {e.name: e for e in todo}
    items = [(e, measure, errors) for e in todo]
    results = map_unordered(_named, items, jobs=jobs, backend=backend, scheduler=scheduler)
    try:
        for name, value in results:
            keep(by_name[name], value)
            if bar is not None:
                bar.update()
    finally:
        results.close()  # the pool ends here, not whenever the generator is collected
        if bar is not None:
            bar.close()


def _named(args) -> tuple[str, Any]:
    """(the episode's name, :func:`_work` of it): results arrive in the order they finish."""
    return args[0].name, _work(args)


__all__ = ["BACKENDS", "Result", "Store", "check_backend", "check_jobs", "execute", "map_unordered"]
