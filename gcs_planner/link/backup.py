"""Where a vehicle's mission is saved before ours replaces it (``upload_mission``'s backup)."""

from __future__ import annotations

from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path

from gcs_planner.errors import InputError
from gcs_planner.fileio import require_folder
from gcs_planner.mission.files import save_mission
from gcs_planner.mission.model import Mission

__all__ = ["BACKUP_FOLDER", "default_backup_path", "backup_saver"]

BACKUP_FOLDER = Path("out")  # the one folder the tool creates (in the working directory)


def default_backup_path(system: int | str, folder: Path | None = None) -> Path:
    """``out/backup-SYSID-UTCTIME.waypoints``, a new name each time (never overwritten);
    a fleet names each vehicle's by the vehicle instead of the system id they may share."""
    folder = BACKUP_FOLDER if folder is None else folder
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    path = folder / f"backup-{system}-{stamp}.waypoints"
    n = 2
    while path.exists():  # two uploads within a second keep both backups
        path = folder / f"backup-{system}-{stamp}-{n}.waypoints"
        n += 1
    return path


def backup_saver(chosen: Path | None, system: int,
                 on_saved: Callable[[Path, Mission], None] | None = None
                 ) -> Callable[[Mission], None]:
    """An ``on_backup`` for ``upload_mission``: write the backup to ``chosen`` (default a new
    file in ``out/``, the only folder created) before anything is sent; then ``on_saved``.
    A backup that cannot be written stops the upload (InputError: nothing was sent)."""

    def save(backup: Mission) -> None:
        path = chosen if chosen is not None else default_backup_path(system)
        require_folder(path, field="backup", create=chosen is None)
        try:
            save_mission(backup, path)
        except InputError as err:  # fileio names every unusable place this way
            raise InputError(f"cannot write the backup: {err.message}; nothing was sent",
                             path=str(path), field="backup") from None
        if on_saved is not None:
            on_saved(path, backup)

    return save
