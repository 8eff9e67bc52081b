"""Atomic file writes: temporary file in the same folder, fsync, then rename; and several
files as one: all of them replaced, or none."""

from __future__ import annotations

import errno
import os
import secrets
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from gcs_planner.errors import InputError, OperationError

__all__ = ["write_text_atomic", "write_bytes_atomic", "all_or_nothing", "require_folder"]


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    """Replace ``path`` with ``data`` so readers see the old file or the new one, never half.

    Raises InputError naming the file when the place cannot hold it (folder missing, a file
    where a folder should be, a folder in place of the file, no permission, read-only file
    system, name too long, symlink loop, a NUL in the name), and OperationError naming it when
    the write itself fails (disk full, quota, I/O error); the old file stays intact.
    """
    target = Path(path)
    try:
        _write(target, data)
    except ValueError as err:  # os functions refuse a path holding a NUL byte
        raise InputError(f"cannot write here: {err}", path=str(target)) from None
    except OSError as err:
        reason = err.strerror or str(err)
        if err.errno in _BAD_PLACE:
            raise InputError(f"cannot write here: {reason}", path=str(target)) from None
        raise OperationError(f"writing {target} failed: {reason}", stage="write") from None


# errno values that say the location is unusable (bad input), not that the write failed.
_BAD_PLACE = frozenset({errno.ENOENT, errno.ENOTDIR, errno.EISDIR, errno.EACCES, errno.EPERM,
                        errno.EROFS, errno.ENAMETOOLONG, errno.ELOOP, errno.EEXIST,
                        errno.ENOTEMPTY, errno.EBUSY, errno.EXDEV, errno.EINVAL})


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


@contextmanager
def all_or_nothing(targets: Sequence[Path]) -> Iterator[list[Path]]:
    """Write several files as one: yields a temporary path beside each target (same
    suffix, so format dispatch still works); the caller writes them all, and only when the
    block succeeds are they renamed over the targets. If any write or rename fails the
    targets are left as they were (renamed ones are put back) and the temporaries removed.
    """
    token = secrets.token_hex(4)
    temps = [t.with_name(f".{t.stem}.{token}.partial{t.suffix}") for t in targets]
    keeps = [t.with_name(f".{t.stem}.{token}.previous{t.suffix}") for t in targets]
    replaced: list[int] = []
    try:
        yield temps
        for i, (temp, target, keep) in enumerate(zip(temps, targets, keeps, strict=True)):
            if target.exists():
                os.link(target, keep)  # the old file survives under a second name
            os.replace(temp, target)
            replaced.append(i)
    except BaseException:
        for i in reversed(replaced):  # put back what the failed batch had already replaced
            if keeps[i].exists():
                os.replace(keeps[i], targets[i])
            else:
                targets[i].unlink(missing_ok=True)
        raise
    finally:
        for path in (*temps, *keeps):
            path.unlink(missing_ok=True)


def require_folder(path: Path, *, field: str | None = None, create: bool = False) -> None:
    """Refuse (InputError naming ``path``) an output whose folder is missing or a file;
    ``create`` makes it first (one level only: the tool's own ``out/`` folders)."""
    folder = path.parent
    if create and not folder.exists():
        try:
            folder.mkdir()
        except OSError as err:
            raise InputError(f"cannot create folder {str(folder)!r}: {err.strerror}",
                             path=str(path), field=field) from None
    if not folder.is_dir():
        problem = "is not a folder" if folder.exists() else "does not exist"
        raise InputError(f"folder {str(folder)!r} {problem}", path=str(path), field=field)
