"""Run the real ArduPilot ArduCopter SITL binary from ``../shared/sitl`` for a test.

``arducopter()`` is a context manager: it picks a free instance, boots the binary in its own
temporary folder, waits until the autopilot has finished initialising, yields a ``Sitl``
(``.connection`` for ``VehicleLink.open``, ``.monitor``, ``.pid``, ``.log_tail()``) and always
stops the process and removes the folder. The ``sitl`` fixture wraps it with the defaults;
test modules load it with ``pytest_plugins = ("sitl",)`` (so pytest rewrites the asserts here
and the fixture parameter shadows no import). Without the binary (a fresh clone has no
``../shared``) both skip, saying where they looked.

Readiness. SERIAL0 blocks the simulation until its first TCP client connects, and the
autopilot answers MAVLink while ``Copter::init_ardupilot()`` is still running: during the
barometer calibration it already sends HEARTBEATs and serves mission messages, but
``mode_auto.mission.init()`` has not run yet, so a MISSION_COUNT gets MISSION_ACK NO_SPACE with
STATUSTEXT "Only 0 items are supported" (and before that, MISSION_ACK UNSUPPORTED). Init ends
with ``ap.initialised = true`` (then STATUSTEXT "ArduPilot Ready"); until then its HEARTBEAT
says ``system_status`` MAV_STATE_BOOT, afterwards STANDBY. So the harness connects to SERIAL0
itself (which starts the simulation), waits for a vehicle HEARTBEAT whose ``system_status``
is past BOOT (a state, re-sent every simulated second, so it cannot be missed the way the one
STATUSTEXT can), then disconnects: the SITL re-accepts SERIAL0 clients once it runs.
"""

from __future__ import annotations

import contextlib
import random
import socket
import subprocess
import tempfile
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from shared_data import SHARED

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock files, the port check remains
    fcntl = None  # type: ignore[assignment]

from gcs_planner.link.mav import mavlink, mavutil

__all__ = ["SITL_DIR", "SITL_BINARY", "SITL_DEFAULTS", "DEFAULT_HOME", "Sitl", "arducopter",
           "sitl", "Recorder", "recording", "TRACKING_TOLERANCE_M", "Flight", "wait_reached",
           "gcs_cli"]

SITL_DIR = SHARED / "sitl"
SITL_BINARY = SITL_DIR / "arducopter"
SITL_DEFAULTS = SITL_DIR / "copter.parm"

DEFAULT_HOME = (46.06, -29.94, 1417.0, 0.0)
"""lat, lon, ground altitude AMSL (m), heading (deg): as in ``../shared/sitl/README.md``."""

TRACKING_TOLERANCE_M = 5.0
"""How far below a commanded altitude ArduCopter SITL flies while climbing and turning: a
flown track must keep the requested clearance less this above our DEM."""

MAX_INSTANCE = 90  # TCP 5760..6663: clear of the ephemeral range and of common services
PORT_TIMEOUT_S = 10.0
READY_TIMEOUT_S = 30.0
_STOP_WAIT_S = 5.0
_NOT_VEHICLES = frozenset({mavlink.MAV_TYPE_GCS, mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
                           mavlink.MAV_TYPE_GIMBAL, mavlink.MAV_TYPE_ADSB})
_BOOTING = frozenset({mavlink.MAV_STATE_UNINIT, mavlink.MAV_STATE_BOOT})


def serial0_port(instance: int) -> int:
    """SERIAL0 (MAVLink, the one that waits for a client) of instance ``instance``."""
    return 5760 + 10 * instance


@dataclass
class Sitl:
    """A running SITL instance, ready for mission transfers."""

    instance: int
    pid: int
    folder: Path
    log_path: Path
    home: tuple[float, float, float, float]
    speedup: float
    boot_s: float = 0.0
    """Wall time from start to the first HEARTBEAT past MAV_STATE_BOOT."""
    statustexts: list[str] = field(default_factory=list)
    """STATUSTEXTs heard while waiting for readiness (e.g. 'ArduPilot Ready')."""

    @property
    def port(self) -> int:
        return serial0_port(self.instance)

    @property
    def connection(self) -> str:
        """SERIAL0 for ``VehicleLink.open``: one client at a time."""
        return f"tcp:127.0.0.1:{self.port}"

    @property
    def monitor(self) -> str:
        """SERIAL1, a second MAVLink port for a monitor beside the link under test."""
        return f"tcp:127.0.0.1:{self.port + 2}"

    @property
    def third_port(self) -> str:
        """SERIAL2, a third MAVLink port: another ground station beside link and monitor."""
        return f"tcp:127.0.0.1:{self.port + 3}"

    def log_tail(self, lines: int = 30) -> str:
        """The last ``lines`` lines of the binary's stdout and stderr."""
        return _tail(self.log_path, lines)


def _tail(path: Path, lines: int) -> str:
    try:
        text = path.read_text(errors="replace")
    except OSError as err:
        return f"(no log: {err})"
    return "\n".join(text.splitlines()[-lines:])


def _tcp_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


@contextlib.contextmanager
def _claim_instance(instance: int | None) -> Iterator[int]:
    """Hold an instance number for the duration: its TCP ports were free when claimed.

    A lock file per instance (flock, released when the process dies) keeps parallel tests
    and pytest-xdist workers on this machine apart; the port check covers SITLs started
    by other means.
    """
    candidates = ([instance] if instance is not None else
                  [(random.randrange(MAX_INSTANCE) + k) % MAX_INSTANCE
                   for k in range(MAX_INSTANCE)])
    lock_dir = Path(tempfile.gettempdir())
    for n in candidates:
        lock = open(lock_dir / f"gcs-planner-sitl-{n}.lock", "w")  # noqa: SIM115
        try:
            if fcntl is not None:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        try:
            if all(_tcp_free(serial0_port(n) + k) for k in range(4)):
                yield n
                return
        finally:
            lock.close()  # releases the flock
    what = f"instance {instance}" if instance is not None else "any instance 0-89"
    raise RuntimeError(f"no free SITL {what}: claimed by another test, or TCP ports "
                       "5760+10N..5763+10N in use")


def _wait_port(sitl: Sitl, proc: subprocess.Popen[bytes], timeout_s: float) -> socket.socket:
    """The first SERIAL0 client: connect as soon as the port accepts."""
    end = time.monotonic() + timeout_s
    while True:
        if proc.poll() is not None:
            pytest.fail(f"SITL exited with {proc.returncode} before TCP {sitl.port} accepted; "
                        f"log:\n{sitl.log_tail()}")
        try:
            return socket.create_connection(("127.0.0.1", sitl.port), timeout=0.5)
        except OSError:
            if time.monotonic() > end:
                pytest.fail(f"SITL TCP {sitl.port} did not accept within {timeout_s:g} s; "
                            f"log:\n{sitl.log_tail()}")
            time.sleep(0.05)


def _wait_ready(sitl: Sitl, proc: subprocess.Popen[bytes], sock: socket.socket,
                t0: float, timeout_s: float) -> None:
    """Read SERIAL0 until a vehicle HEARTBEAT says ``system_status`` past BOOT.

    Sends a GCS HEARTBEAT every wall second meanwhile, as a ground station would.
    """
    mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    mav.robust_parsing = True
    beat = mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                             0, 0, mavlink.MAV_STATE_ACTIVE, 3)
    sock.settimeout(0.1)
    end = time.monotonic() + timeout_s
    beat_at = -1e9
    statuses: list[int] = []
    while time.monotonic() < end:
        if proc.poll() is not None:
            break
        now = time.monotonic()
        if now - beat_at >= 1.0:
            beat_at = now
            sock.sendall(bytes(beat.pack(mav)))
        try:
            data = sock.recv(65536)
        except TimeoutError:
            continue
        if not data:
            break  # the SITL closed SERIAL0
        for msg in mav.parse_buffer(data) or []:
            kind = msg.get_type()
            if kind == "STATUSTEXT":
                sitl.statustexts.append(msg.text)
            elif (kind == "HEARTBEAT" and msg.type not in _NOT_VEHICLES
                  and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID):
                if not statuses or statuses[-1] != msg.system_status:
                    statuses.append(msg.system_status)
                if msg.system_status not in _BOOTING:
                    sitl.boot_s = time.monotonic() - t0
                    return
    pytest.fail(f"SITL never left MAV_STATE_BOOT within {timeout_s:g} s (exit code "
                f"{proc.poll()}); HEARTBEAT system_status seen: {statuses}; STATUSTEXT: "
                f"{sitl.statustexts[-10:]}; log:\n{sitl.log_tail()}")


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(_STOP_WAIT_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(_STOP_WAIT_S)


@contextlib.contextmanager
def arducopter(home: tuple[float, float, float, float] = DEFAULT_HOME, speedup: float = 10,
               instance: int | None = None, *, ready_timeout_s: float = READY_TIMEOUT_S
               ) -> Iterator[Sitl]:
    """Boot ArduCopter SITL (``--model + --wipe`` with ``copter.parm``) and yield it ready.

    ``home`` is lat, lon, ground altitude AMSL (m), heading (deg). Skips when the binary is
    absent; fails with the log tail when it does not come up. The process is stopped
    (terminate, then kill) and its folder removed on exit, whatever happened inside.
    """
    for path in (SITL_BINARY, SITL_DEFAULTS):
        if not path.is_file():
            pytest.skip(f"ArduPilot SITL not available: {path} (shared/sitl is outside the "
                        "repository)")
    with _claim_instance(instance) as n, tempfile.TemporaryDirectory(
            prefix=f"sitl-I{n}-") as folder:
        sitl = Sitl(instance=n, pid=0, folder=Path(folder), log_path=Path(folder) / "sitl.log",
                    home=tuple(home), speedup=speedup)  # type: ignore[arg-type]
        args = [str(SITL_BINARY), "--model", "+", "--speedup", f"{speedup:g}", "--wipe",
                "--defaults", str(SITL_DEFAULTS), "--home", ",".join(f"{v:g}" for v in home),
                "-I", str(n)]
        t0 = time.monotonic()
        with open(sitl.log_path, "wb") as log:
            proc = subprocess.Popen(args, cwd=folder, stdin=subprocess.DEVNULL, stdout=log,
                                    stderr=subprocess.STDOUT, start_new_session=True)
        try:
            sitl.pid = proc.pid
            sock = _wait_port(sitl, proc, PORT_TIMEOUT_S)
            with sock:
                _wait_ready(sitl, proc, sock, t0, ready_timeout_s)
            yield sitl
        finally:
            _stop(proc)


@pytest.fixture
def sitl() -> Iterator[Sitl]:
    """A fresh, initialised ArduCopter SITL at ``DEFAULT_HOME``, speedup 10."""
    with arducopter() as running:
        yield running


class Recorder(threading.Thread):
    """GLOBAL_POSITION_INT and MISSION_ITEM_REACHED from a second connection to the vehicle
    (its SERIAL1, ``Sitl.monitor``): an account of the flight independent of the link under
    test. ``events`` holds ("pos", (lat, lon, alt AMSL)) and ("reached", seq) in order."""

    def __init__(self, connection: str) -> None:
        super().__init__(daemon=True)
        self.conn = mavutil.mavlink_connection(connection, source_system=245)
        self.stop = threading.Event()
        self.events: list[tuple[str, object]] = []

    def run(self) -> None:
        asked = False
        while not self.stop.is_set():
            msg = self.conn.recv_match(blocking=True, timeout=0.2)
            if msg is None:
                continue
            kind = msg.get_type()
            if kind == "HEARTBEAT" and not asked:
                self.conn.mav.request_data_stream_send(msg.get_srcSystem(),
                                                       msg.get_srcComponent(),
                                                       mavlink.MAV_DATA_STREAM_POSITION, 5, 1)
                asked = True
            elif kind == "GLOBAL_POSITION_INT":
                self.events.append(("pos", (msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000)))
            elif kind == "MISSION_ITEM_REACHED":
                self.events.append(("reached", msg.seq))
        self.conn.close()

    def between(self, first_seq: int, last_seq: int) -> list[tuple[float, float, float]]:
        """Positions after ``first_seq`` was reached and before ``last_seq`` was."""
        track: list[tuple[float, float, float]] = []
        flying = False
        for kind, value in self.events:
            if kind == "reached":
                if value == last_seq:
                    break
                flying = flying or value == first_seq
            elif flying:
                track.append(value)  # type: ignore[arg-type]
        return track


@contextlib.contextmanager
def recording(connection: str, kind: type[Recorder] = Recorder) -> Iterator[Recorder]:
    """A started ``kind`` (a ``Recorder`` or a subclass, e.g. a benchmark's) on
    ``connection``, stopped and closed on exit."""
    recorder = kind(connection)
    recorder.start()
    try:
        yield recorder
    finally:
        recorder.stop.set()
        recorder.join(5.0)


class Flight(threading.Thread):
    """``PlannerService.fly(result, connection)`` in the background: ``flown`` its result, or
    ``error`` what it raised, for the test thread to judge."""

    def __init__(self, service, result, connection: str) -> None:  # type: ignore[no-untyped-def]
        super().__init__(daemon=True)
        self.service, self.result, self.connection = service, result, connection
        self.flown = self.error = None

    def run(self) -> None:
        try:
            self.flown = self.service.fly(self.result, self.connection, timeout_s=15.0)
        except Exception as err:  # noqa: BLE001 - handed to the test thread
            self.error = err  # type: ignore[assignment]


def wait_reached(recorder: Recorder, flight: Flight, seq: int, timeout_s: float = 120.0) -> None:
    """Until the independent ``recorder`` has heard item ``seq`` (or later) reached."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and flight.is_alive():
        if any(kind == "reached" and value >= seq for kind, value in recorder.events):  # type: ignore[operator]
            return
        time.sleep(0.2)
    raise AssertionError(f"item {seq} not reached: {flight.error}")


def gcs_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``gcs-planner ARGS`` as a second ground station: its own process, state folder in
    ``cwd``."""
    import sys

    return subprocess.run([sys.executable, "-m", "gcs_planner", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120,
                          env={"XDG_STATE_HOME": str(cwd / "state"), "PATH": "/usr/bin:/bin",
                               "HOME": str(cwd)})

