"""Run the real ArduPilot SITL binaries (ArduCopter, ArduPlane) for a test or a benchmark.

``arducopter()`` (and ``arduplane()``) is a context manager: it picks a free instance, boots
the binary in its own temporary folder, waits until the autopilot has finished initialising,
yields a ``Sitl``
(``.connection`` for ``VehicleLink.open``, ``.monitor``, ``.pid``, ``.log_tail()``) and always
stops the process and removes the folder.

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
import os
import socket
import subprocess
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from gcs_planner.errors import OperationError
from gcs_planner.geo import ceil_cm
from gcs_planner.link.mav import mavlink
from gcs_planner.mission import Home
from gcs_planner.testing.sitl_files import claim_instance, find_sitl, serial0_port

__all__ = ["DEFAULT_HOME", "TRACKING_TOLERANCE_M", "Sitl", "SitlHome", "arducopter",
           "arduplane", "sitl_home"]

SitlHome = tuple[float, float, float, float]
"""lat (deg), lon (deg), ground altitude AMSL (m), heading (deg): SITL's ``--home``."""

DEFAULT_HOME: SitlHome = (46.06, -29.94, 1417.0, 0.0)
"""As in ``../shared/sitl/README.md``."""

TRACKING_TOLERANCE_M = 5.0
"""How far below a commanded altitude ArduCopter SITL flies while climbing and turning: a
flown track must keep the requested clearance less this above our DEM."""

PORT_TIMEOUT_S = 10.0
READY_TIMEOUT_S = 30.0
_STOP_WAIT_S = 5.0
_NOT_VEHICLES = frozenset({mavlink.MAV_TYPE_GCS, mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
                           mavlink.MAV_TYPE_GIMBAL, mavlink.MAV_TYPE_ADSB})
_BOOTING = frozenset({mavlink.MAV_STATE_UNINIT, mavlink.MAV_STATE_BOOT})


@dataclass
class Sitl:
    """A running SITL instance, ready for mission transfers."""

    instance: int
    pid: int
    folder: Path
    log_path: Path
    home: SitlHome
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
        try:
            text = self.log_path.read_text(errors="replace")
        except OSError as err:
            return f"(no log: {err})"
        return "\n".join(text.splitlines()[-lines:])


def sitl_home(home: SitlHome | Home, heading_deg: float = 0.0) -> SitlHome:
    """SITL's ``--home`` for a mission's ``Home``: its altitude rounded up to whole
    centimetres (never below our ground), pointing at ``heading_deg``; a ``SitlHome`` as
    it is."""
    if isinstance(home, Home):
        return (home.lat_deg, home.lon_deg, ceil_cm(home.alt_amsl_m), heading_deg)
    return home


def _failed(message: str) -> OperationError:
    return OperationError(message, stage="sitl")


def _wait_port(sitl: Sitl, proc: subprocess.Popen[bytes], timeout_s: float) -> socket.socket:
    """The first SERIAL0 client: connect as soon as the port accepts."""
    end = time.monotonic() + timeout_s
    while True:
        if proc.poll() is not None:
            raise _failed(f"SITL exited with {proc.returncode} before TCP {sitl.port} "
                          f"accepted; log:\n{sitl.log_tail()}")
        try:
            return socket.create_connection(("127.0.0.1", sitl.port), timeout=0.5)
        except OSError:
            if time.monotonic() > end:
                raise _failed(f"SITL TCP {sitl.port} did not accept within {timeout_s:g} s; "
                              f"log:\n{sitl.log_tail()}") from None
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
    raise _failed(f"SITL never left MAV_STATE_BOOT within {timeout_s:g} s (exit code "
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


@dataclass(frozen=True, slots=True)
class _Airframe:
    """How one SITL binary is booted: its file names and ``--model``."""

    binary: str
    defaults: str
    model: str


_COPTER = _Airframe("arducopter", "copter.parm", "+")
_PLANE = _Airframe("arduplane", "plane.parm", "plane")


@contextlib.contextmanager
def arducopter(home: SitlHome | Home = DEFAULT_HOME, speedup: float = 10,
               instance: int | None = None, *, sitl_dir: str | os.PathLike[str] | None = None,
               ready_timeout_s: float = READY_TIMEOUT_S) -> Iterator[Sitl]:
    """Boot ArduCopter SITL (``--model + --wipe`` with ``copter.parm``) and yield it ready.

    Parameters
    ----------
    home
        lat, lon, ground altitude AMSL (m), heading (deg); or a mission's ``Home``
        (``sitl_home``).
    speedup
        SITL ``--speedup``: simulated seconds per wall second.
    instance
        SITL ``-I``; None claims a free one.
    sitl_dir
        Folder holding ``arducopter`` and ``copter.parm``; None: ``default_sitl_dir()``.

    Raises
    ------
    SitlUnavailable
        The binary is absent (the plugin reports the test as skipped, with the path).
    OperationError
        It did not come up (stage ``"sitl"``, with the log tail). The process is stopped
        (terminate, then kill) and its folder removed on exit, whatever happened inside.
    """
    with _boot(_COPTER, home, speedup, instance, sitl_dir, ready_timeout_s) as sitl:
        yield sitl


@contextlib.contextmanager
def arduplane(home: SitlHome | Home = DEFAULT_HOME, speedup: float = 10,
              instance: int | None = None, *, sitl_dir: str | os.PathLike[str] | None = None,
              ready_timeout_s: float = READY_TIMEOUT_S) -> Iterator[Sitl]:
    """Boot ArduPlane SITL (``--model plane --wipe`` with ``plane.parm``) and yield it ready;
    as ``arducopter`` otherwise. The home's heading is where the plane points, so where its
    NAV_TAKEOFF climbs out."""
    with _boot(_PLANE, home, speedup, instance, sitl_dir, ready_timeout_s) as sitl:
        yield sitl


@contextlib.contextmanager
def _boot(airframe: _Airframe, home: SitlHome | Home, speedup: float, instance: int | None,
          sitl_dir: str | os.PathLike[str] | None, ready_timeout_s: float) -> Iterator[Sitl]:
    files = find_sitl(sitl_dir, binary=airframe.binary, defaults=airframe.defaults)
    with claim_instance(instance) as n, tempfile.TemporaryDirectory(
            prefix=f"sitl-I{n}-") as folder:
        sitl = Sitl(instance=n, pid=0, folder=Path(folder), log_path=Path(folder) / "sitl.log",
                    home=sitl_home(home), speedup=speedup)
        args = [str(files.binary), "--model", airframe.model, "--speedup", f"{speedup:g}",
                "--wipe", "--defaults", str(files.defaults),
                "--home", ",".join(f"{v:.9g}" for v in sitl.home), "-I", str(n)]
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
