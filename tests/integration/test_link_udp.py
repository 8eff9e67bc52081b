"""Mission transfers over real UDP sockets on 127.0.0.1 against the simulated vehicle."""

from __future__ import annotations

import re
import socket
import threading
import time

import pytest

from gcs_planner.errors import InputError, OperationError
from gcs_planner.link import (
    FaultConfig,
    Peer,
    TransferError,
    VehicleLink,
    clear_mission,
    download_items,
    download_mission,
    free_udp_port,
    set_current,
    upload_items,
    upload_mission,
)
from gcs_planner.link.mav import mavlink
from gcs_planner.link.sim import SimServer, SimVehicle
from gcs_planner.mission import Firmware, to_vehicle_items
from gcs_planner.mission.items import MissionItem
from gcs_planner.progress import ProgressEvent
from gcs_planner.testing import FAST_PROFILES as FAST
from gcs_planner.testing import LOOPBACK_TIMEOUTS as QUICK
from gcs_planner.testing import sample_waypoints as waypoints

BOTH = [Firmware.ARDUPILOT, Firmware.PX4]


@pytest.mark.slow
@pytest.mark.parametrize("firmware", BOTH, ids=["ardupilot", "px4"])
@pytest.mark.parametrize("n", [1, 2, 100, 700])
def test_upload_then_download_round_trips_exactly(sim_udp, gcs, firmware, n):
    vehicle, _, conn = sim_udp(FAST[firmware])
    link = gcs(conn)
    assert link.vehicle.firmware is firmware
    mission = waypoints(n, firmware)
    events: list[ProgressEvent] = []
    report = upload_mission(link, mission, timeouts=QUICK, progress=events.append)
    assert report.verified and report.acked
    sent = to_vehicle_items(mission)
    got = download_items(link, timeouts=QUICK)
    assert len(got) == len(sent)
    start = 1 if firmware is Firmware.ARDUPILOT else 0
    for a, b in zip(sent[start:], got[start:], strict=True):
        assert (a.seq, a.frame, a.command, a.x, a.y) == (b.seq, b.frame, b.command, b.x, b.y)
        assert abs(a.z - b.z) < 1e-6 and a.params == b.params
    uploads = [e for e in events if e.stage == "upload"]
    assert uploads[-1].done == uploads[-1].total == len(sent)
    assert download_mission(link, timeouts=QUICK).items == mission.items


@pytest.mark.slow
@pytest.mark.parametrize("firmware", BOTH, ids=["ardupilot", "px4"])
def test_lossy_link_with_duplicates_and_reordering_still_uploads_and_verifies(
        sim_udp, gcs, firmware):
    faults = FaultConfig(loss=0.3, duplicate=0.1, reorder=0.1, reorder_hold_s=0.005)
    # seed 7 lost every PX4 heartbeat of the first 3 s once PX4 also streamed SYS_STATUS etc.
    vehicle, server, conn = sim_udp(FAST[firmware], faults=faults, seed=3)
    link = gcs(conn)
    report = upload_mission(link, waypoints(30, firmware), timeouts=QUICK)
    assert report.verified
    assert server.ingress.dropped > 0 and server.egress.dropped > 0
    assert server.egress.duplicated > 0


@pytest.mark.slow
def test_vehicle_that_never_answers_times_out_within_the_deadline():
    port = free_udp_port()
    with VehicleLink.open(f"udpin:127.0.0.1:{port}") as listener, \
            VehicleLink.open(f"udpout:127.0.0.1:{port}") as link:
        # a silent "vehicle": heartbeats as ArduPilot 1/1, never a mission answer
        listener.conn.mav.srcSystem, listener.conn.mav.srcComponent = 1, 1
        stop = threading.Event()

        def beat() -> None:
            while not stop.wait(0.05):
                listener.send(mavlink.MAVLink_heartbeat_message(2, 3, 0, 0, 3, 3))

        thread = threading.Thread(target=beat, daemon=True)
        thread.start()
        try:
            link.wait_vehicle(2.0)
            # the backup is read first: a vehicle that never answers is never sent anything
            with pytest.raises(TransferError, match="nothing was sent") as err:
                upload_mission(link, waypoints(3), timeouts=QUICK)
            assert err.value.stage == "backup" and err.value.result == "TIMEOUT"
            assert err.value.vehicle_mission == "unchanged"
            with pytest.raises(TransferError, match="did not request item 0") as err:
                upload_mission(link, waypoints(3), timeouts=QUICK, backup=False,
                               restore="clear")
            assert err.value.result == "TIMEOUT"
            assert err.value.vehicle_mission == "unknown"
        finally:
            stop.set()
            thread.join()


@pytest.mark.slow
def test_no_space_is_named_and_leaves_the_mission_unchanged(sim_udp, gcs):
    vehicle, _, conn = sim_udp(FAST[Firmware.ARDUPILOT], capacity=5)
    link = gcs(conn)
    upload_mission(link, waypoints(3), timeouts=QUICK)
    before = vehicle.mission
    with pytest.raises(TransferError, match="NO_SPACE.*keeps its previous mission"):
        upload_mission(link, waypoints(10), timeouts=QUICK)
    assert vehicle.mission == before


@pytest.mark.slow
@pytest.mark.parametrize("firmware", BOTH, ids=["ardupilot", "px4"])
def test_invalid_item_is_named_with_its_seq_and_field(sim_udp, gcs, firmware):
    _, _, conn = sim_udp(FAST[firmware])
    link = gcs(conn)
    bad = waypoints(4, firmware)
    items = list(to_vehicle_items(bad))
    items[2] = MissionItem(seq=2, frame=0, command=31000, x=1, y=2)  # unknown command
    with pytest.raises(TransferError) as err:
        upload_items(link, items, timeouts=QUICK)
    assert err.value.seq == 2 and err.value.result == "UNSUPPORTED"
    assert err.value.field == "command"
    expected = "mixed" if firmware is Firmware.ARDUPILOT else "unchanged"
    assert err.value.vehicle_mission == expected


@pytest.mark.slow
def test_interrupted_upload_keeps_px4_mission_and_reports_mix_on_ardupilot(sim_udp, gcs):
    for firmware, left in ((Firmware.PX4, "unchanged"), (Firmware.ARDUPILOT, "mixed")):
        vehicle, server, conn = sim_udp(FAST[firmware])
        link = gcs(conn)
        upload_mission(link, waypoints(6, firmware), timeouts=QUICK)
        old = vehicle.mission

        def cut(event: ProgressEvent, server=server) -> None:
            if event.stage == "upload" and event.done == 3:
                server.ingress.config = FaultConfig(loss=0.99, max_consecutive_losses=10**9)

        with pytest.raises(TransferError, match="stopped requesting|cancelled") as err:
            upload_mission(link, waypoints(8, firmware, alt_m=600.0), timeouts=QUICK,
                           progress=cut)
        assert err.value.vehicle_mission == left
        with server.lock:
            now = vehicle.mission
        if firmware is Firmware.PX4:
            assert now == old
        else:
            assert now != old and "MIX" in str(err.value)


def test_second_gcs_on_the_same_link_does_not_break_a_transfer(sim_udp, gcs):
    vehicle, _, conn = sim_udp(FAST[Firmware.ARDUPILOT])
    link = gcs(conn)
    other = VehicleLink.open(conn, me=Peer(254, 190))
    stop = threading.Event()

    def chatter() -> None:  # another GCS downloading and acking on its own ids
        while not stop.wait(0.01):
            other.send(mavlink.MAVLink_mission_request_list_message(1, 1, 0))
            other.send(mavlink.MAVLink_mission_request_int_message(1, 1, 0, 0))
            other.send(mavlink.MAVLink_mission_ack_message(1, 1, 1, 0))

    thread = threading.Thread(target=chatter, daemon=True)
    with other:
        thread.start()
        try:
            assert upload_mission(link, waypoints(40), timeouts=QUICK).verified
        finally:
            stop.set()
            thread.join()


def test_set_current_falls_back_to_the_legacy_message(sim_udp, gcs):
    vehicle, _, conn = sim_udp(FAST[Firmware.PX4], legacy_set_current=True)
    link = gcs(conn)
    upload_mission(link, waypoints(5, Firmware.PX4), timeouts=QUICK)
    assert set_current(link, 3, timeouts=QUICK) is True
    assert vehicle.current == 3
    assert set_current(link, 1, timeouts=QUICK) is True  # remembered per vehicle


def test_clear_empties_the_vehicle_mission(sim_udp, gcs):
    vehicle, _, conn = sim_udp(FAST[Firmware.PX4])
    link = gcs(conn)
    upload_mission(link, waypoints(5, Firmware.PX4), timeouts=QUICK)
    clear_mission(link, timeouts=QUICK)
    assert vehicle.mission == ()
    assert download_items(link, timeouts=QUICK) == ()


def test_connection_that_cannot_open_is_an_input_error():
    with pytest.raises(InputError, match="cannot open connection"):
        VehicleLink.open("udpin:8.8.8.8:9")


def test_no_heartbeat_is_an_operation_error():
    with VehicleLink.open(f"udpout:127.0.0.1:{free_udp_port()}") as link, \
            pytest.raises(OperationError, match="no vehicle heartbeat within 0.2 s"):
        link.wait_vehicle(0.2)


def _heartbeat_until_heard(fake, link, autopilot: int, status: int = 3) -> None:
    """Send HEARTBEATs until ``link`` has one (the fake learns our address only from our
    first packet, which a loaded CI machine may take seconds to deliver)."""
    for _ in range(500):
        if link.heartbeats:
            return
        fake.send(mavlink.MAVLink_heartbeat_message(2, autopilot, 0, 0, status, 3))
        threading.Event().wait(0.02)
    raise AssertionError("the fake vehicle's HEARTBEAT never reached the link in 10 s")


def test_a_generic_mavlink_vehicle_gets_the_spec_profile():
    # MAVSDK's mission server says MAV_AUTOPILOT_GENERIC (0): it used to be refused.
    port = free_udp_port()
    with VehicleLink.open(f"udpin:127.0.0.1:{port}", me=Peer(1, 1)) as fake, \
            VehicleLink.open(f"udpout:127.0.0.1:{port}") as link:
        _heartbeat_until_heard(fake, link, 0)
        vehicle = link.wait_vehicle(1.0)
        assert vehicle.firmware is Firmware.GENERIC and vehicle.note is None
        forced = link.wait_vehicle(1.0, firmware=Firmware.PX4)
        assert forced.firmware is Firmware.PX4 and "using the px4 profile" in forced.note


def test_an_unknown_autopilot_is_generic_with_a_note():
    port = free_udp_port()
    with VehicleLink.open(f"udpin:127.0.0.1:{port}", me=Peer(1, 1)) as fake, \
            VehicleLink.open(f"udpout:127.0.0.1:{port}") as link:
        _heartbeat_until_heard(fake, link, 4)  # MAV_AUTOPILOT_OPENPILOT
        vehicle = link.wait_vehicle(1.0)
        assert vehicle.firmware is Firmware.GENERIC
        assert "autopilot 4 (OPENPILOT); using the generic" in vehicle.note


def test_a_vehicle_still_booting_is_not_ready():
    # ArduPilot in MAV_STATE_BOOT answers an upload with NO_SPACE (seen on SITL).
    port = free_udp_port()
    with VehicleLink.open(f"udpin:127.0.0.1:{port}", me=Peer(1, 1)) as fake, \
            VehicleLink.open(f"udpout:127.0.0.1:{port}") as link:
        _heartbeat_until_heard(fake, link, 3, status=mavlink.MAV_STATE_BOOT)
        with pytest.raises(OperationError, match="vehicle still booting"):
            link.wait_vehicle(0.3)
        fake.send(mavlink.MAVLink_heartbeat_message(2, 3, 0, 0, 3, 3))
        assert link.wait_vehicle(1.0).firmware is Firmware.ARDUPILOT


@pytest.mark.parametrize("conn", ["udpin:127.0.0.1:99999", "udpout:127.0.0.1:99999",
                                  "udpin:127.0.0.1:x", "udp:127.0.0.1:1:2",
                                  "udpin:no-such-host.invalid:14550"])
def test_every_connection_that_cannot_open_is_one_input_error_naming_it(conn):
    with pytest.raises(InputError, match=re.escape(repr(conn))) as err:
        VehicleLink.open(conn)
    assert err.value.field == "connect" and "\n" not in str(err.value)


@pytest.mark.parametrize("conn", ["udpout:no-such-host.invalid:14550",
                                  "tcp:nosuch.invalid:5760", "udpin:nosuch.invalid:14550"])
def test_an_unresolvable_host_is_refused_up_front_naming_it_and_the_resolver(conn):
    t0 = time.monotonic()
    with pytest.raises(InputError, match=re.escape(repr(conn)) + ": cannot resolve host "
                       "'[a-z-]+.invalid': .+") as err:
        VehicleLink.open(conn)  # before: udpout opened, and wait_vehicle timed out 10 s later
    assert time.monotonic() - t0 < 2.0 and err.value.field == "connect"


@pytest.mark.parametrize("scheme", ["udpin", "udp", "tcpin"])
def test_a_port_already_listened_on_is_refused_as_in_use(scheme):
    conn = f"{scheme}:127.0.0.1:{free_udp_port()}"
    with SimServer(SimVehicle(), conn):
        second = SimServer(SimVehicle(), conn)
        try:
            with pytest.raises(InputError, match=re.escape(f"field 'listen': {conn}: port "
                                                           f"{conn.rsplit(':', 1)[1]} already "
                                                           "in use")):
                second.start()  # before: pymavlink's SO_REUSEADDR let it share the port
        finally:
            second.stop()
        with pytest.raises(InputError, match="already in use") as err:
            VehicleLink.open(conn)  # a ground station listening there too
        assert err.value.field == "connect"


def test_unknown_connection_form_lists_the_accepted_forms_not_pyserial():
    with pytest.raises(InputError, match="'bogus': expected udpin:HOST:PORT.*tcpin:HOST:PORT "
                                         "or an existing serial device path"):
        VehicleLink.open("bogus")


def test_simulator_that_cannot_listen_is_an_input_error_naming_the_connection():
    server = SimServer(SimVehicle(), "udpin:127.0.0.1:99999")
    with pytest.raises(InputError, match="field 'listen'.*'udpin:127.0.0.1:99999'"):
        server.start()


def test_free_udp_port_can_be_bound_on_loopback():
    port = free_udp_port()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", port))
    assert 1 <= port <= 65535


def test_require_vehicle_is_public_and_needs_wait_vehicle_first(sim_udp):
    _, _, conn = sim_udp(FAST[Firmware.PX4])
    with VehicleLink.open(conn) as link:
        with pytest.raises(RuntimeError, match="call wait_vehicle"):
            link.require_vehicle()
        vehicle = link.wait_vehicle(3.0)
        assert link.require_vehicle() is vehicle


class _Exploding:
    """A transfer whose first tick raises, as a bug in a machine would."""

    done = False

    def start(self, now: float) -> list:
        return []

    def on_message(self, msg, now: float) -> list:
        return []

    def on_tick(self, now: float) -> list:
        raise ZeroDivisionError("boom")


def test_dead_receive_loop_is_raised_from_every_wait_not_a_timeout(sim_udp, gcs):
    _, _, conn = sim_udp(FAST[Firmware.ARDUPILOT])
    link = gcs(conn)
    t0 = time.monotonic()
    with pytest.raises(OperationError, match="receive loop stopped: ZeroDivisionError: boom"):
        link.run(_Exploding(), wait_s=30.0)  # type: ignore[arg-type]
    assert time.monotonic() - t0 < 2.0
    for wait in (lambda: upload_mission(link, waypoints(2), timeouts=QUICK),
                 lambda: link.wait_vehicle(3.0), lambda: link.command(400, 1.0)):
        with pytest.raises(OperationError, match="ZeroDivisionError: boom") as err:
            wait()
        assert isinstance(err.value.__cause__, ZeroDivisionError)


def test_dead_simulator_thread_is_raised_from_serve_forever_and_stop(monkeypatch):
    vehicle = SimVehicle()
    monkeypatch.setattr(vehicle, "on_tick", lambda now: 1 / 0)
    server = SimServer(vehicle, f"udpin:127.0.0.1:{free_udp_port()}").start()
    try:
        with pytest.raises(OperationError, match="simulated vehicle stopped: "
                                                 "ZeroDivisionError"):
            server.serve_forever()
    finally:
        with pytest.raises(OperationError, match="ZeroDivisionError"):
            server.stop()


def test_a_serial_link_without_pyserial_names_the_extra_to_install():
    import importlib.util

    if importlib.util.find_spec("serial") is not None:
        pytest.skip("pyserial is installed here, so the serial link would open")
    from gcs_planner.errors import InputError

    with pytest.raises(InputError, match=r"serial links need pyserial \(pip install "
                                         r"'gcs-planner\[serial\]'\)"):
        VehicleLink.open("/dev/null")
