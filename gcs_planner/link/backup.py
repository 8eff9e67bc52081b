"""Where a vehicle's mission is saved before ours replaces it (``upload_mission``'s backup):
the user's state folder, ``$XDG_STATE_HOME/gcs-planner/backups/`` (default
``~/.local/state/gcs-planner/backups/``), never the working directory, one file per upload
named by the vehicle and the UTC time; and the list of them (``gcs-planner backups``)."""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from gcs_planner.errors import InputError
from gcs_planner.fileio import require_folder
from gcs_planner.mission.files import load_mission, save_mission
from gcs_planner.mission.model import Mission

__all__ = ["backup_folder", "default_backup_path", "backup_saver",
           "BackupFile", "list_backups"]

_STAMP = "%Y%m%dT%H%M%SZ"
_NAME = re.compile(r"backup-sys(?P<system>\d+)(?:-(?P<vehicle>[A-Za-z0-9_-]+?))?"
                   r"-(?P<stamp>\d{8}T\d{6}Z)(?:-(?P<n>\d+))?\.waypoints")


def backup_folder(*, create: bool = False) -> Path:
    """``$XDG_STATE_HOME/gcs-planner/backups`` (a relative or empty XDG_STATE_HOME is
    ignored, as the XDG spec says), else ``~/.local/state/gcs-planner/backups``; ``create``
    makes it (only the user may read it: backups hold where the vehicle flies)."""
    state = os.environ.get("XDG_STATE_HOME", "")
    try:
        base = Path(state) if os.path.isabs(state) else Path.home() / ".local" / "state"
    except RuntimeError:  # no HOME and no passwd entry
        raise InputError("no home folder for the backups: set XDG_STATE_HOME",
                         field="backup") from None
    folder = base / "gcs-planner" / "backups"
    if create:
        try:
            folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        except OSError as err:
            raise InputError(f"cannot create the backup folder: {err.strerror or err}; "
                             "nothing was sent", path=str(folder), field="backup") from None
    return folder


def default_backup_path(system: int, *, vehicle: str | None = None,
                        folder: Path | None = None, now: datetime | None = None) -> Path:
    """``backup-sysSYSID[-VEHICLE]-UTCTIME.waypoints`` in ``folder`` (default
    ``backup_folder()``), a new name each time (never overwritten); ``vehicle`` is a fleet
    vehicle's name, as a fleet's vehicles may share a system id."""
    folder = backup_folder() if folder is None else folder
    stamp = (now or datetime.now(UTC)).strftime(_STAMP)
    head = f"backup-sys{system}" + (f"-{vehicle}" if vehicle else "")
    path = folder / f"{head}-{stamp}.waypoints"
    n = 2
    while path.exists():  # two uploads within a second keep both backups
        path = folder / f"{head}-{stamp}-{n}.waypoints"
        n += 1
    return path


def backup_saver(chosen: Path | None, system: int,
                 on_saved: Callable[[Path, Mission], None] | None = None, *,
                 vehicle: str | None = None) -> Callable[[Mission], None]:
    """An ``on_backup`` for ``upload_mission``: write the backup to ``chosen`` (default a new
    file in ``backup_folder()``, created if missing, named by ``system`` and the fleet
    ``vehicle``) before anything is sent; then ``on_saved``. A backup that cannot be
    written stops the upload (InputError: nothing was sent)."""

    def save(backup: Mission) -> None:
        if chosen is None:
            backup_folder(create=True)
        path = chosen if chosen is not None else default_backup_path(system, vehicle=vehicle)
        require_folder(path, field="backup")
        try:
            save_mission(backup, path)
        except InputError as err:  # fileio names every unusable place this way
            raise InputError(f"cannot write the backup: {err.message}; nothing was sent",
                             path=str(path), field="backup") from None
        if on_saved is not None:
            on_saved(path, backup)

    return save


@dataclass(frozen=True, slots=True)
class BackupFile:
    """One backup: its file, the vehicle's system id and fleet name (None: not in the name),
    when it was taken (UTC; the file's time when the name does not say) and its item count
    (None: the file does not read as a mission)."""

    path: Path
    system: int | None
    vehicle: str | None
    time: datetime
    items: int | None


def list_backups(folder: Path | None = None) -> list[BackupFile]:
    """The backups in ``folder`` (default ``backup_folder()``), newest first."""
    folder = backup_folder() if folder is None else folder
    if not folder.is_dir():
        return []
    found = [_backup_file(path) for path in folder.glob("backup-*.waypoints")
             if path.is_file()]
    return sorted(found, key=_age, reverse=True)


def _age(backup: BackupFile) -> tuple[datetime, int, str]:
    """Taken later, or in the same second with a higher ``-N``: newer."""
    match = _NAME.fullmatch(backup.path.name)
    n = int(match["n"]) if match is not None and match["n"] else 1
    return backup.time, n, backup.path.name


def _backup_file(path: Path) -> BackupFile:
    match = _NAME.fullmatch(path.name)
    system: int | None = None
    vehicle: str | None = None
    if match is not None:
        time = datetime.strptime(match["stamp"], _STAMP).replace(tzinfo=UTC)
        system, vehicle = int(match["system"]), match["vehicle"]
    else:
        time = datetime.fromtimestamp(path.stat().st_mtime, UTC)
    try:
        items: int | None = len(load_mission(path).items)
    except InputError:
        items = None
    return BackupFile(path, system, vehicle, time, items)
