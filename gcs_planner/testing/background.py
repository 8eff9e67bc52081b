"""Run a flight in the background while the test watches it, and run the CLI as a second
ground station (its own process)."""

from __future__ import annotations

import subprocess
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Generic, TypeVar

__all__ = ["BackgroundCall", "gcs_cli"]

T = TypeVar("T")


class BackgroundCall(threading.Thread, Generic[T]):
    """``call()`` in a daemon thread: ``result`` what it returned, or ``error`` what it
    raised, for the test thread to judge after ``join``."""

    def __init__(self, call: Callable[[], T]) -> None:
        super().__init__(daemon=True, name="background-call")
        self.call = call
        self.result: T | None = None
        self.error: Exception | None = None

    def run(self) -> None:
        try:
            self.result = self.call()
        except Exception as err:  # noqa: BLE001 - handed to the test thread
            self.error = err


def gcs_cli(*args: str, cwd: Path, timeout_s: float = 120.0) -> subprocess.CompletedProcess[str]:
    """``gcs-planner ARGS`` as a second ground station: its own process, output captured,
    its state folder (upload backups) in ``cwd / "state"``."""
    return subprocess.run([sys.executable, "-m", "gcs_planner", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout_s,
                          env={"XDG_STATE_HOME": str(cwd / "state"), "PATH": "/usr/bin:/bin",
                               "HOME": str(cwd)}, check=False)
