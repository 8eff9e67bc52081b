"""Protocol logic on a fake clock through the seeded fault shim: no sockets, no sleep."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.link import (
    ClearMachine,
    DownloadMachine,
    FaultConfig,
    FaultShim,
    Peer,
    SetCurrentMachine,
    Timeouts,
    TransferError,
    UploadMachine,
)
from gcs_planner.link.loopback import Loopback
from gcs_planner.link.mav import Codec, mavlink, result_name
from gcs_planner.link.sim import ARDUPILOT, PX4, SimConfig, SimVehicle
from gcs_planner.link.upload import UploadState
from gcs_planner.mission import Firmware, diff_items, to_vehicle_items
from gcs_planner.testing import BOOTED
from gcs_planner.testing import LOOPBACK_TIMEOUTS as QUICK
from gcs_planner.testing import sample_waypoints as waypoints

VEHICLE = Peer(1, 1)
LOSSY = FaultConfig(loss=0.3, duplicate=0.1, reorder=0.2, delay_s=0.002)


def _upload(lb: Loopback, items, **kw) -> UploadMachine:
    return lb.run(UploadMachine(items, VEHICLE, **kw))  # type: ignore[return-value]


@pytest.mark.parametrize("profile", [ARDUPILOT, PX4], ids=["ardupilot", "px4"])
def test_lossy_upload_and_download_agree_with_real_vehicle_timers(profile):
    lb = Loopback(SimVehicle(SimConfig(profile=profile, **BOOTED)), faults=LOSSY, seed=3)
    items = to_vehicle_items(waypoints(25, profile.firmware))
    assert _upload(lb, items).result().count == len(items)
    got = lb.run(DownloadMachine(VEHICLE)).result().items
    assert diff_items(items, got, profile.firmware) == []


def test_same_seed_gives_identical_fake_clock_run():
    runs = []
    for _ in range(2):
        lb = Loopback(SimVehicle(SimConfig(profile=PX4, **BOOTED)), faults=LOSSY, seed=11)
        _upload(lb, to_vehicle_items(waypoints(10, Firmware.PX4)))
        runs.append((lb.now, lb.up.dropped, lb.down.dropped, lb.down.duplicated))
    assert runs[0] == runs[1]


def test_count_is_resent_only_until_the_first_request():
    # 30 ms each way: the 3 items take longer than QUICK.ack_s, so a machine that kept its
    # MISSION_COUNT timer running after the first request would send another count
    lb = Loopback(SimVehicle(SimConfig(profile=ARDUPILOT, **BOOTED)),
                  faults=FaultConfig(delay_s=0.03))
    machine = UploadMachine(to_vehicle_items(waypoints(3)), VEHICLE, timeouts=QUICK)
    log: list[tuple[str, str]] = []
    send, on_message = lb.send, machine.on_message

    def logged_send(msgs, sender=None):
        log.extend(("out", m.get_type()) for m in msgs)
        send(msgs, sender)

    def logged_on_message(msg, now):
        log.append(("in", msg.get_type()))
        return on_message(msg, now)

    lb.send, machine.on_message = logged_send, logged_on_message  # type: ignore[method-assign]
    lb.run(machine)
    assert machine.result().acked and lb.now > QUICK.ack_s
    first = log.index(("in", "MISSION_REQUEST"))  # ArduPilot asks with MISSION_REQUEST (40)
    assert ("out", "MISSION_COUNT") in log[:first]
    assert [e for e in log[first:] if e == ("out", "MISSION_COUNT")] == []


def test_request_beyond_count_fails_the_upload():
    machine = UploadMachine(to_vehicle_items(waypoints(2)), VEHICLE)
    machine.start(0.0)
    bad = mavlink.MAVLink_mission_request_int_message(255, 190, 7, 0)
    codec = Codec(VEHICLE)
    for msg in codec.parse(codec.pack(bad)):
        machine.on_message(msg, 0.1)
    with pytest.raises(TransferError, match="requested item 7 of a 3-item mission"):
        machine.result()


def test_messages_from_others_or_for_others_or_of_another_type_are_ignored():
    machine = UploadMachine(to_vehicle_items(waypoints(2)), VEHICLE)
    machine.start(0.0)
    stranger, vehicle = Codec(Peer(2, 1)), Codec(VEHICLE)
    msgs = [(stranger, mavlink.MAVLink_mission_request_int_message(255, 190, 0, 0)),
            (vehicle, mavlink.MAVLink_mission_request_int_message(254, 190, 0, 0)),
            (vehicle, mavlink.MAVLink_mission_request_int_message(255, 190, 0, 1))]
    for codec, msg in msgs:
        for parsed in codec.parse(codec.pack(msg)):
            assert machine.on_message(parsed, 0.1) == []
    assert machine.state is UploadState.SEND_COUNT


def test_lost_final_ack_is_recovered_by_resending_the_last_item_on_px4():
    vehicle = SimVehicle(SimConfig(profile=PX4, **BOOTED))
    lb = Loopback(vehicle)
    items = to_vehicle_items(waypoints(3, Firmware.PX4))
    machine = UploadMachine(items, VEHICLE, timeouts=QUICK, mixed_on_failure=False)
    original = vehicle.server._on_mission_item_int
    dropped = []

    def drop_final_ack(msg, sender, now):
        out = original(msg, sender, now)
        if msg.seq == len(items) - 1 and not dropped:
            dropped.append(out)
            return []
        return out

    vehicle.server._on_mission_item_int = drop_final_ack
    result = lb.run(machine).result()
    assert dropped and result.acked  # PX4 re-ACKed the repeated last item


def test_lost_final_ack_on_ardupilot_ends_unconfirmed_for_a_read_back():
    vehicle = SimVehicle(SimConfig(profile=ARDUPILOT, **BOOTED))
    lb = Loopback(vehicle)
    items = to_vehicle_items(waypoints(3))
    original = vehicle.server._ack
    vehicle.server._ack = lambda to, code, mt=0: (  # type: ignore[method-assign]
        original(Peer(9, 9), code, mt) if code == 0 else original(to, code, mt))
    result = lb.run(UploadMachine(items, VEHICLE, timeouts=QUICK)).result()
    assert result.acked is False
    assert diff_items(items, lb.run(DownloadMachine(VEHICLE)).result().items,
                      Firmware.ARDUPILOT) == []


def test_silent_vehicle_fails_within_the_overall_deadline():
    t = Timeouts(ack_s=0.5, retries=3)
    lb = Loopback(SimVehicle(), faults=FaultConfig(loss=0.99, max_consecutive_losses=10**9))
    machine = _upload(lb, to_vehicle_items(waypoints(4)), timeouts=t)
    with pytest.raises(TransferError, match="after 4 MISSION_COUNT"):
        machine.result()
    assert lb.now <= t.deadline_s(5)


def test_clear_is_resent_while_px4_is_busy_and_set_current_confirms_by_broadcast():
    vehicle = SimVehicle(SimConfig(profile=PX4, **BOOTED))
    lb = Loopback(vehicle)
    _upload(lb, to_vehicle_items(waypoints(4, Firmware.PX4)))
    machine = lb.run(SetCurrentMachine(VEHICLE, 2, timeouts=QUICK))
    machine.result()
    assert vehicle.current == 2
    lb.run(ClearMachine(VEHICLE, timeouts=QUICK)).result()
    assert vehicle.mission == ()


def test_fault_shim_is_bounded_and_reproducible():
    config = FaultConfig(loss=0.9, duplicate=0.5, reorder=0.5, max_consecutive_losses=2)
    out = []
    for _ in range(2):
        shim: FaultShim[int] = FaultShim(config, rng=np.random.default_rng(5))
        for i in range(200):
            shim.push(i, i * 0.001)
        out.append(shim.pop_due(10.0))
    assert out[0] == out[1]
    delivered = set(out[0])
    gaps = np.diff(sorted(delivered))
    assert gaps.max() <= 3  # never more than 2 losses in a row
    assert len(out[0]) > len(delivered)  # duplicates happened


def test_refused_set_current_with_an_unknown_result_code_is_named_not_a_key_error():
    machine = SetCurrentMachine(VEHICLE, 2, timeouts=QUICK)
    machine.start(0.0)
    codec = Codec(VEHICLE)
    nack = mavlink.MAVLink_command_ack_message(224, 42, 0, 0, 255, 190)  # 42: no such result
    for msg in codec.parse(codec.pack(nack)):
        machine.on_message(msg, 0.1)
    with pytest.raises(TransferError, match="refused the new current item") as err:
        machine.result()
    assert err.value.result == "RESULT_42"


def test_result_names_are_short_for_both_result_enums():
    assert result_name(4) == "NO_SPACE"
    assert result_name(2, "MAV_RESULT") == "DENIED"
    assert result_name(42, "MAV_RESULT") == "RESULT_42"


def test_fault_config_rejects_bad_probabilities():
    with pytest.raises(ValueError, match="loss must be a probability"):
        FaultConfig(loss=1.0)


# An unknown refusal code of the start sequence: test_flight_start.py.


# The flight watch's tests (a disarm on the way to the LAND, a HEARTBEAT from before the
# start) are in test_flight_watch.py, against the sans-IO FlightWatch.


def _requests(machine, seqs, now=0.1):
    codec = Codec(VEHICLE)
    return [len(machine.on_message(m, now)) for s in seqs
            for m in codec.parse(codec.pack(mavlink.MAVLink_mission_request_message(
                255, 190, s, 0)))]


def test_a_repeated_request_is_answered_twice_except_for_the_last_item():
    # A repeat shows the item or the vehicle's next request was lost; ArduPilot gives up 8 s
    # after its last received item, so a second copy decides whether 300 items get through.
    machine = UploadMachine(to_vehicle_items(waypoints(3)), VEHICLE)
    machine.start(0.0)
    assert _requests(machine, [0, 1, 1, 1, 2, 3, 3]) == [1, 1, 2, 2, 1, 1, 1]
    once = UploadMachine(to_vehicle_items(waypoints(3)), VEHICLE,
                         timeouts=Timeouts(repeat_copies=1))
    once.start(0.0)
    assert _requests(once, [0, 0]) == [1, 1]


def _lossy_download(timeouts: Timeouts, *, delay_s: float, n: int = 100,
                    loss: float = 0.3) -> tuple:
    vehicle = SimVehicle(SimConfig(profile=PX4, **BOOTED))
    lb = Loopback(vehicle, seed=4)
    items = to_vehicle_items(waypoints(n, Firmware.PX4))
    _upload(lb, items).result()
    lb.up.config = lb.down.config = FaultConfig(loss=loss, delay_s=delay_s)
    start = lb.now
    machine = lb.run(DownloadMachine(VEHICLE, timeouts=timeouts))
    assert diff_items(items, machine.result().items, Firmware.PX4) == []
    return lb.now - start, machine


def test_download_re_requests_follow_the_measured_round_trip_within_the_spec_bounds():
    adaptive_s, machine = _lossy_download(Timeouts(), delay_s=0.01)
    fixed_s, _ = _lossy_download(Timeouts(item_retry_min_s=0.25), delay_s=0.01)  # as before
    result = machine.result()
    assert result.rtt_s is not None and 0.019 <= result.rtt_s < 0.05  # 2 x 10 ms delay
    interval = Timeouts().item_retry(machine.rtt)
    assert Timeouts().item_retry_min_s <= interval < 0.25 and result.rerequests > 20
    assert adaptive_s < 0.5 * fixed_s
    _, slow = _lossy_download(Timeouts(), delay_s=0.6, n=5, loss=0.0)  # 1.2 s round trips
    assert slow.rtt.srtt_s == pytest.approx(1.2, abs=0.02)
    assert Timeouts().item_retry(slow.rtt) == Timeouts().ack_s  # capped at the spec's 1.5 s
    assert Timeouts().item_retry(DownloadMachine(VEHICLE).rtt) == 0.25  # nothing measured yet
