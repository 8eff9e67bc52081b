"""Mission operations on a ``VehicleLink``: upload (verified), download, clear, set current."""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence
from dataclasses import dataclass

from gcs_planner.link.connection import Vehicle, VehicleLink
from gcs_planner.link.control import ClearMachine, SetCurrentMachine
from gcs_planner.link.download import DownloadMachine
from gcs_planner.link.transfer import Timeouts, TransferError
from gcs_planner.link.upload import UploadMachine, UploadResult
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Firmware, Mission
from gcs_planner.mission.profiles import diff_items, from_vehicle_items, to_vehicle_items
from gcs_planner.progress import ProgressFn

__all__ = ["UploadReport", "upload_items", "download_items", "download_mission",
           "upload_mission", "clear_mission", "set_current", "for_vehicle"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class UploadReport:
    """What an upload achieved: ``verified`` only when a read-back matched item by item."""

    count: int
    acked: bool
    verified: bool
    firmware: Firmware
    elapsed_s: float


def upload_items(link: VehicleLink, items: Sequence[MissionItem], *,
                 timeouts: Timeouts | None = None, progress: ProgressFn | None = None
                 ) -> UploadResult:
    """Upload a wire list as is (no verification); raises TransferError on failure."""
    vehicle = link.require_vehicle()
    t = timeouts if timeouts is not None else Timeouts()
    machine = UploadMachine(items, vehicle.peer, timeouts=t, me=link.me, progress=progress,
                            mixed_on_failure=vehicle.firmware is Firmware.ARDUPILOT)
    link.run(machine, wait_s=t.deadline_s(len(machine.items)))
    return machine.result()


def download_items(link: VehicleLink, *, timeouts: Timeouts | None = None,
                   progress: ProgressFn | None = None, stage: str = "download"
                   ) -> tuple[MissionItem, ...]:
    """The vehicle's mission as wire items (ArduPilot: home at seq 0)."""
    vehicle = link.require_vehicle()
    t = timeouts if timeouts is not None else Timeouts()
    machine = DownloadMachine(vehicle.peer, timeouts=t, me=link.me, progress=progress,
                              stage=stage)
    # the count is unknown until MISSION_COUNT; allow the largest mission a vehicle holds
    link.run(machine, wait_s=t.deadline_s(1000))
    return machine.result().items


def download_mission(link: VehicleLink, *, timeouts: Timeouts | None = None,
                     progress: ProgressFn | None = None) -> Mission:
    """The vehicle's mission as a neutral Mission of its firmware."""
    items = download_items(link, timeouts=timeouts, progress=progress)
    return from_vehicle_items(items, firmware=link.require_vehicle().firmware)


def for_vehicle(mission: Mission, vehicle: Vehicle) -> tuple[MissionItem, ...]:
    """The wire list of ``mission`` for this vehicle's firmware (its HEARTBEAT decides).

    Raises InputError before anything is sent when the firmware cannot take the mission.
    """
    if mission.firmware is not vehicle.firmware:
        logger.info("mission made for %s; converting for a %s vehicle",
                    mission.firmware.name, vehicle.firmware.name)
        mission = dataclasses.replace(mission, firmware=vehicle.firmware)
    return to_vehicle_items(mission)


def upload_mission(link: VehicleLink, mission: Mission, *, verify: bool = True,
                   timeouts: Timeouts | None = None, progress: ProgressFn | None = None
                   ) -> UploadReport:
    """Upload ``mission`` and (``verify``) read it back and compare item by item.

    A missing final ACK is always settled by a read-back (NOTES 5.4). Success is returned
    only when the vehicle accepted, and with ``verify`` when ``diff_items`` finds nothing.

    Raises
    ------
    InputError
        The vehicle's firmware cannot take the mission (nothing was sent).
    TransferError
        Upload or verification failed; its ``vehicle_mission`` and message say what the
        vehicle now holds (e.g. possibly mixed on ArduPilot).
    """
    vehicle = link.require_vehicle()
    items = for_vehicle(mission, vehicle)
    result = upload_items(link, items, timeouts=timeouts, progress=progress)
    if not (verify or not result.acked):
        return UploadReport(len(items), True, False, vehicle.firmware, result.elapsed_s)
    left = "mixed" if vehicle.firmware is Firmware.ARDUPILOT else "unknown"
    try:
        got = download_items(link, timeouts=timeouts, progress=progress, stage="verify")
    except TransferError as err:
        raise TransferError(f"could not read the mission back: {err.detail}", stage="verify",
                            seq=err.seq, result=err.result, vehicle_mission="unknown") from None
    diffs = diff_items(items, got, vehicle.firmware)
    if diffs:
        more = f" (+{len(diffs) - 1} more)" if len(diffs) > 1 else ""
        raise TransferError(f"read-back differs: {diffs[0]}{more}", stage="verify",
                            result="MISMATCH", vehicle_mission=left)
    return UploadReport(len(items), result.acked, True, vehicle.firmware, result.elapsed_s)


def clear_mission(link: VehicleLink, *, timeouts: Timeouts | None = None) -> None:
    """Delete the vehicle's mission; raises TransferError (mission unchanged) on refusal."""
    machine = ClearMachine(link.require_vehicle().peer, timeouts=timeouts, me=link.me)
    t = machine.timeouts
    link.run(machine, wait_s=t.ack_s * (t.retries + 2))
    machine.result()


def set_current(link: VehicleLink, seq: int, *, timeouts: Timeouts | None = None) -> bool:
    """Make wire item ``seq`` current; True when the legacy MISSION_SET_CURRENT was needed.

    Remembers per vehicle that DO_SET_MISSION_CURRENT is unsupported, as MAVProxy does.
    """
    peer = link.require_vehicle().peer
    machine = SetCurrentMachine(peer, seq, timeouts=timeouts, me=link.me,
                                legacy=peer in link.legacy_set_current)
    t = machine.timeouts
    link.run(machine, wait_s=2 * t.ack_s * (t.retries + 2))
    machine.result()
    if machine.legacy:
        link.legacy_set_current.add(peer)
    return machine.legacy
