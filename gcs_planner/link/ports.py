"""Connection strings: check the forms we accept, open them, and find free loopback ports."""

from __future__ import annotations

import os
import socket
import stat
from typing import Any

from gcs_planner.errors import InputError
from gcs_planner.link.mav import mavutil

__all__ = ["ACCEPTED_FORMS", "check_connection", "free_udp_port", "open_connection"]

_NETWORK = ("udpin:", "udpout:", "udp:", "tcpin:", "tcp:")
ACCEPTED_FORMS = ("udpin:HOST:PORT, udpout:HOST:PORT, udp:HOST:PORT, tcp:HOST:PORT, "
                  "tcpin:HOST:PORT or an existing serial device path")


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that nothing is bound to right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def check_connection(connection: str, *, field: str = "connect") -> None:
    """Raise InputError unless ``connection`` is one of ``ACCEPTED_FORMS``.

    Checked before mavutil sees it: mavutil treats any unknown string as a serial port (and
    a regular file as a log to replay), and accepts ports it cannot bind or send to.
    """
    scheme = next((s for s in _NETWORK if connection.startswith(s)), None)
    if scheme is None:
        problem = None if _is_device(connection) else f"expected {ACCEPTED_FORMS}"
    else:
        host, sep, port = connection.removeprefix(scheme).partition(":")
        problem = None
        if not sep or ":" in port or not port.isdigit() or not 1 <= int(port) <= 65535:
            problem = f"expected {scheme}HOST:PORT with a port in 1-65535"
        elif not host and scheme in ("udpout:", "tcp:"):
            problem = f"{scheme} needs a host to send to"
    if problem is not None:
        raise InputError(f"cannot open connection {connection!r}: {problem}", field=field)


def _is_device(path: str) -> bool:
    if os.name == "nt" and path.upper().startswith("COM") and path[3:].isdigit():
        return True  # pragma: no cover - Windows serial ports are not paths
    try:
        return stat.S_ISCHR(os.stat(path).st_mode)
    except (OSError, ValueError):  # missing, or not a path at all (NUL bytes)
        return False


def open_connection(connection: str, *, field: str = "connect", **options: Any) -> Any:
    """``mavutil.mavlink_connection(connection, **options)`` after ``check_connection``.

    Raises InputError (one line naming ``connection``) for every way opening can fail:
    a bad form, an unknown host, a port in use, a missing pyserial.
    """
    check_connection(connection, field=field)
    try:
        return mavutil.mavlink_connection(connection, **options)
    except ImportError:
        raise InputError(f"cannot open connection {connection!r}: serial links need pyserial "
                         "(pip install pyserial)", field=field) from None
    except (OSError, OverflowError, ValueError) as err:  # gaierror and serial errors are OSErrors
        raise InputError(f"cannot open connection {connection!r}: {err}",
                         field=field) from None
