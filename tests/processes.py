"""Real ``gcs-planner`` processes for tests: start one, and signal it once its stderr says a
stage has begun (Ctrl-C as SIGINT, a service manager's stop as SIGTERM)."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

__all__ = ["start_cli", "signal_when"]

_ESCAPES = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


def start_cli(*args: str, cwd: Path, terminal: bool) -> subprocess.Popen[str]:
    """The console script with piped output; ``terminal``: rich draws its progress live
    (TTY_COMPATIBLE), so a test sees when a stage has begun; otherwise it runs as a service
    runs it, stderr a pipe and not a terminal."""
    env = {k: v for k, v in os.environ.items() if k not in ("TTY_COMPATIBLE", "FORCE_COLOR")}
    if terminal:
        env.update(TTY_COMPATIBLE="1", COLUMNS="120")
    return subprocess.Popen([sys.executable, "-c", "from gcs_planner.console import run; run()",
                             *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, cwd=cwd)


def signal_when(proc: subprocess.Popen[str], marker: str, sig: signal.Signals, *,
                after_s: float, timeout_s: float, exit_s: float) -> tuple[int, str]:
    """Send ``sig`` once ``marker`` appeared on stderr (plus ``after_s``); the exit code
    (waited for up to ``exit_s``) and stderr without its terminal escapes. The process is
    killed if it does not exit."""
    seen = threading.Event()
    lines: list[str] = []

    def read() -> None:
        assert proc.stderr is not None
        buffer = ""
        while chunk := proc.stderr.read(1):
            buffer += chunk
            if marker in buffer:
                seen.set()
            if chunk == "\n":
                lines.append(buffer)
                buffer = ""
        lines.append(buffer)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        assert seen.wait(timeout_s), f"{marker!r} never appeared: {''.join(lines)[-500:]}"
        time.sleep(after_s)
        proc.send_signal(sig)
        code = proc.wait(timeout=exit_s)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    reader.join(10)
    return code, _ESCAPES.sub("", "".join(lines))
