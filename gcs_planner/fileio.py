"""Atomic file writes: temporary file in the same folder, fsync, then rename."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from gcs_planner.errors import InputError, OperationError

__all__ = ["write_text_atomic", "write_bytes_atomic"]


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    """Replace ``path`` with ``data`` so readers see the old file or the new one, never half.

    Raises InputError naming the file when its folder is missing or not writable, and
    OperationError when the write itself fails (e.g. disk full); the old file stays intact.
    """
    target = Path(path)
    try:
        _write(target, data)
    except (FileNotFoundError, NotADirectoryError, IsADirectoryError, PermissionError) as err:
        raise InputError(f"cannot write here: {err.strerror}", path=str(target)) from None
    except OSError as err:
        raise OperationError(f"writing {target} failed: {err.strerror or err}",
                             stage="write") from None


def _write(target: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent or ".")
    try:
        os.chmod(tmp, _mode_for(target))  # mkstemp makes 0600; exports should look like any file
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _mode_for(target: Path) -> int:
    """Keep an existing file's permissions; a new file gets 0666 less the umask."""
    try:
        return target.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Atomic text write, UTF-8, LF line endings exactly as given (no newline translation)."""
    write_bytes_atomic(path, text.encode("utf-8"))
