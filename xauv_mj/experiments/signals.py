"""Stop signals: how a run stops, what must complete first, and the workers of a pool.

A run is stopped by SIGINT (Ctrl-C), SIGTERM (``timeout``, a batch scheduler) or SIGHUP (a closed
terminal). Within :func:`stopping` (the CLI's commands) each raises :class:`Stopped` once, and
the signals that follow while the run cleans up are ignored, so a stop never ends in a
traceback of the cleanup. :func:`held` holds them back while a finished result or a partial log is written: a
signal that arrives meanwhile is delivered when the file is complete, so the file is never lost
half-way and the run still stops. :func:`worker_started` makes a pool's worker process leave
Ctrl-C to its parent (which stops the pool) and end by itself within a second of its parent's
death, even by SIGKILL, so that no worker outlives the run.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from collections.abc import Iterator

STOP_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))
PARENT_POLL = 0.5  # s, how often a worker looks whether its parent is still alive


class Stopped(KeyboardInterrupt):
    """A stop signal (SIGINT, SIGTERM or SIGHUP), raised in the main thread like Ctrl-C's
    KeyboardInterrupt; ``signum`` says which."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextlib.contextmanager
def _handling(handler) -> Iterator[bool]:
    """For the block, ``handler`` handles the stop signals (True is yielded), the handlers found
    restored after; outside the main thread, which alone can set them, nothing changes (False)."""
    if threading.current_thread() is not threading.main_thread():
        yield False
        return
    previous = {s: signal.signal(s, handler) for s in STOP_SIGNALS}
    try:
        yield True
    finally:
        for s, found in previous.items():
            signal.signal(s, found)


@contextlib.contextmanager
def stopping() -> Iterator[None]:
    """For the block, the first stop signal raises :class:`Stopped` and later ones are ignored
    (the run is already stopping: its cleanup must not be cut short); the handlers found are
    restored after (in the main thread; elsewhere the block runs unchanged)."""

    def stop(signum, frame):
        for s in STOP_SIGNALS:
            signal.signal(s, signal.SIG_IGN)
        raise Stopped(signum)

    with _handling(stop):
        yield


@contextlib.contextmanager
def held() -> Iterator[None]:
    """For the block, the stop signals wait and come after it: a signal that arrives meanwhile
    (or was pending as the block began) is raised again, to the handler it would have met, when
    the block ends; a second one is the same request. Only the main thread handles signals; in
    another the block runs as it is."""
    caught: list[int] = []
    try:
        with _handling(lambda signum, frame: caught.append(signum)):
            yield
    finally:  # the handlers found are back: the signal meets the one it would have met
        if caught:
            signal.raise_signal(caught[0])


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL)
    os._exit(1)  # the parent is gone: nobody will read this worker's results


def worker_started(parent: int) -> None:
    """Set up a pool's worker process of ``parent`` (its pid): Ctrl-C is the parent's to handle
    (it stops the pool), and the worker ends when the parent does."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(parent,), name="parent-watch", daemon=True).start()
