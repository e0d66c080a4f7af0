"""The columns of a long log kept on disk, one file a column, so that memory stays bounded.

A log holds about 0.5 kB a control step; for hours of simulated time that is more memory than
the machine may have. :class:`SpilledColumns` appends each column's rows to a file of its own (raw
float64, in a temporary folder removed with the object), reads them back a chunk at a time
(:meth:`~SpilledColumns.chunks`) or whole on request, and writes them into an ``.npz`` member
without holding more than a buffer (:meth:`~SpilledColumns.write_npz`): ``np.load`` reads that
file as any other log.
"""

from __future__ import annotations

import shutil
import tempfile
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np

CHUNK_ROWS = 1 << 16  # rows a chunk reads back (0.5 MB a column)
_DTYPE = np.dtype("<f8")


class SpilledColumns(Mapping[str, np.ndarray]):
    """Columns appended to files in a temporary folder; ``shapes`` gives each column's shape
    after its first (row) axis: () for a scalar column, (4,) for the fins."""

    def __init__(self, shapes: Mapping[str, tuple[int, ...]]):
        self.shapes = dict(shapes)
        self._folder = tempfile.TemporaryDirectory(prefix="xauv-log-")
        self.n = 0

    def _path(self, name: str) -> Path:
        return Path(self._folder.name) / f"{list(self.shapes).index(name)}.f8"

    def _width(self, name: str) -> int:
        return int(np.prod(self.shapes[name], dtype=int))

    def append(self, columns: Mapping[str, np.ndarray]) -> None:
        """Append the rows of ``columns`` (every column, the same number of rows)."""
        rows = {len(v) for v in columns.values()}
        if set(columns) != set(self.shapes) or len(rows) != 1:
            raise ValueError(
                f"append needs every column {list(self.shapes)} with as many rows, got {sorted(columns)}"
            )
        for name, values in columns.items():
            with open(self._path(name), "ab") as f:
                f.write(np.ascontiguousarray(values, dtype=_DTYPE).tobytes())
        self.n += rows.pop()

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.shapes:
            raise KeyError(name)
        if not self._path(name).exists():
            return np.empty((0, *self.shapes[name]))
        return np.fromfile(self._path(name), dtype=_DTYPE).reshape(-1, *self.shapes[name])

    def __iter__(self) -> Iterator[str]:
        return iter(self.shapes)

    def __len__(self) -> int:
        return len(self.shapes)

    def chunks(self, names: Sequence[str], rows: int | None = None) -> Iterator[dict[str, np.ndarray]]:
        """The columns ``names``, ``rows`` (default :data:`CHUNK_ROWS`) rows at a time."""
        rows = CHUNK_ROWS if rows is None else rows
        for start in range(0, self.n, rows):
            count = min(rows, self.n - start)
            yield {
                name: np.fromfile(
                    self._path(name),
                    dtype=_DTYPE,
                    count=count * self._width(name),
                    offset=start * self._width(name) * 8,
                ).reshape(-1, *self.shapes[name])
                for name in names
            }

    def write_npz(self, archive: zipfile.ZipFile) -> None:
        """Every column as an ``.npy`` member of ``archive``, copied from its file a buffer at a time."""
        for name, shape in self.shapes.items():
            header = {"descr": _DTYPE.str, "fortran_order": False, "shape": (self.n, *shape)}
            with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array_header_2_0(member, header)
                if self._path(name).exists():
                    with open(self._path(name), "rb") as f:
                        shutil.copyfileobj(f, member)

    def __reduce__(self):
        # Sent to another process (a pool's result), the columns travel as arrays.
        return dict, ({name: self[name] for name in self.shapes},)
