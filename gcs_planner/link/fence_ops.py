"""Fence and rally lists on a ``VehicleLink``: upload (transactional, verified by read-back),
download, clear (MAV_MISSION_TYPE_FENCE and _RALLY, issue 23 point 4).

The transaction is the missions' (``transaction.transact``: backup, retries, cancel, restore,
Ctrl-C) on the list's ``mission_type``, compared by ``diff_list``. What the vehicle keeps
after a failure is its firmware's ``MissionProtocol.atomic_list``, from ArduPilot's source
(May 2025):

- fence (``MissionItemProtocol_Fence``): items go to a buffer and are written only when the
  last one arrived and the whole list validated (``AC_PolyFence_loader::write_fence``); a
  refused item, a failed validation (MISSION_ACK ERROR after the last item), its own 8 s
  timeout or our cancel leave the old fence. So a failed fence upload never needs a
  restore: the vehicle ``keeps its previous fence``.
- rally (``MissionItemProtocol_Rally``): MISSION_COUNT truncates the list (``RALLY_TOTAL``)
  and each item is written as it arrives, as ArduPilot's missions are; a failed upload may
  leave old and new points mixed, so the backup is uploaded again and verified (PX4, which
  keeps two copies of each list in dataman, keeps the old one).

ArduPilot keeps a rally altitude as int16 whole metres (``RallyLocation.alt``, truncated), so
rally altitudes are sent rounded up to whole metres (never lower than asked), which makes
the read-back exact.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from gcs_planner.airspace.model import Zone
from gcs_planner.errors import Interrupted
from gcs_planner.link.connection import VehicleLink
from gcs_planner.link.control import ClearMachine
from gcs_planner.link.transaction import download_items, transact
from gcs_planner.link.transfer import LIST_NOUNS, Timeouts, TransferError
from gcs_planner.mission.fence import (
    FENCE,
    RALLY,
    FenceItemError,
    RallyPoint,
    fence_items,
    fence_zones,
    rally_items,
    rally_points,
)
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Firmware
from gcs_planner.progress import ProgressFn

__all__ = ["ListReport", "LIST_NAMES", "upload_list", "download_list", "clear_list",
           "diff_list", "upload_fence", "download_fence", "clear_fence", "upload_rally",
           "download_rally", "clear_rally", "rally_for_wire"]

LIST_NAMES = {FENCE: LIST_NOUNS[FENCE], RALLY: LIST_NOUNS[RALLY]}
"""mission_type -> what messages call the list."""


@dataclass(frozen=True, slots=True)
class ListReport:
    """What a fence or rally upload achieved: ``verified`` only when a read-back matched
    item by item; ``backup`` the list the vehicle held before (None: no backup taken)."""

    mission_type: int
    count: int
    acked: bool
    verified: bool
    firmware: Firmware
    elapsed_s: float
    retries: int = 0
    backup: tuple[MissionItem, ...] | None = None

    @property
    def name(self) -> str:
        return LIST_NAMES[self.mission_type]


def _check_type(mission_type: int) -> None:
    if mission_type not in LIST_NAMES:
        raise ValueError(f"mission_type must be {FENCE} (fence) or {RALLY} (rally), "
                         f"got {mission_type!r}")


def _f32(value: float) -> float:
    return float(np.float32(value))


def diff_list(sent: Sequence[MissionItem], got: Sequence[MissionItem]) -> list[str]:
    """Differences between an uploaded fence or rally list and its read-back: seq, command,
    frame, x, y exact, param1..4 and z as float32 (what the wire and ArduPilot keep)."""
    if len(sent) != len(got):
        return [f"count {len(sent)} sent, {len(got)} read back"]
    diffs: list[str] = []
    for a, b in zip(sent, got, strict=True):
        for name in ("seq", "command", "frame", "x", "y", "mission_type"):
            if getattr(a, name) != getattr(b, name):
                diffs.append(f"item {a.seq}: {name} {getattr(a, name)} != {getattr(b, name)}")
        for name, x, y in (*((f"param{i}", p, q) for i, (p, q) in
                             enumerate(zip(a.params, b.params, strict=True), start=1)),
                           ("z", a.z, b.z)):
            if not (_f32(x) == _f32(y) or (math.isnan(x) and math.isnan(y))):
                diffs.append(f"item {a.seq}: {name} {x:g} != {y:g}")
    return diffs


def upload_list(link: VehicleLink, items: Sequence[MissionItem], mission_type: int, *,
                verify: bool = True, timeouts: Timeouts | None = None,
                progress: ProgressFn | None = None, retries: int = 3) -> ListReport:
    """Replace the vehicle's fence (``mission_type`` 1) or rally list (2) with ``items`` as
    one transaction: backup read first, upload, read-back compared item by item; retried
    and cancelled as ``ops.upload_mission``; where the vehicle may hold a mix (rally on
    ArduPilot) the backup is put back and verified.

    Raises
    ------
    TransferError
        The backup could not be read (nothing was sent), or the upload or its verification
        failed; the message and ``vehicle_mission`` say what the vehicle holds now.
    Interrupted
        Ctrl-C; the message says what the vehicle holds.
    """
    _check_type(mission_type)
    vehicle = link.require_vehicle()
    wire = tuple(dataclasses.replace(item, seq=i, mission_type=mission_type, current=0)
                 for i, item in enumerate(items))
    done = transact(link, wire, mission_type=mission_type, compare=diff_list, verify=verify,
                    timeouts=timeouts, progress=progress, retries=retries)
    return ListReport(mission_type, done.count, done.acked, done.verified, vehicle.firmware,
                      done.elapsed_s, done.retries, done.backup)


def download_list(link: VehicleLink, mission_type: int, *, timeouts: Timeouts | None = None,
                  progress: ProgressFn | None = None) -> tuple[MissionItem, ...]:
    """The vehicle's fence or rally list as wire items. Interrupted on Ctrl-C (cancelled
    at the vehicle; a download changes nothing)."""
    _check_type(mission_type)
    try:
        return download_items(link, timeouts=timeouts, progress=progress,
                              mission_type=mission_type)
    except KeyboardInterrupt:
        raise Interrupted(f"interrupted during download: the download was cancelled; the "
                          f"vehicle's {LIST_NAMES[mission_type]} is unchanged") from None


def clear_list(link: VehicleLink, mission_type: int, *, timeouts: Timeouts | None = None
               ) -> None:
    """Delete the vehicle's fence or rally list (MISSION_CLEAR_ALL of that type); raises
    TransferError (list unchanged) on refusal, e.g. ArduPilot while it is receiving one."""
    _check_type(mission_type)
    machine = ClearMachine(link.require_vehicle().peer, timeouts=timeouts, me=link.me,
                           mission_type=mission_type)
    t = machine.timeouts
    try:
        link.run(machine, wait_s=t.ack_s * (t.retries + 2)).result()
    except TransferError as err:
        if err.result == "TIMEOUT":
            raise
        # ClearMachine words its refusal for missions
        raise TransferError(f"vehicle refused to clear its {LIST_NAMES[mission_type]}",
                            stage="clear", result=err.result, noun=err.noun) from None


def upload_fence(link: VehicleLink, zones: Sequence[Zone], **options: Any) -> ListReport:
    """``upload_list`` of ``fence_items(zones)``; options as ``upload_list``."""
    return upload_list(link, fence_items(zones), FENCE, **options)


def download_fence(link: VehicleLink, *, timeouts: Timeouts | None = None,
                   progress: ProgressFn | None = None) -> tuple[Zone, ...]:
    """The vehicle's fence as zones (``fence N``); TransferError naming the item when the
    vehicle's list is not a fence ``fence_zones`` can read."""
    items = download_list(link, FENCE, timeouts=timeouts, progress=progress)
    try:
        return fence_zones(items)
    except FenceItemError as err:
        raise TransferError(f"the vehicle's fence is not readable: {err}", stage="download",
                            seq=err.index, result="INVALID") from None


def clear_fence(link: VehicleLink, *, timeouts: Timeouts | None = None) -> None:
    """``clear_list`` of the fence."""
    clear_list(link, FENCE, timeouts=timeouts)


def rally_for_wire(points: Sequence[RallyPoint]) -> tuple[RallyPoint, ...]:
    """``points`` with altitudes rounded up to whole metres (ArduPilot keeps int16 metres,
    truncated; rounding up keeps a rally altitude at least what was asked)."""
    return tuple(dataclasses.replace(p, alt_m=float(math.ceil(p.alt_m - 1e-9)))
                 for p in points)


def upload_rally(link: VehicleLink, points: Sequence[RallyPoint], **options: Any
                 ) -> ListReport:
    """``upload_list`` of the rally items of ``rally_for_wire(points)``."""
    return upload_list(link, rally_items(rally_for_wire(points)), RALLY, **options)


def download_rally(link: VehicleLink, *, timeouts: Timeouts | None = None,
                   progress: ProgressFn | None = None) -> tuple[RallyPoint, ...]:
    """The vehicle's rally points; TransferError naming the item that is not one."""
    items = download_list(link, RALLY, timeouts=timeouts, progress=progress)
    try:
        return rally_points(items)
    except FenceItemError as err:
        raise TransferError(f"the vehicle's rally list is not readable: {err}",
                            stage="download", seq=err.index, result="INVALID") from None


def clear_rally(link: VehicleLink, *, timeouts: Timeouts | None = None) -> None:
    """``clear_list`` of the rally points."""
    clear_list(link, RALLY, timeouts=timeouts)
