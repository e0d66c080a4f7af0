"""Progress on stderr: a bar on a terminal, a line every so often where stderr is a file or a pipe.

A bar redrawn with carriage returns shows nothing useful in a log file, and Python buffers a
redirected stream, so that a log can stay empty for minutes. Off a terminal :class:`Lines` writes
one flushed line every :data:`LINE_SECONDS` (and at the end) instead.
"""

from __future__ import annotations

import sys
import time

LINE_SECONDS = 10.0  # s between two progress lines off a terminal
ERASE_LINE = "\r\x1b[K"  # back to the line's start, then erase it (ECMA-48 EL): what a bar left


def say(text: str, stream=None) -> None:
    """``text`` on a line of its own on stderr (or ``stream``); on a terminal the line a bar left,
    closed or cut short by a signal as it was drawn, is erased first."""
    stream = sys.stderr if stream is None else stream
    stream.write((ERASE_LINE if stream.isatty() else "") + text + "\n")
    stream.flush()


class Lines:
    """A tqdm-like counter that writes ``desc: done/total unit`` lines to ``stream`` every
    :data:`LINE_SECONDS` and when it is closed."""

    def __init__(self, total: int, desc: str, unit: str, stream=None, every: float = LINE_SECONDS):
        self.total, self.desc, self.unit, self.n = total, desc, unit, 0
        self.stream = sys.stderr if stream is None else stream
        self.every = every
        self._start = self._last = time.monotonic()

    def update(self, n: int = 1) -> None:
        self.n += n
        now = time.monotonic()
        if now - self._last >= self.every:
            self._last = now
            self._write(now)

    def _write(self, now: float) -> None:
        rate = self.n / max(now - self._start, 1e-9)
        self.stream.write(f"{self.desc}: {self.n}/{self.total} {self.unit} ({rate:.2f} {self.unit}/s)\n")
        self.stream.flush()

    def close(self) -> None:
        if self.n:
            self._write(time.monotonic())


def bar(total: int, desc: str, unit: str):
    """A progress counter of ``total`` ``unit``: tqdm's bar on a terminal (cleared when closed, so
    that what is printed next starts a line of its own), :class:`Lines` elsewhere."""
    if not sys.stderr.isatty():
        return Lines(total, desc, unit)
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, leave=False, dynamic_ncols=True)
