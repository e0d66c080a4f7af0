"""Stored results that say what they are: the one cache of every front end and report.

Every entry holds the key it was made for (an episode's :attr:`~xauv_mj.experiments.episode.Episode.key`
and what was kept of it) and the version of the simulation code that made it. :func:`code_version`
hashes the vehicle, sensors, control, tasks, models, the episode, its loop and the measures, and
the module of any other measure a report brings; not the reports, figures and front ends, which
only read results. An entry is checked when it is read: one that does not decode, is for another
key or version, or fails its check (missing columns, wrong length, NaN, a field of the wrong type)
is recomputed, with one line on stderr naming the file and saying why.
"""

from __future__ import annotations

import hashlib
import json
import pathlib
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

import xauv_mj
from xauv_mj import models, tasks
from xauv_mj.experiments.files import atomic_write_text
from xauv_mj.experiments.logs import BASE_COLUMNS, FIN_COLUMNS, FREE_COLUMNS, EpisodeLog, episode_rows

_SOURCE_SUFFIXES = (".py", ".xml", ".obj", ".stl")
ENTRY = "cache_entry"  # the JSON field (and log metadata entry) holding {"key": ..., "version": ...}
_SIMULATION = (
    "__init__.py",
    "errors.py",
    "experiments/episode.py",
    "experiments/simulate.py",
    "experiments/measures.py",
    "experiments/logs.py",
)


class CacheEntryError(ValueError):
    """A stored entry that cannot be used; the message names its file and says why."""


def _simulation_sources(extra: Sequence[str] = ()) -> dict[str, pathlib.Path]:
    """The files of the simulation code (and the package files ``extra`` names) by a name that does
    not depend on where they are installed."""
    package = pathlib.Path(xauv_mj.__file__).resolve().parent
    files = {name: package / name for name in (*_SIMULATION, *extra)}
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


def module_file(module: str) -> str:
    """The package-relative file of ``module`` (``xauv_mj.experiments.reproduction.faults`` ->
    ``experiments/reproduction/faults.py``)."""
    parts = module.split(".")[1:]
    package = pathlib.Path(xauv_mj.__file__).resolve().parent
    path = package.joinpath(*parts)
    return f"{'/'.join(parts)}/__init__.py" if path.is_dir() else f"{'/'.join(parts)}.py"


def code_version(*modules: str) -> str:
    """A hash of the simulation code and of ``modules`` (a measure's): stored results are valid only for it."""
    h = hashlib.sha256()
    for name, f in sorted(_simulation_sources(tuple(map(module_file, modules))).items()):
        h.update(name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _check_entry(path: pathlib.Path, entry: Any, key: str, version: str) -> None:
    if not isinstance(entry, dict) or (entry.get("key"), entry.get("version")) != (key, version):
        raise CacheEntryError(
            f"{path} was stored for {entry!r:.200}, not key {key!r:.200}, version {version!r}"
        )


def warn_recompute(error: Exception) -> None:
    """One line on stderr: the entry that is recomputed and why."""
    reason = " ".join(str(error).split())  # one line whatever the decoder said
    print(f"xauv: warning: recomputing a bad stored result: {reason}", file=sys.stderr)


def save_json(path: pathlib.Path, key: str, version: str, value: Any) -> pathlib.Path:
    """Write ``value`` (JSON values) with its ``key`` and code ``version``, atomically."""
    return atomic_write_text(
        path, json.dumps({ENTRY: {"key": key, "version": version}, "value": value}) + "\n"
    )


def load_json(path: pathlib.Path, key: str, version: str, check: Callable[[Any], None]) -> Any:
    """The value :func:`save_json` stored at ``path`` for ``key`` and ``version`` if ``check`` accepts
    it; CacheEntryError naming the file otherwise."""
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise CacheEntryError(f"{path} does not decode ({type(e).__name__}: {e})") from None
    _check_entry(path, stored.get(ENTRY) if isinstance(stored, dict) else None, key, version)
    try:
        check(stored["value"])
    except (KeyError, TypeError, ValueError) as e:
        raise CacheEntryError(f"{path}: {type(e).__name__}: {e}") from None
    return stored["value"]


def cached_json(
    path: pathlib.Path, key: str, version: str, compute: Callable[[], Any], check: Callable[[Any], None]
) -> Any:
    """The JSON value stored at ``path`` for ``key`` and ``version`` if ``check`` accepts it, else
    ``compute()`` stored there first (with a warning line if a bad entry was there)."""
    if path.exists():
        try:
            return load_json(path, key, version, check)
        except CacheEntryError as e:
            warn_recompute(e)
    value = compute()
    save_json(path, key, version, value)
    return value


def save_log(
    path: pathlib.Path, log: EpisodeLog, key: str, version: str, compress: bool = True
) -> pathlib.Path:
    """Write ``log`` with its ``key`` and code ``version`` in its metadata, atomically."""
    log.meta[ENTRY] = {"key": key, "version": version}
    return log.save(path, compress=compress)


def load_log(path: pathlib.Path, key: str, version: str) -> EpisodeLog:
    """The complete, finite log :func:`save_log` stored at ``path`` for ``key`` and ``version``;
    CacheEntryError naming the file and the fault otherwise."""
    try:
        log = EpisodeLog.load(path)
    except Exception as e:  # BadZipFile, EOFError, KeyError, pickled data, a folder: all mean unusable
        raise CacheEntryError(f"{path} does not decode ({type(e).__name__}: {e})") from None
    _check_entry(path, log.meta.get(ENTRY), key, version)
    try:
        check_log(log)
    except ValueError as e:
        raise CacheEntryError(f"{path}: {e}") from None
    return log


def check_log(log: EpisodeLog) -> None:
    """ValueError saying what is wrong unless ``log`` is whole and finite: every column of its
    plant, one row per control step of its horizon (its metadata's), every value finite."""
    meta = log.meta
    try:
        rows = episode_rows(float(meta["time_limit"]), float(meta["control_timestep"]))
    except (KeyError, TypeError, ValueError):
        raise ValueError("its metadata has no time_limit and control_timestep") from None
    free = meta.get("plant") == "mujoco-6dof"
    missing = [c for c in (*BASE_COLUMNS, *FIN_COLUMNS, *(FREE_COLUMNS if free else ())) if c not in log]
    if missing:
        raise ValueError(f"the log lacks the column(s) {missing}")
    for name, value in log.items():
        value = np.asarray(value)
        if value.shape[:1] != (rows,) or (name in FIN_COLUMNS and value.shape != (rows, 4)):
            raise ValueError(f"column {name!r} has shape {value.shape}, expected {rows} rows")
        if not np.issubdtype(value.dtype, np.number) or not np.all(np.isfinite(value)):
            raise ValueError(f"column {name!r} holds non-finite or non-numeric values")
