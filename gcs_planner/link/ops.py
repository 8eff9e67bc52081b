"""Mission operations on a ``VehicleLink``: upload (transactional, verified), download,
clear, set current. The transaction itself, and the plain transfers of any list, are
``transaction``'s (shared with ``fence_ops``)."""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from dataclasses import dataclass

from gcs_planner.errors import Interrupted
from gcs_planner.link.connection import Vehicle, VehicleLink
from gcs_planner.link.control import ClearMachine, SetCurrentMachine
from gcs_planner.link.transaction import Restore, check_options, download_items, transact
from gcs_planner.link.transfer import Timeouts
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Firmware, Mission
from gcs_planner.mission.wire import from_vehicle_items, to_vehicle_items
from gcs_planner.progress import ProgressFn
from gcs_planner.vehicles.lookup import PROFILES

__all__ = ["UploadReport", "download_mission", "upload_mission", "clear_mission",
           "set_current", "for_vehicle"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class UploadReport:
    """What an upload achieved: ``verified`` only when a read-back matched item by item.

    ``count`` is the wire list sent (ArduPilot: with its home row at seq 0);
    ``mission_items`` leaves that row out. ``elapsed_s`` is the whole operation, split into
    ``backup_s`` (reading the vehicle's mission first), ``upload_s`` and ``verify_s`` (all
    attempts); ``retries`` is how many failed attempts came before the one that succeeded;
    ``backup`` is the mission the vehicle held before (None when no backup was taken).
    """

    count: int
    acked: bool
    verified: bool
    firmware: Firmware
    elapsed_s: float
    upload_s: float = 0.0
    verify_s: float = 0.0
    backup_s: float = 0.0
    retries: int = 0
    backup: Mission | None = None

    @property
    def home_row(self) -> bool:
        """True when ``count`` includes ArduPilot's home row."""
        return PROFILES[self.firmware].home_item and self.count > 0

    @property
    def mission_items(self) -> int:
        """Items of the mission proper, without the home row."""
        return self.count - 1 if self.home_row else self.count


def download_mission(link: VehicleLink, *, timeouts: Timeouts | None = None,
                     progress: ProgressFn | None = None) -> Mission:
    """The vehicle's mission as a neutral Mission of its firmware.

    Raises Interrupted on Ctrl-C (the download is cancelled; the vehicle's mission is
    untouched by a download).
    """
    try:
        items = download_items(link, timeouts=timeouts, progress=progress)
    except KeyboardInterrupt:
        raise Interrupted("interrupted during download: the download was cancelled; the "
                          "vehicle's mission is unchanged") from None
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
                   timeouts: Timeouts | None = None, progress: ProgressFn | None = None,
                   retries: int = 3, restore: Restore = "backup", backup: bool = True,
                   on_backup: Callable[[Mission], None] | None = None) -> UploadReport:
    """Replace the vehicle's mission with ``mission`` as one transaction.

    First the vehicle's mission is read (the backup, handed to ``on_backup`` before anything
    is sent, e.g. to write it to a file). Then the upload runs and (``verify``) is read back
    and compared item by item; a missing final ACK is always settled by a read-back (NOTES
    5.4). A failed transfer is retried from the start up to ``retries`` times (the vehicle's
    own timeout, ours, a failed read-back download); a refusal (NO_SPACE, an invalid item,
    DENIED) or a read-back that differs is not retried. If it still fails, or Ctrl-C
    interrupts it, the vehicle is told to cancel (MISSION_ACK OPERATION_CANCELLED), and
    where its mission may have changed (ArduPilot writes items as they arrive; any firmware
    once it accepted the new list) the backup is uploaded again, or the mission cleared with
    ``restore="clear"``, and that is verified by read-back: the vehicle ends with the old
    mission or the new one, never unknowingly with a mix.

    The backup is taken on every firmware (``backup=False`` skips it): atomic storage (PX4,
    generic) keeps the old mission through a failed transfer, but not through an accepted one
    whose read-back differs, and the backup is the operator's record of what was replaced.

    Raises
    ------
    InputError
        The vehicle's firmware cannot take the mission (nothing was sent).
    TransferError
        The backup could not be read (nothing was sent), or the upload or its verification
        failed; ``vehicle_mission`` and the message say what the vehicle holds now
        (``unchanged``, ``restored``, ``cleared``, or ``mixed``/``unknown`` if even the
        restore failed).
    Interrupted
        Ctrl-C; the message says what the vehicle holds (a second Ctrl-C during the restore
        aborts it: the mission may then be mixed).
    """
    check_options(retries, restore, backup)
    vehicle = link.require_vehicle()
    done = transact(link, for_vehicle(mission, vehicle), verify=verify, timeouts=timeouts,
                    progress=progress, retries=retries, restore=restore, backup=backup,
                    on_backup=None if on_backup is None else lambda items: on_backup(
                        from_vehicle_items(items, firmware=vehicle.firmware)))
    return UploadReport(done.count, done.acked, done.verified, vehicle.firmware,
                        done.elapsed_s, upload_s=done.seconds["upload"],
                        verify_s=done.seconds["verify"], backup_s=done.seconds["backup"],
                        retries=done.retries,
                        backup=None if done.backup is None else from_vehicle_items(
                            done.backup, firmware=vehicle.firmware))


def clear_mission(link: VehicleLink, *, timeouts: Timeouts | None = None) -> None:
    """Delete the vehicle's mission; raises TransferError (mission unchanged) on refusal."""
    machine = ClearMachine(link.require_vehicle().peer, timeouts=timeouts, me=link.me)
    t = machine.timeouts
    link.run(machine, wait_s=t.ack_s * (t.retries + 2)).result()


def set_current(link: VehicleLink, seq: int, *, timeouts: Timeouts | None = None) -> bool:
    """Make wire item ``seq`` current; True when the legacy MISSION_SET_CURRENT was needed.

    Remembers per vehicle that DO_SET_MISSION_CURRENT is unsupported, as MAVProxy does.
    """
    peer = link.require_vehicle().peer
    machine = SetCurrentMachine(peer, seq, timeouts=timeouts, me=link.me,
                                legacy=peer in link.legacy_set_current)
    t = machine.timeouts
    legacy = bool(link.run(machine, wait_s=2 * t.ack_s * (t.retries + 2)).result())
    if legacy:
        link.legacy_set_current.add(peer)
    return legacy
