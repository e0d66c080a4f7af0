"""Result files that are complete when they appear: every writer goes through a unique temporary
file in the target's folder and an atomic ``os.replace``, so readers never see half a file and two
writers of the same target never share a temporary name."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

OUTPUT_ROOT = "renders"  # every command's results go under this folder by default (--out elsewhere)


def default_output(command: str = "") -> str:
    """The default output folder of ``command`` (``renders/<command>``; ``renders`` for none)."""
    return f"{OUTPUT_ROOT}/{command}" if command else OUTPUT_ROOT


def temporary_sibling(path: str | os.PathLike) -> Path:
    """A new, empty file beside ``path`` with a name no other writer gets; it keeps ``path``'s suffix
    (savefig and the video writer choose the format from it)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    os.close(fd)
    return Path(tmp)


def move_into_place(tmp: Path, path: str | os.PathLike) -> Path:
    """Make the finished ``tmp`` readable by everyone and rename it onto ``path`` in one step."""
    os.chmod(tmp, 0o644)  # mkstemp makes it private; results are for everyone to read
    os.replace(tmp, path)
    return Path(path)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A :func:`temporary_sibling` of ``path`` to write to, moved onto ``path`` when the block ends.

    If the block raises, the temporary file is removed and ``path`` is left as it was.
    """
    tmp = temporary_sibling(path)
    try:
        yield tmp
        move_into_place(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def check_folder_name(path: str | os.PathLike) -> str:
    """``path`` as text if it names a folder; ValueError for an empty name, which Path("") would
    quietly turn into the current folder."""
    text = os.fspath(path)
    if not text.strip():
        raise ValueError(f"output folder must be a name, got {text!r}")
    return text


def ensure_writable_dir(path: str | os.PathLike) -> Path:
    """Create folder ``path`` if needed; ValueError naming it if it is empty or cannot hold new files."""
    path = Path(check_folder_name(path))
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ValueError(f"output folder {str(path)!r} cannot be created: {e.strerror or e}") from None
    if not path.is_dir() or not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"output folder {str(path)!r} is not a writable folder")
    return path
