"""MAVLink 2 signing keys on disk, and the signing timestamp that must never go backwards.

A key is 32 secret bytes in ``$XDG_CONFIG_HOME/gcs-planner/keys/NAME.key`` (default
``~/.config``), a file only its owner may read (0600) in a folder only its owner may enter
(0700); the bytes are never printed, logged or put in a JSON document, only a fingerprint
(the first 8 hex digits of their SHA-256). The last timestamp a link signed with is kept in
the state folder (``$XDG_STATE_HOME/gcs-planner/signing-timestamp``): a vehicle drops a
packet whose timestamp is not above the last it accepted from our stream, so every run
starts above the last run's.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import secrets
import stat
import time
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from gcs_planner.errors import InputError

__all__ = ["KEY_BYTES", "SigningKey", "KeyInfo", "keys_folder", "new_key", "import_key",
           "passphrase_key", "load_key", "list_keys", "remove_key", "fingerprint",
           "SIGNING_EPOCH_S", "timestamp_now", "timestamp_path", "initial_timestamp",
           "save_timestamp"]

KEY_BYTES = 32
SIGNING_EPOCH_S = 1_420_070_400
"""2015-01-01 00:00 UTC in Unix seconds: MAVLink 2 signing timestamps count 10 us from it."""
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")
_SUFFIX = ".key"


@dataclass(frozen=True, slots=True)
class SigningKey:
    """A named key; ``secret`` stays out of ``repr`` so no log or traceback shows it."""

    name: str
    secret: bytes = field(repr=False)

    @property
    def fingerprint(self) -> str:
        return fingerprint(self.secret)


@dataclass(frozen=True, slots=True)
class KeyInfo:
    """What ``key list`` shows of a key: never its bytes."""

    name: str
    created: datetime
    fingerprint: str
    path: Path


def fingerprint(secret: bytes) -> str:
    """The first 8 hex digits of SHA-256(secret): tells keys apart, reveals nothing usable."""
    return hashlib.sha256(secret).hexdigest()[:8]


def passphrase_key(passphrase: str) -> bytes:
    """MAVProxy's key for ``passphrase`` (``signing setup PASS``): SHA-256 of its ASCII bytes,
    the same 32 bytes Mission Planner and MAVProxy derive. Raises InputError for an empty or
    non-ASCII passphrase (MAVProxy encodes it as ASCII and could not use it)."""
    if not passphrase:
        raise InputError("the passphrase is empty", field="passphrase")
    try:
        raw = passphrase.encode("ascii")
    except UnicodeEncodeError:
        raise InputError("the passphrase must be ASCII: MAVProxy and Mission Planner hash "
                         "its ASCII bytes", field="passphrase") from None
    return hashlib.sha256(raw).digest()


def _base(variable: str, default: tuple[str, ...], what: str) -> Path:
    value = os.environ.get(variable, "")
    try:
        return Path(value) if os.path.isabs(value) else Path.home().joinpath(*default)
    except RuntimeError:  # no HOME and no passwd entry
        raise InputError(f"no home folder for the {what}: set {variable}",
                         field=variable) from None


def keys_folder(*, create: bool = False) -> Path:
    """``$XDG_CONFIG_HOME/gcs-planner/keys`` (a relative XDG_CONFIG_HOME is ignored, as the
    XDG spec says), else ``~/.config/gcs-planner/keys``; ``create`` makes it 0700 (and
    narrows it to 0700 if it was wider)."""
    folder = _base("XDG_CONFIG_HOME", (".config",), "signing keys") / "gcs-planner" / "keys"
    if create:
        try:
            folder.mkdir(mode=0o700, parents=True, exist_ok=True)
            if stat.S_IMODE(folder.stat().st_mode) != 0o700:
                folder.chmod(0o700)
        except OSError as err:
            raise InputError(f"cannot create the key folder: {err.strerror or err}",
                             path=str(folder), field="key") from None
    return folder


def _path(name: str, folder: Path | None) -> Path:
    if not _NAME.fullmatch(name):
        raise InputError(f"a key name is 1-64 letters, digits, '_', '-' or '.', starting "
                         f"with a letter or digit; got {name!r}", field="name")
    return (keys_folder() if folder is None else folder) / f"{name}{_SUFFIX}"


def new_key(name: str, *, folder: Path | None = None) -> KeyInfo:
    """A new key of 32 random bytes (``secrets``) saved as ``name``; InputError if the name
    is taken (a key in use on a vehicle must never be overwritten by accident)."""
    return import_key(name, secrets.token_bytes(KEY_BYTES), folder=folder)


def import_key(name: str, secret: bytes, *, folder: Path | None = None) -> KeyInfo:
    """Save ``secret`` (32 bytes) as key ``name``: written whole (0600, then renamed into
    place) or not at all; InputError if the name is taken or the secret is not 32 bytes."""
    if len(secret) != KEY_BYTES:
        raise InputError(f"a signing key is {KEY_BYTES} bytes, got {len(secret)}", field="key")
    folder = keys_folder(create=True) if folder is None else folder
    path = _path(name, folder)
    if path.exists():
        raise InputError(f"key {name!r} exists already ('key remove {name}' first)",
                         path=str(path), field="name")
    created = datetime.now(UTC).replace(microsecond=0)
    body = json.dumps({"name": name, "created": created.isoformat(), "secret": secret.hex()})
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w") as out:
            out.write(body + "\n")
            out.flush()
            os.fsync(out.fileno())
        os.link(tmp, path)  # fails if the name appeared meanwhile: never overwrite
    except FileExistsError:
        raise InputError(f"key {name!r} exists already", path=str(path), field="name") from None
    except OSError as err:
        raise InputError(f"cannot write the key: {err.strerror or err}", path=str(path),
                         field="key") from None
    finally:
        tmp.unlink(missing_ok=True)
    return KeyInfo(name, created, fingerprint(secret), path)


def _read(path: Path) -> tuple[datetime, bytes]:
    try:
        mode = stat.S_IMODE(path.stat().st_mode)
        if mode & 0o077:
            raise InputError(f"the key file may be read by others (mode {mode:04o}); "
                             f"chmod 600 it, and make a new key if others could read it",
                             path=str(path), field="key")
        doc = json.loads(path.read_text())
        secret = bytes.fromhex(doc["secret"])
        created = datetime.fromisoformat(doc["created"])
    except FileNotFoundError:
        raise InputError(f"no key {path.stem!r} ('key list' shows the keys)", path=str(path),
                         field="key") from None
    except (OSError, ValueError, KeyError, TypeError):
        raise InputError("not a gcs-planner key file", path=str(path), field="key") from None
    if len(secret) != KEY_BYTES:
        raise InputError("not a gcs-planner key file", path=str(path), field="key")
    return created, secret


def load_key(name: str, *, folder: Path | None = None) -> SigningKey:
    """Key ``name``; InputError (exit 2, nothing sent) if it is missing, unreadable, or
    readable by others."""
    _, secret = _read(_path(name, folder))
    return SigningKey(name, secret)


def list_keys(*, folder: Path | None = None) -> list[KeyInfo]:
    """Every key in the folder, by name; files that are not keys are left out."""
    folder = keys_folder() if folder is None else folder
    found = []
    for path in sorted(folder.glob(f"*{_SUFFIX}")) if folder.is_dir() else []:
        try:
            created, secret = _read(path)
        except InputError:
            continue
        found.append(KeyInfo(path.stem, created, fingerprint(secret), path))
    return found


def remove_key(name: str, *, folder: Path | None = None) -> Path:
    """Delete key ``name``; InputError if there is none. A vehicle set up with it keeps
    it until ``signing remove``."""
    path = _path(name, folder)
    try:
        path.unlink()
    except FileNotFoundError:
        raise InputError(f"no key {name!r} ('key list' shows the keys)", path=str(path),
                         field="name") from None
    except OSError as err:
        raise InputError(f"cannot remove the key: {err.strerror or err}", path=str(path),
                         field="name") from None
    return path


def timestamp_now(unix_s: float | None = None) -> int:
    """Now as a signing timestamp: 10 us units since 2015-01-01 (never negative)."""
    now = time.time() if unix_s is None else unix_s
    return max(0, int((now - SIGNING_EPOCH_S) * 100_000))


def timestamp_path() -> Path:
    """``$XDG_STATE_HOME/gcs-planner/signing-timestamp`` (default ``~/.local/state``)."""
    return (_base("XDG_STATE_HOME", (".local", "state"), "signing timestamp")
            / "gcs-planner" / "signing-timestamp")


def _saved() -> int:
    try:
        return int(timestamp_path().read_text().strip())
    except (OSError, ValueError):
        return -1


def initial_timestamp(unix_s: float | None = None) -> int:
    """Where a link's signing starts: max(now, the last saved + 1), so a clock set back
    between two runs never makes the vehicle drop our packets as replays."""
    return max(timestamp_now(unix_s), _saved() + 1)


def save_timestamp(timestamp: int) -> None:
    """Keep ``timestamp`` (the last one a link used) unless a higher one is kept already;
    written atomically. A failure is not fatal: the clock still moves forward."""
    path = timestamp_path()
    if timestamp <= _saved():
        return
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        tmp.write_text(f"{timestamp}\n")
        os.replace(tmp, path)
    except OSError:
        tmp.unlink(missing_ok=True)
