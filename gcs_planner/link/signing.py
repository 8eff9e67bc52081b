"""MAVLink 2 signing on a link: signing a pymavlink parser, its counts, why a vehicle stays
silent, and the SETUP_SIGNING exchange that gives a vehicle our key (or takes it away).

A signed link signs every packet it sends (SHA-256 over the key, the packet and a 48-bit
timestamp, truncated to 6 bytes; pymavlink's code) and accepts only packets signed with its
key whose timestamp moved forward per stream (link id, system, component), as ArduPilot
does; unsigned RADIO_STATUS/RADIO pass, as a SiK radio cannot sign. Everything else is
dropped and counted (``SigningStats``). While setting a vehicle up (``accept_unsigned``) the
link signs but still hears the vehicle that has no key yet.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from gcs_planner.link.control import ControlState
from gcs_planner.link.mav import GCS, Message, Peer, carries_signature, mavlink
from gcs_planner.link.signing_keys import KEY_BYTES, SigningKey
from gcs_planner.link.transfer import Machine, Timeouts

if TYPE_CHECKING:
    from gcs_planner.link.connection import VehicleLink

__all__ = ["LinkSigning", "SigningStats", "enable_signing", "signing_stats", "next_link_id",
           "UNSIGNED_ALLOWED", "SetupSigningMachine", "signing_diagnosis", "SetupReport",
           "setup_vehicle"]

UNSIGNED_ALLOWED = frozenset({mavlink.MAVLINK_MSG_ID_RADIO_STATUS, mavlink.MAVLINK_MSG_ID_RADIO})
"""Unsigned packets a signed link still accepts: a telemetry radio's own reports (ArduPilot's
``accept_unsigned_callback`` list)."""
_LINK_IDS = itertools.count(1)


def next_link_id() -> int:
    """A link id for the next connection of this process (1..255, then round again): each
    connection its own stream in the vehicle's replay check."""
    return (next(_LINK_IDS) - 1) % 255 + 1


@dataclass(frozen=True, slots=True)
class LinkSigning:
    """How a link signs: with ``key``; ``accept_unsigned`` also hears unsigned (and wrongly
    signed) packets, for ``signing setup``/``remove`` only."""

    key: SigningKey
    accept_unsigned: bool = False


@dataclass(frozen=True, slots=True)
class SigningStats:
    """What a link's signing did to what it received (pymavlink's counters).

    ``good``: packets whose signature we verified; ``bad_signature``: signed packets that
    failed (another key, or a replayed or old timestamp); ``unsigned_dropped``: unsigned
    packets dropped; ``signed_seen``: packets that carried a signature at all (counted
    whether or not we sign, so an unsigned link sees that the vehicle signs).
    """

    signing: bool
    good: int = 0
    bad_signature: int = 0
    unsigned_dropped: int = 0
    signed_seen: int = 0


def _allow(accept_unsigned: bool) -> Callable[[object, int], bool]:
    def allow(_mav: object, msg_id: int) -> bool:
        return accept_unsigned or msg_id in UNSIGNED_ALLOWED

    return allow


def enable_signing(mav: object, signing: LinkSigning, *, timestamp: int, link_id: int) -> None:
    """Sign everything ``mav`` (a pymavlink ``MAVLink`` parser/packer) sends from
    ``timestamp`` (10 us since 2015) as ``link_id``, and check what it parses."""
    if len(signing.key.secret) != KEY_BYTES:
        raise ValueError(f"a signing key is {KEY_BYTES} bytes")
    state = mav.signing  # type: ignore[attr-defined]
    state.secret_key = signing.key.secret
    state.sign_outgoing = True
    state.allow_unsigned_callback = _allow(signing.accept_unsigned)
    state.link_id = link_id
    state.timestamp = timestamp


def signing_stats(mav: object) -> SigningStats:
    """The counts of ``mav``'s signing so far (``SigningStats``)."""
    state = getattr(mav, "signing", None)
    if state is None:  # a stand-in parser without pymavlink's signing state
        return SigningStats(signing=False)
    # reject_count holds the unsigned and the wrongly signed packets the callback refused
    unsigned = max(0, state.reject_count - state.badsig_count)
    return SigningStats(signing=state.secret_key is not None, good=state.goodsig_count,
                        bad_signature=state.badsig_count, unsigned_dropped=unsigned,
                        signed_seen=state.sig_count)


def signing_diagnosis(stats: SigningStats, *, heard_signed: bool, heard_vehicle: bool
                      ) -> str | None:
    """Why a vehicle that sends HEARTBEATs answers nothing we send, when signing explains it;
    None when it does not. ``heard_signed``: a vehicle HEARTBEAT arrived signed;
    ``heard_vehicle``: one arrived at all."""
    if not stats.signing and (heard_signed or stats.signed_seen):
        return ("signing: the vehicle signs its packets (MAVLink 2 signing) and we sent "
                "unsigned ones, which it most likely ignores; give --sign KEY with the key "
                "it was set up with")
    if stats.signing and stats.bad_signature and not stats.good:
        return (f"signing: {stats.bad_signature} packets arrived signed with a key we cannot "
                "verify: --sign names another key than the vehicle's (or replays its "
                "packets); 'signing setup' over USB gives it ours")
    if stats.signing and stats.unsigned_dropped and not stats.good and not heard_vehicle:
        return (f"signing: {stats.unsigned_dropped} unsigned packets dropped: the vehicle has "
                "no signing key ('signing setup --key KEY' over USB), or leave out --sign")
    return None


class SetupSigningMachine(Machine[ControlState, int]):
    """SETUP_SIGNING, re-sent every ``ack_s`` until the vehicle answers as asked: with a
    packet signed with our key (``secret`` set), or, removing (all-zero ``secret``), with an
    unsigned HEARTBEAT. SETUP_SIGNING has no ACK: the vehicle's next packets are the answer.
    The outcome is the number of SETUP_SIGNING sent."""

    stage = "signing"

    def __init__(self, vehicle: Peer, secret: bytes, initial_timestamp: int, *,
                 timeouts: Timeouts | None = None, me: Peer = GCS) -> None:
        super().__init__(vehicle, ControlState.WAITING, timeouts=timeouts, me=me)
        if len(secret) != KEY_BYTES:
            raise ValueError(f"a signing key is {KEY_BYTES} bytes")
        self.secret, self.timestamp = secret, initial_timestamp
        self.removing = not any(secret)

    def _request(self) -> Message:
        return mavlink.MAVLink_setup_signing_message(
            self.vehicle.system, self.vehicle.component, list(self.secret),
            0 if self.removing else self.timestamp)

    def _no_answer(self) -> str:
        if self.removing:
            return (f"the vehicle still signs after {self._tries} SETUP_SIGNING: it ignores "
                    "them on this link (connect over USB, or --key with its key)")
        return (f"no packet signed with our key after {self._tries} SETUP_SIGNING: the "
                "vehicle ignores them on this link (connect over USB) or has no signing")

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        if self._tries == 0:
            return []
        if self.removing:
            if msg.get_type() == "HEARTBEAT" and not carries_signature(msg):
                self._finish(self._tries)
        elif msg.get_signed():
            self._finish(self._tries)
        return []


@dataclass(frozen=True, slots=True)
class SetupReport:
    """What ``signing setup``/``remove`` did: SETUP_SIGNING sent, the timestamp given, and
    whether signed traffic then worked both ways (a command answered under strict
    checking); ``stats`` the link's counts at the end."""

    sends: int
    timestamp: int
    verified: bool
    stats: SigningStats


def setup_vehicle(link: VehicleLink, key: SigningKey | None, *,
                  timeouts: Timeouts | None = None) -> SetupReport:
    """Give ``link``'s vehicle ``key`` (None: take its key away, an all-zero one) with
    SETUP_SIGNING until it answers as asked; then, setting up, check that signed traffic
    works: the link stops hearing unsigned packets and a MAV_CMD_REQUEST_MESSAGE must be
    answered. Raises TransferError (stage ``signing``) when the vehicle does not answer."""
    mav = link.conn.mav
    timestamp = int(mav.signing.timestamp) if key is not None else 0
    secret = key.secret if key is not None else bytes(KEY_BYTES)
    t = timeouts if timeouts is not None else Timeouts(ack_s=1.0, retries=8)
    machine = SetupSigningMachine(link.require_vehicle().peer, secret, timestamp,
                                  timeouts=t, me=link.me)
    sends = link.run(machine, wait_s=t.ack_s * (t.retries + 2)).result()
    verified = False
    if key is not None:
        # strict from here: only packets signed with the key count as the answer
        mav.signing.allow_unsigned_callback = _allow(False)
        link.command(mavlink.MAV_CMD_REQUEST_MESSAGE,
                     float(mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION))
        verified = True
    return SetupReport(sends, timestamp, verified, signing_stats(mav))
