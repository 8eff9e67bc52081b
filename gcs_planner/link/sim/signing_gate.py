"""MAVLink 2 signing in the simulated vehicle, as ArduPilot enforces it (``GCS_Signing.cpp``
and the C library's ``mavlink_signature_check``), so every signed command can be tested
without SITL.

- No key (or an all-zero key with a zero timestamp): no checks, nothing signed.
- With a key, every packet that comes in is checked: its signature (SHA-256 over the key and
  the packet, truncated to 6 bytes) first, then its 48-bit timestamp per stream (link id,
  system, component): a known stream must move forward (a replay is dropped), a new one may
  be at most one minute behind the vehicle's own timestamp. The vehicle's timestamp moves
  to the newest one accepted, and to GPS time while it has a fix.
- A packet that fails (unsigned, another key, replayed, too old) is dropped, except on a port
  marked USB (ArduPilot's channel 0, SITL's SERIAL0: ``accept_unsigned_callback``) and
  RADIO_STATUS/RADIO on any port (a SiK radio cannot sign). Dropped packets are counted.
- SETUP_SIGNING (once it has passed the check above: on USB always, elsewhere while the
  vehicle has no key or signed with the current key) stores the key and its timestamp plus
  one minute (``load_signing_key``), refused while armed; all zero clears signing. Measured
  on ArduCopter SITL (May 2025): an unsigned SETUP_SIGNING on SERIAL1 gives a keyless
  vehicle the key, an unsigned one there is ignored once it has one, and while armed it
  answers "ERROR: Won't setup signing when armed" and keeps its key.
- While signing is on, every packet the vehicle sends is signed, on every port.
"""

from __future__ import annotations

import hashlib
import logging
import time
from collections.abc import Callable, Collection
from dataclasses import dataclass
from typing import Any

from gcs_planner.link.mav import Message, carries_signature, mavlink
from gcs_planner.link.signing import UNSIGNED_ALLOWED
from gcs_planner.link.signing_keys import KEY_BYTES, fingerprint, timestamp_now

__all__ = ["SigningGate", "GateStats", "ONE_MINUTE", "MAX_STREAMS", "check_key"]

logger = logging.getLogger(__name__)

ONE_MINUTE = 60 * 100_000
"""One minute in signing timestamp units (10 us): how far behind the vehicle's timestamp a
new stream may start, and what ArduPilot adds to a stored timestamp when loading it."""
MAX_STREAMS = 16
"""MAVLINK_MAX_SIGNING_STREAMS: streams beyond it are refused."""
_SIGNATURE = 13  # link id (1) + timestamp (6) + signature (6)


def check_key(key: bytes | None, what: str = "signing_key") -> None:
    """ValueError unless ``key`` is None or 32 bytes."""
    if key is not None and (not isinstance(key, bytes) or len(key) != KEY_BYTES):
        raise ValueError(f"{what} must be {KEY_BYTES} bytes")


@dataclass(frozen=True, slots=True)
class GateStats:
    """What the gate did so far. ``good``: signed with the key and fresh; ``unsigned``,
    ``bad_signature`` (another key), ``replayed`` (a timestamp not above its stream's last)
    and ``too_old`` (a new stream over a minute behind, or one stream too many): dropped;
    ``usb_passed``: packets that failed but came in on a USB port, which lets them through;
    ``setups``: SETUP_SIGNING accepted, ``setups_refused`` (armed)."""

    signing: bool
    fingerprint: str | None
    good: int = 0
    unsigned: int = 0
    bad_signature: int = 0
    replayed: int = 0
    too_old: int = 0
    usb_passed: int = 0
    setups: int = 0
    setups_refused: int = 0

    @property
    def dropped(self) -> int:
        return self.unsigned + self.bad_signature + self.replayed + self.too_old

    def line(self) -> str:
        """The counts in one line (``sim`` prints it when it stops)."""
        state = f"key {self.fingerprint}" if self.signing else "off"
        return (f"signing {state}: {self.good} good, {self.dropped} dropped ({self.unsigned} "
                f"unsigned, {self.bad_signature} bad signature, {self.replayed} replayed, "
                f"{self.too_old} too old), {self.usb_passed} let through on USB, "
                f"{self.setups} SETUP_SIGNING accepted, {self.setups_refused} refused")


class SigningGate:
    """The signing state of one simulated vehicle, shared by all its ports (ArduPilot keeps
    one key, one timestamp and one stream table for every channel).

    ``key``: the key the vehicle boots with (None: none); ``usb``: the port indexes that
    accept what fails the checks; ``gps_time``: the wall clock (Unix seconds) the vehicle's
    timestamp follows while it has a GPS fix, None when it never has one.
    """

    def __init__(self, key: bytes | None = None, *, usb: Collection[int] = (0,),
                 gps_time: Callable[[], float] | None = time.time) -> None:
        check_key(key, "key")
        self.usb = frozenset(usb)
        self.gps_time = gps_time
        self.key: bytes | None = None
        self.timestamp = 0
        self.link_id = 0
        self.streams: dict[tuple[int, int, int], int] = {}
        self._counts = dict.fromkeys(("good", "unsigned", "bad_signature", "replayed",
                                      "too_old", "usb_passed", "setups", "setups_refused"), 0)
        if key is not None:  # booting with a stored key: ArduPilot's stored timestamp + 1 min
            self._load(key, timestamp_now() if gps_time is None else 0)

    @property
    def active(self) -> bool:
        return self.key is not None

    def stats(self) -> GateStats:
        key = self.key
        return GateStats(key is not None, None if key is None else fingerprint(key),
                         **self._counts)

    def _count(self, what: str) -> None:
        self._counts[what] += 1

    def _load(self, key: bytes, timestamp: int, link_id: int = 0) -> None:
        if timestamp == 0 and not any(key):
            self.key = None  # ArduPilot: an all-zero key and timestamp disable signing
            logger.info("signing cleared")
        else:
            self.key = key
            self.timestamp = timestamp + ONE_MINUTE
            self.link_id = link_id
            logger.info("signing with key %s", fingerprint(key))
        self._tick()

    def _tick(self) -> None:
        """GPS time moves the vehicle's timestamp forward (``update_signing_timestamp``)."""
        if self.key is not None and self.gps_time is not None:
            self.timestamp = max(self.timestamp, timestamp_now(self.gps_time()))

    # --- in --------------------------------------------------------------------------------
    def accept(self, msg: Message, port: int) -> bool:
        """True when ``msg`` (in on ``port``) goes on to the vehicle; False: dropped."""
        if self.key is None:
            return True
        self._tick()
        failed = self._failure(msg)
        if failed is None:
            self._count("good")
            return True
        if port in self.usb:
            self._count("usb_passed")
            return True
        if msg.get_msgId() in UNSIGNED_ALLOWED:
            return True
        self._count(failed)
        logger.debug("dropped %s from %d/%d on port %d: %s", msg.get_type(),
                     msg.get_srcSystem(), msg.get_srcComponent(), port, failed)
        return False

    def _failure(self, msg: Message) -> str | None:
        """Why ``msg`` fails the check (a counter's name), None when it passes; a passing
        packet advances its stream and the vehicle's timestamp."""
        assert self.key is not None
        buf = bytes(msg.get_msgbuf())
        if not carries_signature(msg) or len(buf) < _SIGNATURE + 12:
            return "unsigned"
        if hashlib.sha256(self.key + buf[:-6]).digest()[:6] != buf[-6:]:
            return "bad_signature"
        link_id = buf[-_SIGNATURE]
        stamp = int.from_bytes(buf[-12:-6], "little")
        stream = (link_id, msg.get_srcSystem(), msg.get_srcComponent())
        last = self.streams.get(stream)
        if last is None:
            if len(self.streams) >= MAX_STREAMS or stamp + ONE_MINUTE < self.timestamp:
                return "too_old"
        elif stamp <= last:
            return "replayed"
        self.streams[stream] = stamp
        self.timestamp = max(self.timestamp, stamp)
        return None

    def setup(self, msg: Message, port: int, *, armed: bool) -> list[Message]:
        """Handle SETUP_SIGNING (already through ``accept``): store its key, or refuse while
        armed with ArduPilot's STATUSTEXT (ArduCopter SITL, May 2025: severity WARNING, the
        key kept). Returns what the vehicle sends in answer."""
        if armed:
            self._count("setups_refused")
            return [mavlink.MAVLink_statustext_message(
                mavlink.MAV_SEVERITY_WARNING, b"ERROR: Won't setup signing when armed")]
        self._count("setups")
        self._load(bytes(msg.secret_key), int(msg.initial_timestamp), link_id=port)
        return []

    # --- out -------------------------------------------------------------------------------
    def send(self, conn: Any, msg: Message) -> None:
        """Send the vehicle's own ``msg`` on ``conn`` (a mavutil connection), signed while
        signing is on. The key sits in the connection's packer only while packing, so its
        parser keeps handing every packet to ``accept``."""
        if self.key is None:
            conn.mav.send(msg)
            return
        state = conn.mav.signing
        state.secret_key, state.sign_outgoing = self.key, True
        state.link_id, state.timestamp = self.link_id, self.timestamp
        try:
            conn.mav.send(msg)
        finally:
            self.timestamp = max(self.timestamp, int(state.timestamp))
            state.secret_key, state.sign_outgoing = None, False
