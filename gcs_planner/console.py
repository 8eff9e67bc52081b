"""The console script's entry, and SIGTERM handled as Ctrl-C.

A run nobody watches (a service manager, a CI job, ``timeout``) is stopped with SIGTERM.
Every place that leaves a vehicle or a file in a known state already handles Ctrl-C (a
``KeyboardInterrupt``, or the ``Interrupted`` it becomes, saying that state), so SIGTERM
raises the same ``KeyboardInterrupt`` in the main thread; ``interrupt_code`` then says 143
(128 + SIGTERM) instead of 130, as shells report a process ended by SIGTERM.
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = ["run", "sigterm_as_interrupt", "interrupt_code", "EXIT_INTERRUPTED",
           "EXIT_TERMINATED"]

EXIT_INTERRUPTED, EXIT_TERMINATED = 130, 128 + signal.SIGTERM
_terminated = threading.Event()


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    if _terminated.is_set():  # the first one is being handled: let its clean-up finish
        return
    _terminated.set()
    raise KeyboardInterrupt


@contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Within the block SIGTERM raises ``KeyboardInterrupt`` in the main thread (once; a
    second SIGTERM during the clean-up is ignored); the previous handler is put back after.
    Outside the main thread (signals go only there) it does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _terminated.clear()
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def interrupt_code() -> int:
    """The exit code of an interrupted run: 143 after SIGTERM, else 130 (Ctrl-C)."""
    return EXIT_TERMINATED if _terminated.is_set() else EXIT_INTERRUPTED


def run() -> None:
    """``gcs-planner``: ``gcs_planner.cli.main`` with a clean exit on an early Ctrl-C or
    SIGTERM."""
    with sigterm_as_interrupt():
        try:
            from gcs_planner.cli import main  # numpy, scipy, numba and rich take a moment

            code = main()
        except KeyboardInterrupt:  # before main's own handler was in place
            sys.stderr.write("gcs-planner: interrupted while starting: nothing was done\n")
            code = interrupt_code()
    sys.exit(code)
