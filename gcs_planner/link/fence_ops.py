"""Fence and rally lists on a ``VehicleLink``: upload (transactional, verified by read-back),
download, clear (MAV_MISSION_TYPE_FENCE and _RALLY, issue 23 point 4).

The transaction is ``ops.upload_mission``'s (backup, retries, cancel, restore, Ctrl-C), run
on the other list through ``_TypedLink``: a view of the link that gives every transfer
machine the list's ``mission_type``. What the vehicle keeps after a failure follows
ArduPilot's source (May 2025):

- fence (``MissionItemProtocol_Fence``): items go to a buffer and are written only when the
  last one arrived and the whole list validated (``AC_PolyFence_loader::write_fence``); a
  refused item, a failed validation (MISSION_ACK ERROR after the last item), its own 8 s
  timeout or our cancel leave the old fence. So a failed fence upload never needs a
  restore: the vehicle ``keeps its previous fence``.
- rally (``MissionItemProtocol_Rally``): MISSION_COUNT truncates the list (``RALLY_TOTAL``)
  and each item is written as it arrives, as ArduPilot's missions are; a failed upload may
  leave old and new points mixed, so the backup is uploaded again and verified (PX4, whose
  storage is atomic, keeps the old list).

ArduPilot keeps a rally altitude as int16 whole metres (``RallyLocation.alt``, truncated), so
rally altitudes are sent rounded up to whole metres (never lower than asked), which makes
the read-back exact.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from gcs_planner.airspace.model import Zone
from gcs_planner.errors import Interrupted
from gcs_planner.link.connection import Vehicle, VehicleLink
from gcs_planner.link.control import ClearMachine
from gcs_planner.link.mav import Message
from gcs_planner.link.ops import _Transaction, download_items
from gcs_planner.link.transfer import Timeouts, TransferError
from gcs_planner.link.upload import UploadResult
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

LIST_NAMES = {FENCE: "fence", RALLY: "rally list"}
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


class _TypedLink:
    """The link as seen by one list's transfers: every machine it runs gets
    ``mission_type``, and every MISSION_ACK it sends (a cancel) carries it."""

    def __init__(self, link: VehicleLink, mission_type: int) -> None:
        self._link, self.mission_type = link, mission_type

    def run(self, machine: Any, *, wait_s: float) -> Any:
        machine.mission_type = self.mission_type
        return self._link.run(machine, wait_s=wait_s)

    def send(self, msg: Message) -> None:
        if msg.get_type() == "MISSION_ACK":
            msg.mission_type = self.mission_type
        self._link.send(msg)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._link, name)


def _typed(link: VehicleLink, mission_type: int) -> VehicleLink:
    if mission_type not in LIST_NAMES:
        raise ValueError(f"mission_type must be {FENCE} (fence) or {RALLY} (rally), "
                         f"got {mission_type!r}")
    return cast(VehicleLink, _TypedLink(link, mission_type))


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


class _ListTransaction(_Transaction):
    """``ops._Transaction`` on a fence or rally list: its own read-back comparison, no
    mission conversions, and the storage rule of that list (module docstring)."""

    def __init__(self, link: VehicleLink, vehicle: Vehicle, items: tuple[MissionItem, ...],
                 timeouts: Timeouts, progress: ProgressFn | None, *, mission_type: int,
                 restore_tries: int) -> None:
        super().__init__(_typed(link, mission_type), vehicle, items, timeouts, progress,
                         restore_tries=restore_tries)
        self.mission_type = mission_type
        # the fence is buffered until complete on every firmware we know; rally points are
        # written as they arrive wherever missions are (ArduPilot)
        self.mixes = mission_type == RALLY and not vehicle.profile.protocol.atomic

    def _attempt(self, verify: bool, attempt: int) -> ListReport:  # type: ignore[override]
        result: UploadResult = self._timed(  # type: ignore[assignment]
            "upload", lambda: self._upload(self.items, "upload"))
        self.changed = True
        if verify or not result.acked:
            self._timed("verify", self._verify)
        return ListReport(self.mission_type, len(self.items), result.acked,
                          verify or not result.acked, self.firmware,
                          self.link.clock() - self._t0, attempt, self.backup)

    def _verify(self) -> None:
        try:
            got = download_items(self.link, timeouts=self.t, progress=self._progress("verify"),
                                 stage="verify")
        except TransferError as err:
            raise TransferError(f"could not read the mission back: {err.detail}",
                                stage="verify", seq=err.seq, result=err.result,
                                vehicle_mission="unknown") from None
        diffs = diff_list(self.items, got)
        if diffs:
            more = f" (+{len(diffs) - 1} more)" if len(diffs) > 1 else ""
            raise TransferError(f"read-back differs: {diffs[0]}{more}", stage="verify",
                                result="MISMATCH",
                                vehicle_mission="mixed" if self.mixes else "unknown")

    def _holds(self, items: tuple[MissionItem, ...], got: tuple[MissionItem, ...]) -> bool:
        return not diff_list(items, got)


def _named(err: TransferError | Interrupted, mission_type: int) -> TransferError | Interrupted:
    """The same error with "mission" read as the list's name (the shared texts say
    mission: ``transfer.state_text``)."""
    name = LIST_NAMES[mission_type]
    text = (str(err).replace("previous mission", f"previous {name}")
            .replace("vehicle's mission", f"vehicle's {name}")
            .replace("the mission", f"the {name}").replace("its mission", f"its {name}"))
    if isinstance(err, Interrupted):
        return Interrupted(text)
    out = TransferError(err.reason, stage=err.stage or "upload", seq=err.seq, result=err.result,
                        field=err.field, vehicle_mission=err.vehicle_mission)
    out.args = (text,)
    return out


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
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ValueError(f"retries must be an integer >= 0, got {retries!r}")
    vehicle = link.require_vehicle()
    wire = tuple(dataclasses.replace(item, seq=i, mission_type=mission_type, current=0)
                 for i, item in enumerate(items))
    job = _ListTransaction(link, vehicle, wire, timeouts if timeouts is not None
                           else Timeouts(), progress, mission_type=mission_type,
                           restore_tries=max(retries, 3) + 1)
    try:
        return job.run(verify=verify, retries=retries, restore="backup",  # type: ignore[return-value]
                       backup=True, on_backup=None)
    except TransferError as err:
        raise _named(err, mission_type) from None
    except KeyboardInterrupt:
        raise _named(job.interrupted("backup"), mission_type) from None


def download_list(link: VehicleLink, mission_type: int, *, timeouts: Timeouts | None = None,
                  progress: ProgressFn | None = None) -> tuple[MissionItem, ...]:
    """The vehicle's fence or rally list as wire items. Interrupted on Ctrl-C (cancelled
    at the vehicle; a download changes nothing)."""
    try:
        return download_items(_typed(link, mission_type), timeouts=timeouts,
                              progress=progress)
    except TransferError as err:
        raise _named(err, mission_type) from None
    except KeyboardInterrupt:
        raise Interrupted(f"interrupted during download: the download was cancelled; the "
                          f"vehicle's {LIST_NAMES[mission_type]} is unchanged") from None


def clear_list(link: VehicleLink, mission_type: int, *, timeouts: Timeouts | None = None
               ) -> None:
    """Delete the vehicle's fence or rally list (MISSION_CLEAR_ALL of that type); raises
    TransferError (list unchanged) on refusal, e.g. ArduPilot while it is receiving one."""
    machine = ClearMachine(link.require_vehicle().peer, timeouts=timeouts, me=link.me,
                           mission_type=mission_type)
    t = machine.timeouts
    try:
        link.run(machine, wait_s=t.ack_s * (t.retries + 2)).result()
    except TransferError as err:
        raise _named(err, mission_type) from None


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
