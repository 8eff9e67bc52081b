"""Where the ArduPilot SITL binaries are, and claiming a free SITL instance number.

The folder comes from the caller (the plugin's ``--sitl-dir``), else the ``GCS_PLANNER_SITL``
environment variable, else ``../shared/sitl`` beside the checkout gcs_planner runs from. A
fresh clone has none of them: ``find_sitl`` then raises ``SitlUnavailable`` saying where it
looked, which the plugin reports as a skip.
"""

from __future__ import annotations

import contextlib
import os
import random
import socket
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import gcs_planner
from gcs_planner.errors import GcsPlannerError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock files, the port check remains
    fcntl = None  # type: ignore[assignment]

__all__ = ["ENV_VAR", "MAX_INSTANCE", "SitlFiles", "SitlUnavailable", "claim_instance",
           "default_sitl_dir", "find_sitl", "serial0_port"]

ENV_VAR = "GCS_PLANNER_SITL"
MAX_INSTANCE = 90  # TCP 5760..6663: clear of the ephemeral range and of common services


class SitlUnavailable(GcsPlannerError):
    """The SITL binary or its defaults file is not where it was looked for (``path``)."""

    def __init__(self, message: str, *, path: Path) -> None:
        self.path = path
        super().__init__(message)


@dataclass(frozen=True, slots=True)
class SitlFiles:
    """One airframe's SITL binary and the parameter defaults it boots with."""

    binary: Path
    defaults: Path


def default_sitl_dir() -> Path:
    """``$GCS_PLANNER_SITL``, else ``../shared/sitl`` beside this checkout."""
    env = os.environ.get(ENV_VAR)
    if env:
        return Path(env)
    return Path(gcs_planner.__file__).resolve().parents[1].parent / "shared" / "sitl"


def find_sitl(sitl_dir: str | os.PathLike[str] | None = None, *, binary: str = "arducopter",
              defaults: str = "copter.parm") -> SitlFiles:
    """The SITL ``binary`` and ``defaults`` in ``sitl_dir`` (None: ``default_sitl_dir()``).

    Raises
    ------
    SitlUnavailable
        Naming the missing file and how to point at another folder.
    """
    folder = Path(sitl_dir) if sitl_dir is not None else default_sitl_dir()
    files = SitlFiles(folder / binary, folder / defaults)
    for path in (files.binary, files.defaults):
        if not path.is_file():
            raise SitlUnavailable(f"ArduPilot SITL not available: {path} is missing (give "
                                  f"--sitl-dir DIR or set {ENV_VAR}; ../shared/sitl is "
                                  "outside the repository)", path=path)
    return files


def serial0_port(instance: int) -> int:
    """SERIAL0 (MAVLink, the one that waits for a client) of instance ``instance``."""
    return 5760 + 10 * instance


def _tcp_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


@contextlib.contextmanager
def claim_instance(instance: int | None) -> Iterator[int]:
    """Hold an instance number for the duration: its TCP ports were free when claimed.

    A lock file per instance (flock, released when the process dies) keeps parallel tests
    and pytest-xdist workers on this machine apart; the port check covers SITLs started
    by other means. RuntimeError when none is free.
    """
    candidates = ([instance] if instance is not None else
                  [(random.randrange(MAX_INSTANCE) + k) % MAX_INSTANCE
                   for k in range(MAX_INSTANCE)])
    lock_dir = Path(tempfile.gettempdir())
    for n in candidates:
        lock = open(lock_dir / f"gcs-planner-sitl-{n}.lock", "w")  # noqa: SIM115
        try:
            if fcntl is not None:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        try:
            if all(_tcp_free(serial0_port(n) + k) for k in range(4)):
                yield n
                return
        finally:
            lock.close()  # releases the flock
    what = f"instance {instance}" if instance is not None else f"any instance 0-{MAX_INSTANCE - 1}"
    raise RuntimeError(f"no free SITL {what}: claimed by another test, or TCP ports "
                       "5760+10N..5763+10N in use")
