"""Atomic file writes: temporary file in the same folder, fsync, then rename; and several
files as one: all of them replaced, or none."""

from __future__ import annotations

import errno
import os
import secrets
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path

from gcs_planner.errors import InputError, OperationError

__all__ = ["write_text_atomic", "write_bytes_atomic", "all_or_nothing", "require_folder",
           "check_outputs", "place_error"]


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
    except (ValueError, OSError) as err:  # ValueError: a NUL byte in the path
        raise place_error(err, target) from None


def place_error(err: ValueError | OSError, target: Path) -> InputError | OperationError:
    """The one error for a failed write of ``target``: InputError when the place is unusable
    (``_BAD_PLACE``), OperationError when the write itself failed."""
    if isinstance(err, ValueError):
        return InputError(f"cannot write here: {err}", path=str(target))
    reason = err.strerror or str(err)
    if err.errno in _BAD_PLACE:
        return InputError(f"cannot write here: {reason}", path=str(target))
    return OperationError(f"writing {target} failed: {reason}", stage="write")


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

    An error the block raises about a temporary names its target instead (the user never
    chose the temporary's name); a failed rename is ``place_error``'s InputError or
    OperationError naming the target.
    """
    token = secrets.token_hex(4)
    temps = [t.with_name(f".{t.stem}.{token}.partial{t.suffix}") for t in targets]
    keeps = [t.with_name(f".{t.stem}.{token}.previous{t.suffix}") for t in targets]
    replaced: list[int] = []
    try:
        try:
            yield temps
        except InputError as err:
            renamed = _renamed(err, dict(zip(map(str, temps), map(str, targets), strict=True)))
            if renamed is err:
                raise
            raise renamed from None
        for i, (temp, target, keep) in enumerate(zip(temps, targets, keeps, strict=True)):
            try:
                if target.exists():
                    os.link(target, keep)  # the old file survives under a second name
                os.replace(temp, target)
            except OSError as err:
                raise place_error(err, target) from None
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


def _renamed(err: InputError, names: dict[str, str]) -> InputError:
    if err.path not in names:
        return err
    return InputError(err.message, path=names[err.path], line=err.line, field=err.field)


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


def check_outputs(outputs: Mapping[str, Path | None], *,
                  suffixes: Mapping[str, Sequence[str]] | None = None,
                  creates: Path | None = None) -> None:
    """Refuse, before any work, outputs that could only fail or surprise: one file named
    by two options, a name that is an existing folder, a suffix that is not the option's
    format, a folder that is missing, not a folder or not writable.

    ``outputs`` maps the option (as the user wrote it: ``--out``, ``output.plan``) to its
    path (None: not given); ``suffixes`` maps an option to the suffixes its format allows;
    ``creates`` is the one folder the command makes when missing (``require_folder``).
    Raises InputError naming the option (both, for a shared file) and the path.
    """
    given = {option: path for option, path in outputs.items() if path is not None}
    seen: dict[Path, str] = {}
    for option, path in given.items():
        key = _identity(path)
        if key in seen:
            raise InputError(f"{seen[key]} and {option} name the same file; give each output "
                             "its own name", path=str(path), field=option)
        seen[key] = option
    for option, path in given.items():
        allowed = tuple((suffixes or {}).get(option, ()))
        if allowed and path.suffix.lower() not in allowed:
            raise InputError(f"{option} writes {' or '.join(allowed)}, got "
                             f"{path.suffix or 'no suffix'!r}", path=str(path), field=option)
        if path.is_dir():
            raise InputError("is a folder; name the file to write", path=str(path),
                             field=option)
        _require_writable(path, option, may_be_missing=path.parent == creates)


def _identity(path: Path) -> Path:
    """Two spellings of one file (``./a``, ``b/../a``, a symlink) compare equal."""
    try:
        return path.resolve()
    except (OSError, RuntimeError):  # a symlink loop: compare as written
        return path.absolute()


def _require_writable(path: Path, field: str, *, may_be_missing: bool = False) -> None:
    """The folder exists and a file can be made in it: tried for real (root passes every
    permission test, but not a read-only mount or an immutable folder)."""
    folder = path.parent
    if may_be_missing and not folder.exists():
        folder = folder.parent  # it will be made there
        if not folder.is_dir():
            raise InputError(f"folder {str(folder)!r} does not exist", path=str(path),
                             field=field)
    else:
        require_folder(path, field=field)
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=folder)
    except (OSError, ValueError) as err:
        raise _with_field(place_error(err, path), field) from None
    os.close(fd)
    os.unlink(probe)


def _with_field(err: InputError | OperationError, field: str) -> InputError | OperationError:
    if isinstance(err, InputError):
        return InputError(err.message, path=err.path, field=field)
    return err
