"""Talking to a vehicle, as the CLI and the services do it: one connection path, then upload a
mission file, download to a file, clear, read its state, or switch mode, arm and disarm.

Every operation opens the link through ``open_vehicle`` with one ``Connection`` (where, baud,
heartbeat wait, transfer deadline, firmware override), so ``upload``, ``download``, ``clear``,
``plan --upload`` and ``fly`` reach a vehicle the same way; given a DEM (``terrain=``) it
serves the vehicle's TERRAIN_REQUESTs from it for as long as the link is open. Files are
checked before the link opens: nothing is sent for a mission that cannot be read, or fetched
that cannot be written. pymavlink is imported only when a link opens.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from gcs_planner.errors import InputError, Interrupted, OperationError
from gcs_planner.fileio import require_folder
from gcs_planner.mission.files import load_mission, save_mission
from gcs_planner.mission.model import Firmware, Mission
from gcs_planner.mission.wire import mission_warnings
from gcs_planner.preflight import Action
from gcs_planner.progress import ProgressFn
from gcs_planner.vehicles.lookup import profile_for

if TYPE_CHECKING:
    from gcs_planner.link import Restore, Timeouts, UploadReport, Vehicle, VehicleLink
    from gcs_planner.link.gate import ExtraChecks, GateOptions
    from gcs_planner.link.operator import Switched
    from gcs_planner.link.signing import LinkSigning
    from gcs_planner.link.terrain_server import TerrainServing
    from gcs_planner.preflight import Preflight
    from gcs_planner.terrain.dem import HeightSource

__all__ = ["Connection", "Uploaded", "Downloaded", "open_vehicle", "gated",
           "upload_with_backup", "upload_file", "download", "clear", "home_row",
           "vehicle_state", "command_vehicle", "Action"]

OUT_SUFFIXES = (".waypoints", ".txt", ".mission", ".plan")
BACKUP_SUFFIXES = (".waypoints", ".txt")

VehicleFn = Callable[["Vehicle"], None]
PreflightFn = Callable[["Preflight"], None]


@dataclass(frozen=True, slots=True)
class Connection:
    """How to reach a vehicle.

    ``url`` is a mavutil connection (``udpin:HOST:PORT``, ``udpout:``, ``tcp:``, ``tcpin:`` or
    a serial device at ``baud``); ``heartbeat_s`` the wait for the vehicle's HEARTBEAT;
    ``transfer_s`` the base of each transfer's deadline (``Timeouts.base_s``: a radio link
    slow to answer needs more than one slow to appear); ``firmware`` the mission profile used
    whatever the HEARTBEAT says (the vehicle's ``note`` then says so); ``target_system`` and
    ``target_component`` pick one vehicle on a shared link (None: the first heard);
    ``gcs_sysid`` is our own system id (255, as QGroundControl and Mission Planner);
    ``sign`` the name of the signing key (``key new``) every packet is signed with, and
    without which nothing received is accepted (None: unsigned MAVLink).
    """

    url: str
    baud: int = 57600
    heartbeat_s: float = 10.0
    transfer_s: float = 10.0
    firmware: Firmware | None = None
    target_system: int | None = None
    target_component: int | None = None
    gcs_sysid: int = 255
    sign: str | None = None

    def timeouts(self) -> Timeouts:
        """The transfers' deadlines and retries for this connection."""
        from gcs_planner.link import Timeouts

        return Timeouts(base_s=self.transfer_s)


@dataclass(frozen=True, slots=True)
class Uploaded:
    """An upload's report and where the vehicle's previous mission was saved (None: nowhere)."""

    report: UploadReport
    backup: Path | None


@dataclass(frozen=True, slots=True)
class Downloaded:
    """The vehicle's mission, the file it went to, and whether that holds a home row."""

    mission: Mission
    path: Path

    @property
    def home_row(self) -> bool:
        return home_row(self.mission)


def home_row(mission: Mission) -> bool:
    """True when the firmware stores the mission with a home row (ArduPilot, not empty)."""
    profile = profile_for(mission.firmware, mission.vehicle_type)
    return profile.home_item and bool(mission.items or mission.home)


@contextmanager
def open_vehicle(connection: Connection, *, on_vehicle: VehicleFn | None = None,
                 terrain: HeightSource | None = None, warn: Callable[[str], None] | None = None,
                 on_terrain: Callable[[TerrainServing], None] | None = None,
                 signing: LinkSigning | None = None) -> Iterator[VehicleLink]:
    """An open link whose vehicle has answered (``link.require_vehicle()``); closed on exit.

    ``on_vehicle`` sees the vehicle (its firmware, and a ``note`` to warn with) before
    anything is sent. With ``terrain``, a terrain server (``serve_terrain``) answers the
    vehicle's TERRAIN_REQUESTs from it in the background until the link closes: ArduPilot
    asks as soon as it has a position, and flies terrain-frame items (and, in SITL, its
    ground) over what it was given. ``warn`` hears once of blocks it asked for that the DEM
    cannot give; ``on_terrain`` gets the running server (its ``stats()``). Raises InputError
    for a connection that cannot open (or a ``sign`` key that cannot be read: nothing is
    sent then), OperationError when no vehicle answers within ``heartbeat_s``. When signing
    explains a failure (the vehicle signs and we do not, or with another key), the
    OperationError says so first (``signing_diagnosis``). ``signing`` overrides
    ``connection.sign`` (``signing setup`` hears the vehicle before it has the key).
    """
    from gcs_planner.link import Peer, VehicleLink
    from gcs_planner.link.connection import PROBE_S
    from gcs_planner.link.signing import LinkSigning
    from gcs_planner.link.signing_keys import load_key
    from gcs_planner.link.terrain_server import serve_terrain

    if signing is None and connection.sign is not None:
        signing = LinkSigning(load_key(connection.sign))
    me = Peer(connection.gcs_sysid, 190)
    with VehicleLink.open(connection.url, baud=connection.baud, me=me,
                          probe_s=PROBE_S, signing=signing) as link, _signing_named(link):
        vehicle = link.wait_vehicle(connection.heartbeat_s, firmware=connection.firmware,
                                    system=connection.target_system,
                                    component=connection.target_component)
        if on_vehicle is not None:
            on_vehicle(vehicle)
        if terrain is None:
            yield link
            return
        with serve_terrain(link, terrain, warn=warn) as serving:
            if on_terrain is not None:
                on_terrain(serving)
            yield link


@contextmanager
def _signing_named(link: VehicleLink) -> Iterator[None]:
    """A failed operation on a vehicle that heard nothing of ours because of signing ends in
    one line saying so, and that nothing was changed (the vehicle ignored what we sent)."""
    try:
        yield
    except (OperationError, InputError) as err:
        if getattr(err, "result", None) == "SIGNING" or link.signing_stats().good:
            raise
        why = link.signing_diagnosis()
        if why is None:
            raise
        raise OperationError(f"{why}; nothing was changed on the vehicle ({err})",
                             stage="link", result="SIGNING") from err


def gated(link: VehicleLink, action: Action, gate: GateOptions | None = None, *,
          terrain: HeightSource | None = None, extra: ExtraChecks | None = None,
          progress: ProgressFn | None = None, on_preflight: PreflightFn | None = None
          ) -> Preflight:
    """The pre-flight gate (``link.gate.preflight_gate``) for ``action``: the vehicle's state
    read and judged, InputError (exit 2, nothing sent) naming the first failed check.
    ``terrain``, when ``gate`` names none, is the DEM its home is compared with."""
    import dataclasses

    from gcs_planner.link.gate import GateOptions, preflight_gate

    options = gate if gate is not None else GateOptions()
    if options.terrain is None and terrain is not None:
        options = dataclasses.replace(options, terrain=terrain)
    return preflight_gate(link, action, options, extra=extra, progress=progress,
                          on_result=on_preflight)


def upload_with_backup(link: VehicleLink, mission: Mission, timeouts: Timeouts, *,
                       verify: bool = True, retries: int = 3, restore: Restore = "backup",
                       backup_path: Path | None = None, progress: ProgressFn | None = None,
                       on_backup: Callable[[Path, Mission], None] | None = None,
                       backup_vehicle: str | None = None) -> Uploaded:
    """``upload_mission`` with the vehicle's mission saved first to ``backup_path`` (default
    a new file in the state folder, ``link.backup``, named by its system id and a fleet's
    ``backup_vehicle``); ``on_backup`` hears where, and what."""
    from gcs_planner.link import upload_mission
    from gcs_planner.link.backup import backup_saver

    saved: list[Path] = []

    def note(path: Path, backup: Mission) -> None:
        saved.append(path)
        if on_backup is not None:
            on_backup(path, backup)

    report = upload_mission(
        link, mission, verify=verify, timeouts=timeouts, progress=progress, retries=retries,
        restore=restore, on_backup=backup_saver(backup_path, link.require_vehicle().peer.system,
                                                note, vehicle=backup_vehicle))
    return Uploaded(report, saved[0] if saved else None)


def upload_file(path: Path, connection: Connection, *, verify: bool = True, retries: int = 3,
                restore: Restore = "backup", backup_path: Path | None = None,
                progress: ProgressFn | None = None, warn: Callable[[str], None] | None = None,
                on_vehicle: VehicleFn | None = None,
                on_backup: Callable[[Path, Mission], None] | None = None,
                terrain: HeightSource | None = None, gate: GateOptions | None = None,
                on_preflight: PreflightFn | None = None) -> Uploaded:
    """Upload the mission file ``path`` as one transaction (``upload_mission``).

    The file and ``backup_path`` are checked, and the mission's warnings handed to ``warn``,
    before the link opens; then the vehicle's state (``gated``: refused while it is armed or
    flying, unless ``gate.takeover_item`` names its item). With ``terrain`` the vehicle's
    terrain requests are served from it meanwhile (``open_vehicle``). Raises InputError
    (nothing was sent), TransferError or Interrupted (saying what the vehicle holds).
    """
    mission = load_mission(path)
    if backup_path is not None:
        if backup_path.suffix.lower() not in BACKUP_SUFFIXES:
            raise InputError("a backup is written as .waypoints", path=str(backup_path),
                             field="backup")
        require_folder(backup_path, field="backup")
    for warning in mission_warnings(mission):
        if warn is not None:
            warn(warning)
    with open_vehicle(connection, on_vehicle=on_vehicle, terrain=terrain, warn=warn) as link:
        gated(link, Action.UPLOAD, gate, progress=progress, on_preflight=on_preflight,
              terrain=terrain)
        return upload_with_backup(link, mission, connection.timeouts(), verify=verify,
                                  retries=retries, restore=restore,
                                  backup_path=backup_path, progress=progress,
                                  on_backup=on_backup)


def download(connection: Connection, out: Path, *, progress: ProgressFn | None = None,
             on_vehicle: VehicleFn | None = None) -> Downloaded:
    """Download the vehicle's mission to ``out`` (.waypoints or .plan, checked first: never
    download what cannot be written). Interrupted (Ctrl-C) writes no file."""
    from gcs_planner.link import download_mission

    if out.suffix.lower() not in OUT_SUFFIXES:
        raise InputError("expected a .waypoints or .plan file", path=str(out), field="out")
    require_folder(out, field="out")
    with open_vehicle(connection, on_vehicle=on_vehicle) as link:
        try:
            mission = download_mission(link, timeouts=connection.timeouts(), progress=progress)
        except Interrupted as err:
            raise Interrupted(f"{err}; no file written") from None
    save_mission(mission, out)
    return Downloaded(mission, out)


def clear(connection: Connection, *, on_vehicle: VehicleFn | None = None,
          gate: GateOptions | None = None, on_preflight: PreflightFn | None = None
          ) -> Firmware:
    """Delete the vehicle's mission (after ``gated``: never while it flies it); the firmware
    it was cleared on. TransferError (mission unchanged) on refusal."""
    from gcs_planner.link import clear_mission
    with open_vehicle(connection, on_vehicle=on_vehicle) as link:
        gated(link, Action.CLEAR, gate, on_preflight=on_preflight)
        clear_mission(link, timeouts=connection.timeouts())
        return link.require_vehicle().firmware


def vehicle_state(connection: Connection, *, on_vehicle: VehicleFn | None = None,
                  terrain: HeightSource | None = None,
                  on_state: Callable[[Preflight], bool | None] | None = None,
                  watch_s: float | None = None) -> Preflight:
    """The vehicle's state, judged as ``status`` shows it (nothing is sent but requests for
    messages). With ``watch_s`` it is read again every ``watch_s`` seconds and handed to
    ``on_state`` until that returns True or Ctrl-C (the normal end of ``--watch``)."""
    from gcs_planner.link.gate import GateOptions, judge_state
    from gcs_planner.link.telemetry import read_state, watch_states
    options = GateOptions(terrain=terrain)
    with open_vehicle(connection, on_vehicle=on_vehicle) as link:
        result = judge_state(read_state(link), Action.STATUS, options)
        if watch_s is None or on_state is None:
            return result
        try:
            if on_state(result):
                return result
            for state in watch_states(link, period_s=watch_s):
                result = judge_state(state, Action.STATUS, options)
                if on_state(result):
                    break
        except KeyboardInterrupt:
            pass
        return result


def command_vehicle(connection: Connection, action: Action, *, mode: str | None = None,
                    force: bool = False, gate: GateOptions | None = None,
                    on_vehicle: VehicleFn | None = None,
                    on_preflight: PreflightFn | None = None,
                    progress: ProgressFn | None = None) -> tuple[Preflight, Switched]:
    """``mode``, ``arm`` or ``disarm`` after the pre-flight gate, verified by HEARTBEAT.

    Arming is judged as before a flight (GPS, EKF, battery, home against ``gate.terrain``;
    refused while flying). Disarming a vehicle in the air is refused (InputError) unless
    ``force``: its motors stop and it falls.
    """
    from gcs_planner.link.operator import arm, disarm, set_mode
    with open_vehicle(connection, on_vehicle=on_vehicle) as link:
        checked = gated(link, action, gate, progress=progress, on_preflight=on_preflight)
        state = checked.state
        if action is Action.MODE:
            assert mode is not None
            return checked, set_mode(link, mode)
        if action is Action.ARM:
            return checked, arm(link)
        if state.in_air and not force:
            height = ("" if state.relative_alt_m is None
                      else f", {state.relative_alt_m:.1f} m above home")
            raise InputError(f"the vehicle is in the air ({state.landed_state}{height}): "
                             "disarming stops its motors and it falls; --force to disarm "
                             "anyway, or 'mode LAND'/'mode RTL'", field="disarm")
        return checked, disarm(link, force=force)
