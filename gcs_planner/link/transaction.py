"""Any list on a ``VehicleLink`` (0 mission, 1 fence, 2 rally): the plain transfers
(``upload_items``, ``download_items``, ``cancel_upload``) and the transaction over them
(``transact``: backup, upload, read-back, retries, cancel, restore), which missions
(``ops``) and fence and rally lists (``fence_ops``) share."""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

from gcs_planner.errors import Interrupted
from gcs_planner.link.connection import Vehicle, VehicleLink
from gcs_planner.link.control import CancelMachine, cancel_message
from gcs_planner.link.download import DownloadMachine
from gcs_planner.link.transfer import (
    Timeouts,
    TransferError,
    VehicleMission,
    list_noun,
    state_text,
)
from gcs_planner.link.upload import UploadMachine, UploadResult
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.wire import diff_items, from_vehicle_items
from gcs_planner.progress import ProgressFn

__all__ = ["Restore", "Compare", "upload_items", "download_items", "cancel_upload",
           "check_options", "Transacted", "transact"]

Restore = Literal["backup", "clear"]
Compare = Callable[[Sequence[MissionItem], Sequence[MissionItem]], list[str]]
"""Differences between the list sent and its read-back, as lines (empty: the same)."""

logger = logging.getLogger(__name__)


def _run(link: VehicleLink, machine: UploadMachine | DownloadMachine | CancelMachine,
         wait_s: float) -> None:
    """``link.run``; a download that failed or is interrupted (Ctrl-C) is cancelled at the
    vehicle (MISSION_ACK OPERATION_CANCELLED, not waited for), so that PX4 does not sit in
    its sending state, refusing uploads, until its 5 s timeout."""
    try:
        link.run(machine, wait_s=wait_s)
    except KeyboardInterrupt:
        if isinstance(machine, DownloadMachine) and not machine.done:
            link.send(cancel_message(machine.vehicle, machine.mission_type))
        raise
    if isinstance(machine, DownloadMachine) and machine.error is not None:
        link.send(cancel_message(machine.vehicle, machine.mission_type))


def upload_items(link: VehicleLink, items: Sequence[MissionItem], *,
                 timeouts: Timeouts | None = None, progress: ProgressFn | None = None,
                 mission_type: int = 0) -> UploadResult:
    """Upload a wire list as is (no verification, no backup); raises TransferError on failure."""
    vehicle = link.require_vehicle()
    t = timeouts if timeouts is not None else Timeouts()
    machine = UploadMachine(items, vehicle.peer, timeouts=t, me=link.me, progress=progress,
                            mixed_on_failure=not vehicle.profile.protocol.atomic_list(
                                mission_type), mission_type=mission_type)
    _run(link, machine, t.deadline_s(len(machine.items)))
    return machine.result()


def cancel_upload(link: VehicleLink, *, timeouts: Timeouts | None = None,
                  mission_type: int = 0) -> bool:
    """Tell the vehicle to stop receiving (``CancelMachine``); True once it went quiet."""
    machine = CancelMachine(link.require_vehicle().peer, timeouts=timeouts, me=link.me,
                            mission_type=mission_type)
    t = machine.timeouts
    _run(link, machine, t.ack_s * (t.retries + 2))
    return machine.result()


def download_items(link: VehicleLink, *, timeouts: Timeouts | None = None,
                   progress: ProgressFn | None = None, stage: str = "download",
                   mission_type: int = 0) -> tuple[MissionItem, ...]:
    """The vehicle's list of ``mission_type`` as wire items (the mission: ArduPilot's home
    at seq 0).

    Ctrl-C cancels the download at the vehicle and raises KeyboardInterrupt.
    """
    vehicle = link.require_vehicle()
    t = timeouts if timeouts is not None else Timeouts()
    machine = DownloadMachine(vehicle.peer, timeouts=t, me=link.me, progress=progress,
                              stage=stage, mission_type=mission_type)
    # the count is unknown until MISSION_COUNT; allow the largest mission a vehicle holds
    _run(link, machine, t.deadline_s(1000))
    return machine.result().items


def check_options(retries: int, restore: Restore, backup: bool) -> None:
    """Raise ValueError for options ``transact`` and ``upload_mission`` cannot honour."""
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ValueError(f"retries must be an integer >= 0, got {retries!r}")
    if restore not in ("backup", "clear"):
        raise ValueError(f"restore must be 'backup' or 'clear', got {restore!r}")
    if restore == "backup" and not backup:
        raise ValueError("restore='backup' needs backup=True")


@dataclass(frozen=True, slots=True)
class Transacted:
    """What ``transact`` achieved: the wire list's ``count``, the final ACK, whether a
    read-back matched, failed attempts before the good one, the whole time and its split
    (``seconds``: backup, upload, verify), and the list the vehicle held before."""

    count: int
    acked: bool
    verified: bool
    retries: int
    elapsed_s: float
    seconds: dict[str, float]
    backup: tuple[MissionItem, ...] | None


def transact(link: VehicleLink, items: Sequence[MissionItem], *, mission_type: int = 0,
             compare: Compare | None = None, mixes: bool | None = None, verify: bool = True,
             timeouts: Timeouts | None = None, progress: ProgressFn | None = None,
             retries: int = 3, restore: Restore = "backup", backup: bool = True,
             on_backup: Callable[[tuple[MissionItem, ...]], None] | None = None
             ) -> Transacted:
    """Replace the vehicle's list of ``mission_type`` (0 mission, 1 fence, 2 rally) with the
    wire list ``items`` as one transaction, as ``upload_mission`` describes: backup (handed
    to ``on_backup`` before anything is sent), upload, read-back compared by ``compare``
    (default ``wire.diff_items`` for the firmware), retries, cancel, restore.

    ``mixes``: a failed upload may leave old and new items mixed, so the backup is put back
    (default: the firmware's ``MissionProtocol.atomic_list`` says it does not). Messages
    name the list (``transfer.LIST_NOUNS``). Raises TransferError or Interrupted, saying
    what the vehicle holds.
    """
    check_options(retries, restore, backup)
    vehicle = link.require_vehicle()
    job = _Transaction(link, vehicle, tuple(items),
                       timeouts if timeouts is not None else Timeouts(), progress,
                       restore_tries=max(retries, 3) + 1, mission_type=mission_type,
                       compare=compare, mixes=mixes)
    try:
        return job.run(verify=verify, retries=retries, restore=restore, backup=backup,
                       on_backup=on_backup)
    except KeyboardInterrupt:
        raise job.interrupted(restore) from None


# Failures worth a fresh attempt: the link lost too much (ours or the vehicle's timeout),
# or the read-back download failed. Refusals and a differing read-back would repeat.
_RETRYABLE = frozenset({"TIMEOUT", "OPERATION_CANCELLED"})


def _retryable(err: TransferError) -> bool:
    return err.result in _RETRYABLE or (err.stage == "verify" and err.result != "MISMATCH")


class _Transaction:
    """The steps of ``transact`` and what the vehicle may hold after each."""

    def __init__(self, link: VehicleLink, vehicle: Vehicle, items: tuple[MissionItem, ...],
                 timeouts: Timeouts, progress: ProgressFn | None, *, restore_tries: int,
                 mission_type: int = 0, compare: Compare | None = None,
                 mixes: bool | None = None) -> None:
        self.link, self.vehicle, self.items = link, vehicle, items
        self.t, self.progress = timeouts, progress
        self.restore_tries = restore_tries  # the safety net gets at least 4 attempts
        self.machine: UploadMachine | None = None  # the upload running or last run
        self.firmware = vehicle.firmware
        self.mission_type, self.noun = mission_type, list_noun(mission_type)
        self.compare: Compare = compare if compare is not None else (
            lambda sent, got: diff_items(sent, got, self.firmware))
        # writes items as they arrive (ArduPilot's mission and rally points)
        self.mixes = (not vehicle.profile.protocol.atomic_list(mission_type) if mixes is None
                      else mixes)
        self.backup: tuple[MissionItem, ...] | None = None
        self.stage = "backup"
        self.sending = False  # a MISSION_COUNT of ours may be in progress at the vehicle
        self.changed = False  # the vehicle's list may differ from the backup
        self.worst: VehicleMission = "unknown"  # what a failed restore leaves: "mixed" once
        # a failed transfer may have left items of two lists, else only "unknown"
        self.seconds = {"backup": 0.0, "upload": 0.0, "verify": 0.0}
        self._t0 = link.clock()

    def _error(self, message: str, err: TransferError | None = None, *, stage: str,
               result: str | None = None, vehicle_mission: VehicleMission) -> TransferError:
        return TransferError(message, stage=stage, seq=None if err is None else err.seq,
                             result=result if err is None else err.result,
                             vehicle_mission=vehicle_mission, noun=self.noun)

    def _timed(self, stage: str, step: Callable[[], object]) -> object:
        self.stage, t0 = stage, self.link.clock()
        try:
            return step()
        finally:
            self.seconds[stage] = self.seconds.get(stage, 0.0) + self.link.clock() - t0

    def _progress(self, stage: str) -> ProgressFn | None:
        outer = self.progress
        if outer is None:
            return None
        return lambda event: outer(dataclasses.replace(event, stage=stage))

    def _download(self, stage: str, progress_stage: str) -> tuple[MissionItem, ...]:
        return download_items(self.link, timeouts=self.t, progress=self._progress(
            progress_stage), stage=stage, mission_type=self.mission_type)

    def run(self, *, verify: bool, retries: int, restore: Restore, backup: bool,
            on_backup: Callable[[tuple[MissionItem, ...]], None] | None) -> Transacted:
        if backup:
            self.backup = self._timed("backup", self._read_backup)  # type: ignore[assignment]
            if on_backup is not None:
                on_backup(self.backup or ())
        failures: list[TransferError] = []
        for attempt in range(retries + 1):
            try:
                return self._attempt(verify, attempt)
            except TransferError as err:
                failures.append(err)
                self._note_failure(err)
                logger.info("attempt %d of %d failed: %s", attempt + 1, retries + 1, err)
                if not _retryable(err):
                    break
        raise self._give_up(failures, restore)

    def _read_backup(self) -> tuple[MissionItem, ...]:
        try:
            return self._download("backup", "backup")
        except TransferError as err:
            raise self._error(
                f"could not read the vehicle's {self.noun} before replacing it: "
                f"{err.detail}; nothing was sent (if its {self.noun} cannot be read, clear "
                "it first)", err, stage="backup", vehicle_mission="unchanged") from None

    def _upload(self, items: tuple[MissionItem, ...], stage: str) -> UploadResult:
        self.sending = True
        self.machine = UploadMachine(items, self.vehicle.peer, timeouts=self.t, me=self.link.me,
                                     progress=self._progress(stage), mixed_on_failure=self.mixes,
                                     mission_type=self.mission_type)
        _run(self.link, self.machine, self.t.deadline_s(len(items)))
        result = self.machine.result()
        self.sending = False
        return result

    def _attempt(self, verify: bool, attempt: int) -> Transacted:
        result: UploadResult = self._timed(  # type: ignore[assignment]
            "upload", lambda: self._upload(self.items, "upload"))
        self.changed = True  # accepted (or, without the final ACK, settled by read-back)
        if verify or not result.acked:
            self._timed("verify", self._verify)
        return Transacted(len(self.items), result.acked, verify or not result.acked, attempt,
                          self.link.clock() - self._t0, dict(self.seconds), self.backup)

    def _verify(self) -> None:
        try:
            got = self._download("verify", "verify")
        except TransferError as err:
            raise self._error(f"could not read the {self.noun} back: {err.detail}", err,
                              stage="verify", vehicle_mission="unknown") from None
        diffs = self.compare(self.items, got)
        if diffs:
            more = f" (+{len(diffs) - 1} more)" if len(diffs) > 1 else ""
            raise self._error(f"read-back differs: {diffs[0]}{more}", stage="verify",
                              result="MISMATCH",
                              vehicle_mission="mixed" if self.mixes else "unknown")

    def _note_failure(self, err: TransferError) -> None:
        if err.vehicle_mission == "mixed":
            self.worst = "mixed"
        if err.stage == "upload":
            if err.vehicle_mission != "unchanged":
                self.changed = True
            if self.sending:
                self.sending = False
                if err.result != "OPERATION_CANCELLED":  # else the vehicle already gave up
                    self._cancel()

    def _cancel(self) -> None:
        if not cancel_upload(self.link, timeouts=self.t, mission_type=self.mission_type):
            logger.info("the vehicle kept asking for items after the cancel")

    def _give_up(self, failures: list[TransferError], restore: Restore) -> TransferError:
        """The first failure, what the retries ended with, and what the vehicle holds."""
        first, last = failures[0], failures[-1]
        reason = first.reason
        if len(failures) > 1:
            name = " ".join(x for x in (last.stage, last.result) if x)
            again = ("failed too" if last.reason == first.reason
                     else f"failed, the last with {name}: {last.reason}")
            reason += f"; {len(failures) - 1} retries {again}"
        left: VehicleMission = "unchanged"
        if self.changed:
            left = self._restore(restore)
        return TransferError(reason, stage=first.stage or "upload", seq=first.seq,
                             result=first.result, field=first.field, vehicle_mission=left,
                             noun=self.noun)

    def _restore(self, restore: Restore) -> VehicleMission:
        """Put the backup back (or clear) and verify it by read-back; what the vehicle holds."""
        items = self.backup if restore == "backup" and self.backup is not None else ()
        done: VehicleMission = "restored" if items or restore == "backup" else "cleared"
        self.stage = "restore"
        for _ in range(self.restore_tries):
            try:
                self._upload(items, "restore")
                got = self._download("restore", "restore check")
            except TransferError as err:
                logger.info("restore failed: %s", err)
                self._note_failure(err)
                if not _retryable(err):
                    break
                continue
            if self._holds(items, got):
                self.changed = False
                return done
        return self.worst

    def _holds(self, items: tuple[MissionItem, ...], got: tuple[MissionItem, ...]) -> bool:
        if items:
            return not self.compare(items, got)
        if self.mission_type != 0:
            return not got
        return not from_vehicle_items(got, firmware=self.firmware).items  # a home row may stay

    def interrupted(self, restore: Restore) -> Interrupted:
        """Ctrl-C: cancel, restore where needed, and say what the vehicle holds."""
        stage = self.stage
        try:
            if self.sending:
                self.sending = False
                # atomic storage keeps the old list unless the vehicle had every item
                whole = self.machine is not None and len(self.machine.served) == len(
                    self.machine.items)
                self.changed = self.changed or self.mixes or whole
                self._cancel()
            left: VehicleMission = self._restore(restore) if self.changed else "unchanged"
        except KeyboardInterrupt:
            self.link.send(cancel_message(self.vehicle.peer, self.mission_type))
            return Interrupted(f"interrupted during {stage}, and again during the restore"
                               f"{state_text('mixed' if self.mixes else 'unknown', self.noun)}")
        what = "nothing was sent" if stage == "backup" else "the upload was cancelled"
        return Interrupted(f"interrupted during {stage}: {what}{state_text(left, self.noun)}")
