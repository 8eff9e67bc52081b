"""Several ground station ports like SITL's SERIAL0..2: the vehicle talks on every port and
routes what one ground station sends to the others as ArduPilot's MAVLink_routing does; and
``sim`` stops cleanly on Ctrl-C."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gcs_planner.errors import InputError
from gcs_planner.link import free_udp_port
from gcs_planner.link.mav import Peer, mavlink, mavutil
from gcs_planner.link.sim import SimServer, SimVehicle
from gcs_planner.link.sim.routing import Router

ROOT = Path(__file__).resolve().parents[2]
ME = Peer(1, 1)


def _msg(src: Peer, msg):
    """``msg`` as it arrives from ``src`` (header ids set by packing)."""
    mav = mavlink.MAVLink(None, srcSystem=src.system, srcComponent=src.component)
    return mav.decode(bytearray(msg.pack(mav)))


def _heartbeat(src: Peer):
    return _msg(src, mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, 8, 0, 0, 4, 3))


def test_a_gcs_heartbeat_goes_to_the_other_active_ports_only():
    router = Router(ME)
    a, b = Peer(255, 190), Peer(250, 190)
    assert router.route(_heartbeat(a), 0) == (True, [])  # nobody else is there yet
    assert router.route(_heartbeat(b), 1) == (True, [0])
    assert router.route(_heartbeat(a), 0) == (True, [1])
    assert router.route(_heartbeat(ME), 1) == (True, [])  # our own, looped back


def test_targeted_messages_go_where_their_target_was_heard():
    router = Router(ME)
    gcs, other = Peer(255, 190), Peer(2, 1)
    router.route(_heartbeat(gcs), 0)
    router.route(_heartbeat(other), 1)
    for_other = _msg(gcs, mavlink.MAVLink_param_request_list_message(2, 1))
    assert router.route(for_other, 0) == (False, [1])  # forwarded, not for us
    for_me = _msg(gcs, mavlink.MAVLink_param_request_list_message(1, 1))
    assert router.route(for_me, 0) == (True, [])
    broadcast = _msg(gcs, mavlink.MAVLink_param_request_list_message(0, 0))
    assert router.route(broadcast, 0) == (True, [1])
    unknown = _msg(gcs, mavlink.MAVLink_param_request_list_message(7, 1))
    assert router.route(unknown, 0) == (False, [])  # nowhere to go, not ours
    radio = _msg(other, mavlink.MAVLink_radio_status_message(1, 1, 1, 1, 1, 0, 0))
    assert router.route(radio, 1) == (True, [])


def _client(port: int, sysid: int):
    return mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=sysid,
                                      source_component=190)


def _wait(conn, kind: str, timeout_s: float = 5.0, **match):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        msg = conn.recv_match(type=kind, blocking=True, timeout=0.2)
        if msg is not None and all(getattr(msg, k, None) == v if k != "src" else
                                   msg.get_srcSystem() == v for k, v in match.items()):
            return msg
    raise AssertionError(f"no {kind} {match} within {timeout_s} s")


def test_two_ports_each_hear_the_vehicle_and_each_other_and_a_reply_reaches_both():
    ports = [free_udp_port(), free_udp_port()]
    with SimServer(SimVehicle(), [f"udpin:127.0.0.1:{p}" for p in ports]) as server:
        assert server.connections == tuple(f"udpin:127.0.0.1:{p}" for p in ports)
        a, b = _client(ports[0], 255), _client(ports[1], 250)
        try:
            for conn in (a, b):  # udpin learns where a client is from its first packet
                conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, 8, 0, 0, 4)
                _wait(conn, "HEARTBEAT", src=1)
            a.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, 8, 0, 0, 4)
            seen = _wait(b, "HEARTBEAT", src=255)  # the first GCS, forwarded unchanged
            assert seen.type == mavlink.MAV_TYPE_GCS and seen.get_srcComponent() == 190
            a.mav.param_request_read_send(1, 1, b"RTL_ALT", -1)
            for conn in (a, b):
                assert _wait(conn, "PARAM_VALUE", param_id="RTL_ALT").param_value == 1500.0
        finally:
            a.close()
            b.close()


def test_a_single_connection_string_still_works():
    port = free_udp_port()
    with SimServer(SimVehicle(), f"udpin:127.0.0.1:{port}") as server:
        assert server.connection == f"udpin:127.0.0.1:{port}"
        conn = _client(port, 255)
        try:
            conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, 8, 0, 0, 4)
            _wait(conn, "HEARTBEAT", src=1)
        finally:
            conn.close()


def test_a_port_that_cannot_open_closes_the_ones_already_open():
    good = f"udpin:127.0.0.1:{free_udp_port()}"
    server = SimServer(SimVehicle(), [good, "udpin:127.0.0.1:99999"])
    with pytest.raises(InputError, match="field 'listen'.*'udpin:127.0.0.1:99999'"):
        server.start()
    with SimServer(SimVehicle(), good):  # free again
        pass


def _start_sim(*args: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-m", "gcs_planner", "sim", *args], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


@pytest.mark.slow
def test_sim_on_two_listen_ports_stops_on_ctrl_c_with_exit_0():
    ports = [free_udp_port(), free_udp_port()]
    proc = _start_sim(*[arg for p in ports for arg in ("--listen", f"udpin:127.0.0.1:{p}")],
                      "--airframe", "hexarotor", "--gps-fix", "2d", "--battery", "40")
    try:
        for port, sysid in zip(ports, (255, 250), strict=True):
            conn = _client(port, sysid)
            try:
                end = time.monotonic() + 15
                heartbeat = None
                while heartbeat is None and time.monotonic() < end:
                    conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, 8, 0, 0, 4)
                    heartbeat = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
                    if heartbeat is not None and heartbeat.get_srcSystem() != 1:
                        heartbeat = None
                assert heartbeat is not None and heartbeat.type == mavlink.MAV_TYPE_HEXAROTOR
                conn.mav.command_long_send(1, 1, 512, 0, 147, 0, 0, 0, 0, 0, 0)
                assert _wait(conn, "BATTERY_STATUS").battery_remaining == 40
            finally:
                conn.close()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    text = err.decode()
    assert proc.returncode == 0, text
    assert "simulated vehicle stopped" in text and "Traceback" not in text
    assert f"udpin:127.0.0.1:{ports[0]}, udpin:127.0.0.1:{ports[1]}" in text
