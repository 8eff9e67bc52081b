"""MAVLink 2 signing as the CLI uses it: the keys (new, imported from a MAVProxy passphrase,
listed, removed) and giving a vehicle a key or taking it away (``signing setup``/``remove``).

SETUP_SIGNING carries the key in clear, so it is sent only over the vehicle's USB or serial
port (SITL's SERIAL0, ``tcp:127.0.0.1:5760+10N``, is that port: ArduPilot treats channel 0 as
USB and accepts unsigned packets there), unless ``force``. Key bytes never leave this module
but to the link; every result names a key by its name and fingerprint.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from gcs_planner.errors import InputError
from gcs_planner.link.signing_keys import (
    KeyInfo,
    import_key,
    keys_folder,
    list_keys,
    load_key,
    new_key,
    passphrase_key,
    remove_key,
)

if TYPE_CHECKING:
    from gcs_planner.app.vehicle import Connection
    from gcs_planner.link import Vehicle
    from gcs_planner.link.signing import SetupReport

__all__ = ["KeyInfo", "new_key", "import_passphrase", "list_keys", "remove_key",
           "keys_folder", "load_key", "is_usb_link", "Signed", "setup_signing",
           "remove_signing"]

SITL_SERIAL0 = 5760
_LOCAL = ("127.0.0.1", "localhost", "::1")


def import_passphrase(name: str, passphrase: str) -> KeyInfo:
    """Save MAVProxy's key for ``passphrase`` (``passphrase_key``) as ``name``."""
    return import_key(name, passphrase_key(passphrase))


def is_usb_link(url: str) -> bool:
    """True for a serial device (USB or a wire) and for SITL's SERIAL0 on this machine
    (``tcp:127.0.0.1:PORT`` with PORT = 5760 + 10 N): the links on which SETUP_SIGNING's key
    in clear reaches no one else and ArduPilot accepts unsigned packets."""
    if not url.startswith(("udpin:", "udpout:", "udp:", "tcpin:", "tcp:")):
        return True
    if not url.startswith("tcp:"):
        return False
    host, _, port = url.removeprefix("tcp:").rpartition(":")
    return (host in _LOCAL and port.isdigit() and int(port) >= SITL_SERIAL0
            and (int(port) - SITL_SERIAL0) % 10 == 0)


def _check_link(url: str, force: bool, what: str) -> None:
    if force or is_usb_link(url):
        return
    raise InputError(f"{url} is not the vehicle's USB/serial port: {what} sends the key in "
                     "clear (anyone on this link learns it), and ArduPilot accepts unsigned "
                     "packets only on USB (SITL: SERIAL0, tcp:127.0.0.1:5760+10N); connect "
                     "there, or --force; nothing was sent", field="--connect")


@dataclass(frozen=True, slots=True)
class Signed:
    """A vehicle given a key (``key`` set) or freed of its key (``key`` None)."""

    vehicle: Vehicle
    key: KeyInfo | None
    report: SetupReport


def _info(name: str) -> KeyInfo:
    return next(k for k in list_keys() if k.name == name)


def setup_signing(connection: Connection, key_name: str, *, force: bool = False,
                  on_vehicle: Callable[[Vehicle], None] | None = None) -> Signed:
    """Give the vehicle key ``key_name``: SETUP_SIGNING (its system and component, the key,
    our next timestamp), re-sent until the vehicle answers signed with it, then a command
    answered under strict checking. InputError (nothing sent) for a link that is not USB
    unless ``force``, or a key that cannot be read; TransferError when it never answers."""
    from gcs_planner.app.vehicle import open_vehicle
    from gcs_planner.link.signing import LinkSigning, setup_vehicle

    _check_link(connection.url, force, "SETUP_SIGNING")
    key = load_key(key_name)
    signing = LinkSigning(key, accept_unsigned=True)
    with open_vehicle(connection, on_vehicle=on_vehicle, signing=signing) as link:
        report = setup_vehicle(link, key, timeouts=_timeouts(connection))
        return Signed(link.require_vehicle(), _info(key_name), report)


def remove_signing(connection: Connection, key_name: str | None = None, *,
                   force: bool = False,
                   on_vehicle: Callable[[Vehicle], None] | None = None) -> Signed:
    """Take the vehicle's key away (SETUP_SIGNING with an all-zero key and timestamp) until
    its HEARTBEATs arrive unsigned. ``key_name`` signs our packets (needed on a link that is
    not USB, with ``force``); without it they go unsigned, which USB accepts."""
    from gcs_planner.app.vehicle import open_vehicle
    from gcs_planner.link.signing import LinkSigning, setup_vehicle

    _check_link(connection.url, force, "SETUP_SIGNING")
    signing = None if key_name is None else LinkSigning(load_key(key_name),
                                                         accept_unsigned=True)
    with open_vehicle(connection, on_vehicle=on_vehicle, signing=signing) as link:
        report = setup_vehicle(link, None, timeouts=_timeouts(connection))
        return Signed(link.require_vehicle(), None, report)


def _timeouts(connection: Connection) -> Any:
    from gcs_planner.link import Timeouts

    return Timeouts(ack_s=1.0, retries=max(3, int(connection.transfer_s)))
