"""The simulator's signing gate without sockets: ArduPilot's rules for SETUP_SIGNING (armed,
all zero, the stored timestamp plus a minute), new streams, the radio's unsigned reports, and
the vehicle's own packets signed so that pymavlink verifies them."""

from __future__ import annotations

import hashlib
import io

import pytest

from gcs_planner.link.mav import mavlink
from gcs_planner.link.sim import SimConfig
from gcs_planner.link.sim.signing_gate import MAX_STREAMS, ONE_MINUTE, SigningGate

KEY = hashlib.sha256(b"gate").digest()
T0 = 300_000_000_000  # a signing timestamp (10 us units since 2015), about 2024


def _packer(key: bytes | None, *, link_id: int = 1, timestamp: int = T0, system: int = 255):
    mav = mavlink.MAVLink(None, srcSystem=system, srcComponent=190)
    if key is not None:
        mav.signing.secret_key, mav.signing.sign_outgoing = key, True
        mav.signing.link_id, mav.signing.timestamp = link_id, timestamp
    return mav


def _arrived(msg, mav):
    """``msg`` packed by ``mav`` and decoded as the sim's parser (no key) hands it over."""
    return mavlink.MAVLink(None).decode(bytearray(msg.pack(mav)))


def _heartbeat():
    return mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, 8, 0, 0, 4, 3)


def _setup(key: bytes, timestamp: int):
    return _arrived(mavlink.MAVLink_setup_signing_message(1, 1, list(key), timestamp),
                    _packer(None))


def test_setup_signing_stores_the_key_a_minute_ahead_and_is_refused_while_armed():
    gate = SigningGate(usb=(0,), gps_time=None)
    refused = gate.setup(_setup(KEY, T0), 0, armed=True)
    assert [m.text for m in refused] == ["ERROR: Won't setup signing when armed"]
    assert not gate.active and gate.stats().setups_refused == 1
    assert gate.setup(_setup(KEY, T0), 0, armed=False) == []
    assert gate.key == KEY and gate.timestamp == T0 + ONE_MINUTE
    # a new stream may start a minute behind the vehicle's timestamp, no more
    assert not gate.accept(_arrived(_heartbeat(), _packer(KEY, link_id=1, timestamp=T0 - 1)),
                           1)
    assert gate.accept(_arrived(_heartbeat(), _packer(KEY, link_id=2, timestamp=T0)), 1)
    assert (gate.stats().too_old, gate.stats().good) == (1, 1)


def test_an_all_zero_key_clears_signing_only_with_a_zero_timestamp():
    gate = SigningGate(KEY, usb=(), gps_time=None)
    gate.setup(_setup(bytes(32), 5), 0, armed=False)
    assert gate.active and gate.key == bytes(32)  # ArduPilot: a zero key, still signing
    gate.setup(_setup(bytes(32), 0), 0, armed=False)
    assert not gate.active
    assert gate.accept(_arrived(_heartbeat(), _packer(None)), 1)  # everything passes again


def test_streams_are_per_link_system_and_component_and_limited():
    gate = SigningGate(KEY, usb=(), gps_time=None)
    for system in range(1, MAX_STREAMS + 1):
        assert gate.accept(_arrived(_heartbeat(), _packer(KEY, system=system,
                                                          timestamp=gate.timestamp)), 1)
    late = _packer(KEY, system=200, timestamp=gate.timestamp)
    assert not gate.accept(_arrived(_heartbeat(), late), 1)
    assert gate.stats().too_old == 1 and len(gate.streams) == MAX_STREAMS


def test_radio_status_passes_unsigned_and_other_messages_do_not():
    gate = SigningGate(KEY, usb=(0,), gps_time=None)
    radio = mavlink.MAVLink_radio_status_message(200, 190, 100, 5, 3, 0, 0)
    assert gate.accept(_arrived(radio, _packer(None)), 1)
    assert not gate.accept(_arrived(_heartbeat(), _packer(None)), 1)
    assert gate.accept(_arrived(_heartbeat(), _packer(None)), 0)  # USB
    stats = gate.stats()
    assert (stats.unsigned, stats.usb_passed, stats.good) == (1, 1, 0)


class _Conn:
    """A real pymavlink packer writing into memory, as a mavutil connection has one."""

    def __init__(self) -> None:
        self.out = io.BytesIO()
        self.mav = mavlink.MAVLink(self.out, srcSystem=1, srcComponent=1)


def test_the_vehicles_packets_are_signed_and_pymavlink_verifies_them():
    gate = SigningGate(KEY, usb=(0,), gps_time=None)
    conn = _Conn()
    gate.send(conn, _heartbeat())
    gate.send(conn, _heartbeat())
    assert conn.mav.signing.secret_key is None  # the parser keeps handing packets over
    checker = mavlink.MAVLink(None)
    checker.signing.secret_key = KEY
    checker.signing.timestamp = gate.timestamp - 10
    msgs = checker.parse_buffer(bytearray(conn.out.getvalue()))
    assert len(msgs) == 2 and all(m.get_signed() for m in msgs)
    assert checker.signing.goodsig_count == 2
    off = SigningGate(None)
    plain = _Conn()
    off.send(plain, _heartbeat())
    assert not mavlink.MAVLink(None).parse_buffer(bytearray(plain.out.getvalue()))[0] \
        .get_signed()


def test_the_config_takes_only_a_32_byte_key_and_keeps_it_out_of_repr():
    with pytest.raises(ValueError, match="32 bytes"):
        SimConfig(signing_key=b"short")
    with pytest.raises(ValueError, match="usb_ports"):
        SimConfig(usb_ports=(-1,))
    assert KEY.hex() not in repr(SimConfig(signing_key=KEY))
