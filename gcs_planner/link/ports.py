"""Connection strings: check the forms we accept, open them, and find free loopback ports."""

from __future__ import annotations

import errno
import os
import socket
import stat
from typing import Any

from gcs_planner.errors import InputError
from gcs_planner.link.mav import mavutil

__all__ = ["ACCEPTED_FORMS", "check_connection", "free_udp_port", "open_connection"]

_NETWORK = ("udpin:", "udpout:", "udp:", "tcpin:", "tcp:")
_LISTEN = {"udpin:": socket.SOCK_DGRAM, "udp:": socket.SOCK_DGRAM, "tcpin:": socket.SOCK_STREAM}
_SOCK_TYPE = {"udpout:": socket.SOCK_DGRAM, "tcp:": socket.SOCK_STREAM, **_LISTEN}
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
    _check_network(connection, field)
    try:
        return mavutil.mavlink_connection(connection, **options)
    except ImportError:
        raise InputError(f"cannot open connection {connection!r}: serial links need pyserial "
                         "(pip install 'gcs-planner[serial]')", field=field) from None
    except (OSError, OverflowError, ValueError) as err:  # gaierror and serial errors are OSErrors
        raise InputError(f"cannot open connection {connection!r}: {err}",
                         field=field) from None


def _split(connection: str) -> tuple[str, str, int] | None:
    """(scheme, host, port) of a network connection string already checked; None for serial."""
    scheme = next((s for s in _NETWORK if connection.startswith(s)), None)
    if scheme is None:
        return None
    host, _, port = connection.removeprefix(scheme).rpartition(":")
    return scheme, host, int(port)


def _check_network(connection: str, field: str) -> None:
    """Resolve the host, and for a listening form see that nobody listens on the port yet.

    Done before mavutil opens it: mavutil resolves a sending host only when it first sends
    (an unknown host then looks like a silent vehicle), and sets SO_REUSEADDR on the sockets
    it binds, so a second listener on a UDP port in use starts without a word and the two
    share (or steal) the vehicle's packets.
    """
    parts = _split(connection)
    if parts is None:
        return
    scheme, host, port = parts
    kind = _SOCK_TYPE[scheme]
    try:
        family, _, _, _, address = socket.getaddrinfo(host or None, port, socket.AF_INET, kind,
                                                      flags=socket.AI_PASSIVE)[0]
    except (socket.gaierror, UnicodeError) as err:
        reason = err.strerror if isinstance(err, socket.gaierror) and err.strerror else err
        raise InputError(f"cannot open connection {connection!r}: cannot resolve host "
                         f"{host!r}: {reason}", field=field) from None
    if scheme in _LISTEN:
        _check_port_free(connection, family, kind, address, port, field)


def _check_port_free(connection: str, family: int, kind: int, address: Any, port: int,
                     field: str) -> None:
    """Bind a probe socket where the listener will bind: EADDRINUSE means someone is there.

    UDP is probed without SO_REUSEADDR (with it Linux lets the two share the port); TCP with
    it, as mavutil binds, so connections still in TIME_WAIT do not count as in use.
    """
    with socket.socket(family, kind) as probe:
        if kind == socket.SOCK_STREAM:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(address)
            if kind == socket.SOCK_STREAM:
                probe.listen(1)
        except OSError as err:
            if err.errno == errno.EADDRINUSE:
                raise InputError(f"{connection}: port {port} already in use",
                                 field=field) from None
            raise InputError(f"cannot open connection {connection!r}: {err}",
                             field=field) from None
