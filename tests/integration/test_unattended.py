"""Runs nobody watches (issue 20 point 5): progress as plain lines when stderr is not a
terminal, and SIGTERM handled as Ctrl-C with exit 143 and the same one-line state report."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from processes import signal_when, start_cli
from rich.console import Console

from gcs_planner.cli.ui import PlainProgress, Ui, stage_progress
from gcs_planner.console import interrupt_code, sigterm_as_interrupt
from gcs_planner.link import free_udp_port
from gcs_planner.progress import ProgressEvent
from gcs_planner.request import load_request
from gcs_planner.terrain.default_tile import DEFAULT_TILE_PATH

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "missions" / "demo.toml"


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _ui(clock: Clock) -> tuple[Ui, io.StringIO]:
    err = io.StringIO()  # a file, not a terminal: what a log or a journal is
    return Ui(out=Console(file=io.StringIO()), err=Console(file=err), clock=clock), err


def test_without_a_terminal_progress_is_a_plain_line_per_stage_every_few_seconds(capsys):
    clock = Clock()
    ui, err = _ui(clock)
    assert ui.plain
    with stage_progress(ui) as progress:
        for done in range(0, 101):  # one event every 0.1 s for 10 s
            clock.now = done * 0.1
            progress(ProgressEvent("optimize", done, 100, best_cost=1000.0 - done))
        clock.now = 10.5
        progress(ProgressEvent("upload", 1, 26, seq=1))
        clock.now = 11.0
        progress(ProgressEvent("upload", 7, 26, seq=7))  # held back: within 5 s
    assert err.getvalue().splitlines() == [
        "Planning: 0/100 best 1000.0",  # the stage begins
        "Planning: 50/100 best 950.0",  # 5 s later
        "Planning: 100/100 best 900.0",  # complete: the last, at once
        "Uploading: 1/26 item 1",
        "Uploading: 7/26 item 7",  # its last state, when the view closes
    ]
    assert "\x1b" not in err.getvalue()


def test_a_repeated_state_is_not_written_again():
    clock = Clock()
    ui, err = _ui(clock)
    lines = PlainProgress(ui)
    for t in (0.0, 6.0, 12.0):
        clock.now = t
        lines.update(ProgressEvent("gate", 1, 1, info="waiting"))
    lines.close()
    assert err.getvalue().splitlines() == ["Ready: 1/1 waiting"]


def test_on_a_terminal_progress_stays_a_bar():
    ui = Ui(out=Console(file=io.StringIO()), err=Console(file=io.StringIO(), force_terminal=True))
    assert not ui.plain


def test_sigterm_inside_the_block_is_a_keyboard_interrupt_and_exit_143():
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt), sigterm_as_interrupt():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler runs in this (main) thread at once
    assert interrupt_code() == 143
    assert signal.getsignal(signal.SIGTERM) is before
    with sigterm_as_interrupt():  # a new run starts as not terminated
        assert interrupt_code() == 130


# -- real processes -------------------------------------------------------------------

def _start(*args: str, cwd: Path) -> subprocess.Popen[str]:
    """The console script as a service runs it: stderr is a pipe, not a terminal."""
    return start_cli(*args, cwd=cwd, terminal=False)


def _terminate_when(proc: subprocess.Popen[str], marker: str, *, after_s: float = 0.5,
                    timeout_s: float = 120.0) -> tuple[int, list[str]]:
    """SIGTERM once ``marker`` appeared on stderr; the exit code and stderr lines."""
    code, stderr = signal_when(proc, marker, signal.SIGTERM, after_s=after_s,
                               timeout_s=timeout_s, exit_s=60)
    return code, stderr.splitlines()


@pytest.mark.slow
def test_sigterm_while_planning_exits_143_with_ctrl_cs_line_and_writes_nothing(tmp_path):
    request = tmp_path / "demo.toml"
    request.write_text(DEMO.read_text())
    proc = _start("plan", str(request), "--iterations", "100000", cwd=tmp_path)
    code, lines = _terminate_when(proc, "Planning: ")
    errors = [line for line in lines if line.startswith("error:")]
    assert code == 143, lines
    assert errors == ["error: interrupted: no file was changed and nothing was sent"]
    assert all("\x1b" not in line for line in lines)  # plain lines, no bar's redraws
    progress = [line for line in lines if line.startswith("Planning: ")]
    assert progress and all(line.split()[1].count("/") == 1 for line in progress)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo.toml"]


@pytest.mark.slow
def test_sigterm_mid_flight_exits_143_saying_the_vehicles_state(tmp_path):
    start = load_request(DEMO).start
    port = free_udp_port()
    sim = subprocess.Popen([sys.executable, "-m", "gcs_planner", "sim", "--listen",
                            f"udpin:127.0.0.1:{port}", "--home", f"{start.lat},{start.lon}",
                            "--dem", str(DEFAULT_TILE_PATH), "--speedup", "4"],
                           cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    request = tmp_path / "demo.toml"
    request.write_text(DEMO.read_text())
    try:
        proc = _start("fly", str(request), "--iterations", "150", "--connect",
                      f"udpout:127.0.0.1:{port}", cwd=tmp_path)
        code, lines = _terminate_when(proc, "Flying: ", after_s=1.0)
    finally:
        if sim.poll() is None:
            sim.kill()
        sim.wait(timeout=10)
    errors = [line for line in lines if line.startswith("error:")]
    assert code == 143, lines[-20:]
    assert len(errors) == 1, lines[-20:]
    assert errors[0].startswith("error: interrupted while flying: the vehicle is ARMED and "
                                "flying its mission without us"), errors[0]
    assert " m above our DEM" in errors[0]
