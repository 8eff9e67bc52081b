"""A signed link against pymavlink's own signing code (the independent check MAVProxy uses),
what it drops and counts, the SETUP_SIGNING machine, and why a vehicle stays silent (issue 26
points 2 to 4)."""

from __future__ import annotations

import hashlib
from types import SimpleNamespace

import pytest

from gcs_planner.link.mav import Peer, carries_signature, mavlink, mavutil
from gcs_planner.link.signing import (
    LinkSigning,
    SetupSigningMachine,
    SigningStats,
    enable_signing,
    signing_diagnosis,
    signing_stats,
)
from gcs_planner.link.signing_keys import SigningKey, passphrase_key, timestamp_now
from gcs_planner.link.transfer import Timeouts, TransferError

PASSPHRASE = "the quick brown fox"
VEHICLE = Peer(1, 1)
GCS_PEER = Peer(255, 190)


def _ours(secret: bytes, *, me: Peer = GCS_PEER, accept_unsigned: bool = False,
          timestamp: int | None = None, link_id: int = 7) -> object:
    mav = mavlink.MAVLink(None, srcSystem=me.system, srcComponent=me.component)
    mav.robust_parsing = True
    enable_signing(mav, LinkSigning(SigningKey("k", secret), accept_unsigned=accept_unsigned),
                   timestamp=timestamp_now() if timestamp is None else timestamp,
                   link_id=link_id)
    return mav


def _pymavlink(secret: bytes | None, me: Peer = VEHICLE) -> object:
    """A parser signed by pymavlink's own ``mavfile.setup_signing`` (as MAVProxy calls it)."""
    mav = mavlink.MAVLink(None, srcSystem=me.system, srcComponent=me.component)
    mav.robust_parsing = True
    if secret is not None:
        mavutil.mavfile.setup_signing(SimpleNamespace(mav=mav), secret, sign_outgoing=True)
    return mav


def _heartbeat() -> object:
    return mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_QUADROTOR,
                                             mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 3, 3)


def _parse(mav: object, data: bytes) -> list:
    return mav.parse_buffer(data) or []  # type: ignore[attr-defined]


def test_a_key_from_a_passphrase_signs_packets_pymavlink_accepts_with_that_passphrase():
    ours = _ours(passphrase_key(PASSPHRASE))
    theirs = _pymavlink(hashlib.sha256(PASSPHRASE.encode("ascii")).digest())
    data = _heartbeat().pack(ours)
    (got,) = _parse(theirs, data)
    assert got.get_type() == "HEARTBEAT" and got.get_signed() and got.get_link_id() == 7
    assert theirs.signing.goodsig_count == 1 and theirs.signing.badsig_count == 0


def test_packets_pymavlink_signs_with_the_passphrase_are_accepted_by_our_key():
    ours = _ours(passphrase_key(PASSPHRASE))
    theirs = _pymavlink(hashlib.sha256(PASSPHRASE.encode("ascii")).digest())
    (got,) = _parse(ours, _heartbeat().pack(theirs))
    assert got.get_type() == "HEARTBEAT" and got.get_signed() and carries_signature(got)
    assert signing_stats(ours) == SigningStats(signing=True, good=1, signed_seen=1)


def test_another_passphrase_is_dropped_and_counted_as_a_bad_signature():
    ours = _ours(passphrase_key(PASSPHRASE))
    theirs = _pymavlink(passphrase_key("another one"))
    (got,) = _parse(ours, _heartbeat().pack(theirs))
    assert got.get_type() == "BAD_DATA" and "signature" in got.reason
    assert signing_stats(ours) == SigningStats(signing=True, bad_signature=1, signed_seen=1)


def test_unsigned_packets_are_dropped_and_counted_but_radio_status_passes():
    ours = _ours(passphrase_key(PASSPHRASE))
    theirs = _pymavlink(None)
    (beat,) = _parse(ours, _heartbeat().pack(theirs))
    radio = mavlink.MAVLink_radio_status_message(200, 190, 50, 40, 30, 0, 0)
    (status,) = _parse(ours, radio.pack(theirs))
    assert beat.get_type() == "BAD_DATA" and status.get_type() == "RADIO_STATUS"
    assert signing_stats(ours).unsigned_dropped == 1


def test_accept_unsigned_still_hears_a_vehicle_without_a_key_for_setup():
    ours = _ours(passphrase_key(PASSPHRASE), accept_unsigned=True)
    (beat,) = _parse(ours, _heartbeat().pack(_pymavlink(None)))
    assert beat.get_type() == "HEARTBEAT" and not beat.get_signed()


def test_a_replayed_signed_packet_is_dropped():
    secret = passphrase_key(PASSPHRASE)
    ours, theirs = _ours(secret), _pymavlink(secret)
    data = _heartbeat().pack(theirs)
    assert _parse(ours, data)[0].get_type() == "HEARTBEAT"
    assert _parse(ours, data)[0].get_type() == "BAD_DATA"  # same timestamp on the same stream
    assert signing_stats(ours).bad_signature == 1


def test_an_unsigned_link_still_sees_that_the_vehicle_signs():
    plain = _pymavlink(None, Peer(255, 190))
    (got,) = _parse(plain, _heartbeat().pack(_pymavlink(passphrase_key(PASSPHRASE))))
    assert got.get_type() == "HEARTBEAT" and not got.get_signed() and carries_signature(got)
    stats = signing_stats(plain)
    assert stats.signed_seen == 1 and not stats.signing


def _vehicle_says(vehicle_mav: object, gcs_mav: object, msg: object) -> object:
    (got,) = _parse(gcs_mav, msg.pack(vehicle_mav))  # type: ignore[attr-defined]
    return got


def test_setup_signing_is_resent_until_the_vehicle_answers_signed_with_our_key():
    secret = passphrase_key(PASSPHRASE)
    gcs = _ours(secret, accept_unsigned=True)
    machine = SetupSigningMachine(VEHICLE, secret, 12345, timeouts=Timeouts(ack_s=1.0,
                                                                            retries=3))
    (sent,) = machine.start(0.0)
    assert sent.get_type() == "SETUP_SIGNING" and bytes(sent.secret_key) == secret
    assert (sent.target_system, sent.target_component, sent.initial_timestamp) == (1, 1, 12345)
    unsigned = _vehicle_says(_pymavlink(None), gcs, _heartbeat())
    assert machine.on_message(unsigned, 0.5) == [] and not machine.done
    assert [m.get_type() for m in machine.on_tick(1.1)] == ["SETUP_SIGNING"]
    signed = _vehicle_says(_pymavlink(secret), gcs, _heartbeat())
    machine.on_message(signed, 1.5)
    assert machine.done and machine.result() == 2


def test_setup_signing_fails_naming_usb_when_the_vehicle_never_signs():
    machine = SetupSigningMachine(VEHICLE, passphrase_key(PASSPHRASE), 1,
                                  timeouts=Timeouts(ack_s=1.0, retries=2))
    machine.start(0.0)
    for t in (1.0, 2.0, 3.0):
        machine.on_tick(t)
    with pytest.raises(TransferError, match="no packet signed with our key after 3 SETUP_SIGNING"):
        machine.result()


def test_removing_sends_a_zero_key_until_a_heartbeat_arrives_unsigned():
    secret = passphrase_key(PASSPHRASE)
    gcs = _pymavlink(None, Peer(255, 190))
    machine = SetupSigningMachine(VEHICLE, bytes(32), 99)
    (sent,) = machine.start(0.0)
    assert bytes(sent.secret_key) == bytes(32) and sent.initial_timestamp == 0
    machine.on_message(_vehicle_says(_pymavlink(secret), gcs, _heartbeat()), 0.2)
    assert not machine.done
    machine.on_message(_vehicle_says(_pymavlink(None), gcs, _heartbeat()), 0.4)
    assert machine.done and machine.result() == 1


def test_the_diagnosis_names_signing_only_when_signing_explains_the_silence():
    unsigned = SigningStats(signing=False, signed_seen=4)
    assert "give --sign KEY" in signing_diagnosis(unsigned, heard_signed=True,
                                                  heard_vehicle=True)
    wrong = SigningStats(signing=True, bad_signature=9, signed_seen=9)
    assert "another key" in signing_diagnosis(wrong, heard_signed=False, heard_vehicle=False)
    no_key = SigningStats(signing=True, unsigned_dropped=5)
    assert "no signing key" in signing_diagnosis(no_key, heard_signed=False,
                                                 heard_vehicle=False)
    assert signing_diagnosis(SigningStats(signing=False), heard_signed=False,
                             heard_vehicle=True) is None
    good = SigningStats(signing=True, good=3, bad_signature=1, signed_seen=4)
    assert signing_diagnosis(good, heard_signed=True, heard_vehicle=True) is None
