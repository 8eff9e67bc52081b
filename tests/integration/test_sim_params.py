"""The simulated vehicle's parameters behave as ArduPilot's (measured on ArduCopter SITL) and
PX4's: list, read by name or index, set with the firmware's rounding, read-only refusals,
unasked changes; driven on a fake clock, one read compared with the real SITL."""

from __future__ import annotations

import struct
import time

import pytest
from sim_messages import of_type, send_to

from gcs_planner.link.mav import mavlink
from gcs_planner.link.sim import PX4, SimConfig, SimVehicle
from gcs_planner.link.sim.params import ARDUCOPTER_PARAMS, stored_value

INT8, INT16, INT32, REAL32 = 2, 4, 6, 9
N = len(ARDUCOPTER_PARAMS)






def _booted(**config) -> tuple[SimVehicle, float]:
    vehicle = SimVehicle(SimConfig(**config))
    now = 0.0
    while now < 2.5:
        vehicle.on_tick(now)
        now = round(now + 0.02, 9)
    return vehicle, now


def _read(vehicle: SimVehicle, now: float, name: str = "", index: int = -1) -> list:
    return send_to(vehicle, mavlink.MAVLink_param_request_read_message(1, 1, name.encode(),
                                                                      index), now)


def _set(vehicle: SimVehicle, now: float, name: str, value: float, ptype: int) -> list:
    return send_to(vehicle, mavlink.MAVLink_param_set_message(1, 1, name.encode(), value, ptype),
                 now)


def test_request_list_sends_the_banner_then_every_parameter_indexed_five_a_tick():
    vehicle, now = _booted()
    out = send_to(vehicle, mavlink.MAVLink_param_request_list_message(1, 1), now)
    assert [m.text for m in of_type(out, "STATUSTEXT")][0].startswith("ArduCopter V4.7.0")
    first = vehicle.on_tick(now + 0.02)
    assert len(of_type(first, "PARAM_VALUE")) == 5
    values = of_type(first, "PARAM_VALUE")
    t = now + 0.04
    while vehicle.params.listing:
        values += of_type(vehicle.on_tick(t), "PARAM_VALUE")
        t += 0.02
    assert [m.param_index for m in values] == list(range(N))
    assert {m.param_count for m in values} == {N}
    assert values[0].param_id == "FORMAT_VERSION" and values[0].param_value == 120.0
    wpnav = next(m for m in values if m.param_id == "WPNAV_SPEED")
    assert (wpnav.param_value, wpnav.param_type) == (1000.0, REAL32)


def test_request_list_while_booting_is_ignored():
    vehicle = SimVehicle(SimConfig())
    vehicle.on_tick(0.0)
    send_to(vehicle, mavlink.MAVLink_param_request_list_message(1, 1), 0.1)
    assert not vehicle.params.listing


def test_read_by_name_answers_once_with_index_65535_and_by_index_with_the_index():
    vehicle, now = _booted()
    [answer] = _read(vehicle, now, "RTL_ALT")
    assert (answer.param_id, answer.param_value, answer.param_type) == ("RTL_ALT", 1500.0, INT32)
    assert (answer.param_index, answer.param_count) == (65535, N)
    [first] = _read(vehicle, now, index=0)
    assert (first.param_id, first.param_index) == ("FORMAT_VERSION", 0)


def test_unknown_names_and_indices_get_no_answer_at_all():
    vehicle, now = _booted()
    assert _read(vehicle, now, "NO_SUCH_PARAM") == []
    assert _read(vehicle, now, index=N) == []
    assert _read(vehicle, now, "SYSID_MYGCS") == []  # renamed MAV_GCS_SYSID in this build
    assert _set(vehicle, now, "NO_SUCH_PARAM", 1.0, REAL32) == []


@pytest.mark.parametrize("value, stored", [(7.6, 7.0), (-2.995, -3.0), (300.0, 127.0)])
def test_set_integer_is_truncated_after_a_hundredth_and_clamped(value, stored):
    vehicle, now = _booted()
    [answer] = _set(vehicle, now, "DISARM_DELAY", value, INT8)
    assert (answer.param_value, answer.param_index) == (stored, 65535)  # as SITL answered
    assert _read(vehicle, now, "DISARM_DELAY")[0].param_value == stored


def test_set_float_is_stored_as_float32_and_nan_is_ignored():
    vehicle, now = _booted()
    [answer] = _set(vehicle, now, "WPNAV_SPEED", 1234.5678, REAL32)
    assert answer.param_value == 1234.5677490234375  # SITL's answer
    assert _set(vehicle, now, "WPNAV_SPEED", float("nan"), REAL32) == []
    assert vehicle.params["WPNAV_SPEED"] == 1234.5677490234375
    assert stored_value(float("inf"), REAL32) is None and stored_value(2.999, INT16) == 3.0


def test_a_read_only_parameter_answers_its_old_value_and_says_write_denied():
    vehicle, now = _booted()
    out = _set(vehicle, now, "MIS_TOTAL", 5.0, INT16)
    assert [m.get_type() for m in out] == ["PARAM_VALUE", "STATUSTEXT"]
    assert out[0].param_value == 0.0 and (out[1].severity, out[1].text) == (
        4, "Param write denied (MIS_TOTAL)")


def test_stat_runtime_is_sent_unasked_every_30_simulated_seconds():
    vehicle, now = _booted(speedup=10.0)
    seen = []
    for i in range(1, 1001):  # 20 s real: 22 + 200 simulated s since the boot ended
        seen += of_type(vehicle.on_tick(now + i * 0.02), "PARAM_VALUE")
    assert {m.param_id for m in seen} == {"STAT_RUNTIME"}
    assert len(seen) == 7 and all(m.param_index == 65535 for m in seen)
    values = [m.param_value for m in seen]  # whole seconds since boot (SITL: every ~31 s)
    steps = [b - a for a, b in zip(values, values[1:], strict=False)]
    assert values[0] == 30.0 and all(30 <= step <= 31 for step in steps)


def test_disarm_delay_set_by_a_ground_station_is_the_delay_flown():
    vehicle, now = _booted(speedup=10.0)
    _set(vehicle, now, "DISARM_DELAY", 3.0, INT8)
    for command, params in ((176, (1, 4)), (400, (1,))):
        send_to(vehicle, mavlink.MAVLink_command_long_message(1, 1, command, 0, *params,
                                                           *[0.0] * (7 - len(params))), now)
    assert vehicle.armed
    t = now
    while vehicle.armed and t < now + 2.0:
        t = round(t + 0.02, 9)
        vehicle.on_tick(t)
    assert not vehicle.armed and 0.28 <= t - now <= 0.34  # 3 simulated s at speedup 10


def _bytewise(value: int) -> float:
    return struct.unpack("<f", struct.pack("<i", value))[0]


def test_px4_sends_integers_bytewise_with_real_indices_and_names_unknown_params():
    vehicle, now = _booted(profile=PX4)
    [answer] = _read(vehicle, now, "MAV_SYS_ID")
    assert answer.param_type == INT32 and answer.param_index == 0
    assert struct.unpack("<i", struct.pack("<f", answer.param_value))[0] == 1
    [changed] = _set(vehicle, now, "GF_ACTION", _bytewise(3), INT32)
    assert struct.unpack("<i", struct.pack("<f", changed.param_value))[0] == 3
    assert vehicle.params["GF_ACTION"] == 3.0
    [text] = _set(vehicle, now, "NO_SUCH", 1.0, REAL32)
    assert text.text == "[pm] unknown param: NO_SUCH"
    [mismatch] = _set(vehicle, now, "GF_ACTION", 1.0, REAL32)
    assert mismatch.text == "[pm] param types mismatch param: GF_ACTION"


@pytest.mark.sitl
def test_sitl_and_the_simulator_agree_on_a_read_a_set_and_an_unknown_name(sitl):
    from gcs_planner.link.mav import mavutil

    vehicle, now = _booted()
    conn = mavutil.mavlink_connection(sitl.connection, source_system=255,
                                      source_component=190)
    try:
        conn.wait_heartbeat(timeout=10)

        def ask(msg) -> list:
            conn.mav.send(msg)
            end, got = time.monotonic() + 1.5, []
            while time.monotonic() < end:
                m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.2)
                if m is not None and m.param_id in ("WPNAV_SPEED", "DISARM_DELAY", "NO_SUCH"):
                    got.append(m)
            return got

        for msg in (mavlink.MAVLink_param_request_read_message(1, 1, b"WPNAV_SPEED", -1),
                    mavlink.MAVLink_param_set_message(1, 1, b"DISARM_DELAY", 7.6, INT8),
                    mavlink.MAVLink_param_request_read_message(1, 1, b"NO_SUCH", -1)):
            real = [(m.param_id, m.param_value, m.param_type, m.param_index) for m in ask(msg)]
            ours = [(m.param_id, m.param_value, m.param_type, m.param_index)
                    for m in send_to(vehicle, msg, now)]
            assert real == ours
    finally:
        conn.close()
