"""The reproduction's episode cache and process pool: each episode runs once per version of the code.

A cached episode is valid for the simulation code that made it: :func:`code_version` hashes the
vehicle, control, tasks, models, the runner and the reproduction's episode definitions, and not the
claims, figure and report code, which only read the logs. Every entry stores the key and the code
version it was made for, and is validated on load (:func:`load_log`, :func:`cached_json`): an entry
that does not decode, is for another run or version, or fails its check (missing columns, wrong
length, NaN) is recomputed, with one warning line on stderr naming the file.
"""

from __future__ import annotations

import concurrent.futures as futures
import hashlib
import io
import json
import pathlib
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

import xauv_mj
from xauv_mj import models, tasks
from xauv_mj.experiments.files import atomic_write_bytes, atomic_write_text
from xauv_mj.experiments.reproduction.scenarios import Run, check_episode_log

Log = dict[str, np.ndarray]
_SOURCE_SUFFIXES = (".py", ".xml", ".obj", ".stl")
_ENTRY = "cache_entry"  # the .npz member (and JSON field) holding {"key": ..., "version": ...}


class CacheEntryError(ValueError):
    """A cache entry that cannot be used; the message names its file and says why."""


def _simulation_sources() -> dict[str, pathlib.Path]:
    """The files of the simulation code by a name that does not depend on where they are installed."""
    package = pathlib.Path(xauv_mj.__file__).resolve().parent
    names = ["__init__.py", "errors.py", "experiments/runner.py", "experiments/logs.py"]
    names += ["experiments/reproduction/scenarios.py", "experiments/reproduction/faults.py"]
    names += ["experiments/reproduction/six_dof.py", "experiments/trim_map.py"]  # the 6-DOF grid
    files = {name: package / name for name in names}
    roots = {"vehicle": package / "vehicle", "sensors": package / "sensors", "control": package / "control"}
    # tasks/ and models/ sit beside the package in a checkout (symlinked in) and inside it once installed.
    roots.update(
        {m.__name__.rsplit(".", 1)[1]: pathlib.Path(m.__path__[0]).resolve() for m in (tasks, models)}
    )
    for label, root in roots.items():
        for f in sorted(root.rglob("*")):
            if f.suffix in _SOURCE_SUFFIXES and "__pycache__" not in f.parts:
                files[f"{label}/{f.relative_to(root).as_posix()}"] = f
    return files


def code_version() -> str:
    """A hash of the simulation code (see the module docstring): cached episodes are valid only for it."""
    h = hashlib.sha256()
    for name, f in sorted(_simulation_sources().items()):
        h.update(name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def cache_path(cache_dir: pathlib.Path, run: Run, version: str) -> pathlib.Path:
    """The file that holds ``run``'s log for code ``version``."""
    return cache_dir / f"{run.key}_{version}.npz"


def save_log(path: pathlib.Path, log: Log, key: str, version: str) -> None:
    """Write ``log`` (named arrays) as .npz with its ``key`` and code ``version``, atomically."""
    buf = io.BytesIO()
    entry = np.array(json.dumps({"key": key, "version": version}))
    # Uncompressed: the main process saves every episode while the workers run, and compressing a
    # 3.6 MB log took it 0.11 s for 23 % less disk (floats barely compress): 12 s of a cold run.
    np.savez(buf, **{k: np.asarray(v) for k, v in log.items()}, **{_ENTRY: entry})
    atomic_write_bytes(path, buf.getvalue())


def load_log(path: pathlib.Path, key: str, version: str) -> Log:
    """The named arrays :func:`save_log` stored at ``path`` for ``key`` and ``version``.

    CacheEntryError naming the file if it does not decode or was stored for another key or version.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            log = {k: data[k] for k in data.files}
        entry = json.loads(str(log.pop(_ENTRY)))
    except Exception as e:  # BadZipFile, EOFError, KeyError, pickled data, a folder: all mean unusable
        raise CacheEntryError(f"{path} does not decode ({type(e).__name__}: {e})") from None
    _check_entry(path, entry, key, version)
    return log


def _check_entry(path: pathlib.Path, entry: Any, key: str, version: str) -> None:
    if not isinstance(entry, dict) or (entry.get("key"), entry.get("version")) != (key, version):
        raise CacheEntryError(f"{path} was stored for {entry!r:.200}, not key {key!r}, version {version!r}")


def _warn_recompute(error: Exception) -> None:
    reason = " ".join(str(error).split())  # one line whatever the decoder said
    print(f"xauv: warning: recomputing a bad cache entry: {reason}", file=sys.stderr)


def cached_json(
    path: pathlib.Path, key: str, version: str, compute: Callable[[], Any], check: Callable[[Any], None]
) -> Any:
    """The JSON value stored at ``path`` for ``key`` and ``version`` if ``check`` accepts it, else
    ``compute()`` stored there first (with a warning line if a bad entry was there)."""
    if path.exists():
        try:
            try:
                stored = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as e:
                raise CacheEntryError(f"{path} does not decode ({type(e).__name__}: {e})") from None
            entry = stored.get(_ENTRY) if isinstance(stored, dict) else None
            _check_entry(path, entry, key, version)
            try:
                check(stored["value"])
            except (KeyError, ValueError) as e:
                raise CacheEntryError(f"{path}: {e}") from None
            return stored["value"]
        except CacheEntryError as e:
            _warn_recompute(e)
    value = compute()
    entry = {"key": key, "version": version}
    atomic_write_text(path, json.dumps({_ENTRY: entry, "value": value}))
    return value


def _cached_log(path: pathlib.Path, run: Run, version: str) -> Log | None:
    """``run``'s valid cached log at ``path``, or None (with a warning line if a bad entry is there)."""
    if not path.exists():
        return None
    try:
        log = load_log(path, run.key, version)
        try:
            check_episode_log(run, log)
        except ValueError as e:
            raise CacheEntryError(f"{path}: {e}") from None
    except CacheEntryError as e:
        _warn_recompute(e)
        return None
    return log


def run_episodes(
    runs: Sequence[Run],
    episode: Callable[[Run], Log],
    cache_dir: pathlib.Path,
    jobs: int = 1,
    progress: bool = True,
) -> tuple[dict[str, Log], int]:
    """Every episode's log by key, run or read from the cache, and how many were run.

    Each result is saved as soon as it exists; a bad cache entry is run again (see the module).
    """
    cache_dir.mkdir(parents=True, exist_ok=True)
    version = code_version()
    results: dict[str, Log] = {}
    todo = []
    for r in runs:
        log = _cached_log(cache_path(cache_dir, r, version), r, version)
        if log is None:
            todo.append(r)
        else:
            results[r.key] = log
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), desc="episodes", unit="ep")

    def keep(r: Run, log: Log) -> None:
        save_log(cache_path(cache_dir, r, version), log, r.key, version)
        results[r.key] = dict(log)
        if bar is not None:
            bar.update()

    try:
        if jobs <= 1:
            for r in todo:
                keep(r, episode(r))
        else:
            with futures.ProcessPoolExecutor(max_workers=jobs) as pool:
                pending = {pool.submit(episode, r): r for r in todo}
                for fut in futures.as_completed(pending):
                    keep(pending[fut], fut.result())
    finally:
        if bar is not None:
            bar.close()
    return results, len(todo)
