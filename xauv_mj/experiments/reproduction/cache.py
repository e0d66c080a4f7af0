"""The reproduction's episode cache and process pool: each episode runs once per version of the code.

A cached episode is valid for the simulation code that made it: :func:`code_version` hashes the
vehicle, control, tasks, models, the runner and the reproduction's episode definitions, and not the
claims, figure and report code, which only read the logs.
"""

from __future__ import annotations

import concurrent.futures as futures
import hashlib
import io
import json
import pathlib
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

import xauv_mj
from xauv_mj import models, tasks
from xauv_mj.experiments.files import atomic_write_bytes, atomic_write_text
from xauv_mj.experiments.reproduction.scenarios import Run

Log = dict[str, np.ndarray]
_SOURCE_SUFFIXES = (".py", ".xml", ".obj", ".stl")


def _simulation_sources() -> dict[str, pathlib.Path]:
    """The files of the simulation code by a name that does not depend on where they are installed."""
    package = pathlib.Path(xauv_mj.__file__).resolve().parent
    names = ["__init__.py", "errors.py", "experiments/runner.py", "experiments/logs.py"]
    names.append("experiments/reproduction/scenarios.py")
    files = {name: package / name for name in names}
    roots = {"vehicle": package / "vehicle", "control": package / "control"}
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


def save_log(path: pathlib.Path, log: Log) -> None:
    """Write ``log`` (named arrays) as .npz, atomically."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **{k: np.asarray(v) for k, v in log.items()})
    atomic_write_bytes(path, buf.getvalue())


def load_log(path: pathlib.Path) -> Log:
    """The named arrays saved at ``path`` by :func:`save_log`."""
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def cached_json(path: pathlib.Path, compute: Callable[[], Any]) -> Any:
    """The JSON value stored at ``path``, or ``compute()`` stored there first."""
    if path.exists():
        return json.loads(path.read_text())
    value = compute()
    atomic_write_text(path, json.dumps(value))
    return value


def run_episodes(
    runs: Sequence[Run],
    episode: Callable[[Run], Log],
    cache_dir: pathlib.Path,
    jobs: int = 1,
    progress: bool = True,
) -> dict[str, Log]:
    """Run (or load from the cache) every episode; each result is saved as soon as it exists."""
    cache_dir.mkdir(parents=True, exist_ok=True)
    version = code_version()
    results: dict[str, Log] = {}
    todo = []
    for r in runs:
        path = cache_path(cache_dir, r, version)
        if path.exists():
            results[r.key] = load_log(path)
        else:
            todo.append(r)
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), desc="episodes", unit="ep")

    def keep(r: Run, log: Log) -> None:
        save_log(cache_path(cache_dir, r, version), log)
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
    return results
