"""The PARAM_* machines on a fake clock, through the seeded lossy shim, against a scripted
parameter service answering as ArduPilot's GCS_Param.cpp and PX4's mavlink_parameters.cpp do
(what ArduCopter SITL was measured to do: silence for unknown names, answers by name with
index -1, PARAM_VALUE sent unasked for values it changes itself)."""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

import pytest

from gcs_planner.errors import InputError
from gcs_planner.link import FaultConfig, Peer, Timeouts, TransferError
from gcs_planner.link.loopback import Loopback
from gcs_planner.link.mav import GCS, Codec, Message, mavlink
from gcs_planner.link.param_ops import plan_load
from gcs_planner.link.params import (
    ListMachine,
    ParamValue,
    ReadMachine,
    SetMachine,
    decode_value,
    encode_value,
    encoding_for,
    stored_value,
)
from gcs_planner.mission import Firmware
from gcs_planner.param_files import FileParam

VEHICLE = Peer(1, 1)
T = Timeouts(ack_s=0.2, retries=2, idle_s=1.5, base_s=5.0, per_item_s=0.05)
LOSSY = FaultConfig(loss=0.3, duplicate=0.1, reorder=0.2, delay_s=0.002)
LT = Timeouts(ack_s=0.2, retries=5, idle_s=1.5, base_s=5.0, per_item_s=0.05)
"""For LOSSY links: 3 tries all lost is 2.7 % at 30 % loss, 6 tries 0.07 %."""
I8, I16, I32, F32 = (mavlink.MAV_PARAM_TYPE_INT8, mavlink.MAV_PARAM_TYPE_INT16,
                     mavlink.MAV_PARAM_TYPE_INT32, mavlink.MAV_PARAM_TYPE_REAL32)
NO_INDEX = 65535
# The partner's own encoding, written from the firmware sources, not from our codec.
_BYTES = {I8: "<b", I16: "<h", I32: "<i", mavlink.MAV_PARAM_TYPE_UINT8: "<B",
          mavlink.MAV_PARAM_TYPE_UINT16: "<H", mavlink.MAV_PARAM_TYPE_UINT32: "<I"}
_LIMITS = {I8: (-128, 127), I16: (-32768, 32767), I32: (-(2**31), 2**31 - 1)}


@dataclass
class P:
    name: str
    type: int
    value: float
    read_only: bool = False


def copter_table(n: int = 40) -> list[P]:
    """FORMAT_VERSION first, as ArduCopter lists it, then a mix of types."""
    table = [P("FORMAT_VERSION", I16, 120), P("ANGLE_MAX", I16, 3000),
             P("WPNAV_SPEED", F32, 1000.0), P("FRAME_CLASS", I8, 1),
             P("LOG_BITMASK", I32, 180222), P("INS_GYROFFS_X", F32, 2.3449767e-05),
             P("BARO1_GND_PRESS", F32, 101324.98), P("STAT_BOOTCNT", I16, 3, read_only=True)]
    table += [P(f"TEST_P{i:02d}", (I8, I16, I32, F32)[i % 4], i * 1.5 if i % 4 == 3 else i)
              for i in range(n - len(table))]
    return table


class ParamService:
    """A vehicle's parameter service, ArduPilot's or PX4's, for the ``Loopback``."""

    def __init__(self, table: list[P], *, firmware: Firmware = Firmware.ARDUPILOT,
                 per_tick: int = 5, notify_s: float | None = None, mute_after: int | None = None
                 ) -> None:
        self.me = VEHICLE
        self.table, self.firmware, self.per_tick = table, firmware, per_tick
        self.notify_s, self.mute_after = notify_s, mute_after
        self.queue: list[int | None] = []
        self.sent = 0
        self.heard: list[str] = []
        self._notified_at = 0.0

    @property
    def px4(self) -> bool:
        return self.firmware is Firmware.PX4

    def _find(self, name: str) -> int | None:
        return next((i for i, p in enumerate(self.table) if p.name == name), None)

    def _raw(self, p: P) -> float:
        if p.type in _BYTES and self.px4:  # memcpy of the integer into the float field
            return struct.unpack("<f", struct.pack(_BYTES[p.type], int(p.value)).ljust(4, b"\0"))[0]
        return float(p.value)  # cast_to_float

    def _value(self, i: int, index: int) -> Message:
        p = self.table[i]
        return mavlink.MAVLink_param_value_message(p.name.encode(), self._raw(p), p.type,
                                                   len(self.table), index)

    def _error(self, name: str) -> Message:
        return mavlink.MAVLink_param_error_message(GCS.system, GCS.component, name.encode(), -1,
                                                   mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST)

    def _store(self, p: P, raw: float) -> None:
        if p.read_only:
            return
        if p.type == F32:
            p.value = struct.unpack("<f", struct.pack("<f", raw))[0]
        elif self.px4:
            p.value = struct.unpack(_BYTES[p.type], struct.pack("<f", raw)[:struct.calcsize(
                _BYTES[p.type])])[0]
        else:  # AP_Param::set_float: +-0.01 then truncate, clamped to the type
            low, high = _LIMITS[p.type]
            p.value = int(min(max(raw + (0.01 if raw >= 0 else -0.01), low), high))

    def on_message(self, msg: Message, now: float) -> list[Message]:
        kind = msg.get_type()
        self.heard.append(kind)
        if self.mute_after is not None and self.sent >= self.mute_after:
            return []
        if kind == "PARAM_REQUEST_LIST":
            self.queue = ([None] if self.px4 else []) + list(range(len(self.table)))
        elif kind == "PARAM_REQUEST_READ":
            if msg.param_index >= 0:
                return [self._value(msg.param_index, msg.param_index)] if (
                    msg.param_index < len(self.table)) else []
            i = self._find(msg.param_id)
            if i is None:
                return [self._error(msg.param_id)] if self.px4 else []
            return [self._value(i, i if self.px4 else NO_INDEX)]
        elif kind == "PARAM_SET":
            i = self._find(msg.param_id)
            if i is None:
                return [self._error(msg.param_id)] if self.px4 else []
            if self.px4 and msg.param_type != self.table[i].type:
                return []  # PX4: type mismatch, only a console line
            self._store(self.table[i], msg.param_value)
            return [self._value(i, i if self.px4 else NO_INDEX)]
        return []

    def on_tick(self, now: float) -> list[Message]:
        out: list[Message] = []
        if self.notify_s is not None and now - self._notified_at >= self.notify_s:
            self._notified_at = now
            baro = self.table[self._find("BARO1_GND_PRESS") or 0]
            baro.value += 0.25  # the vehicle recalibrates on the ground
            out.append(self._value(self.table.index(baro), NO_INDEX))
        for _ in range(min(self.per_tick, len(self.queue))):
            if self.mute_after is not None and self.sent >= self.mute_after:
                self.queue.clear()
                break
            i = self.queue.pop(0)
            self.sent += 1
            out.append(mavlink.MAVLink_param_value_message(
                b"_HASH_CHECK", 1.0, mavlink.MAV_PARAM_TYPE_UINT32, len(self.table), NO_INDEX)
                if i is None else self._value(i, i))
        return out


def _link(service: ParamService, faults: FaultConfig | None = None, seed: int = 0) -> Loopback:
    return Loopback(service, faults=faults, seed=seed)  # type: ignore[arg-type]


def _encoding(service: ParamService):
    return encoding_for(service.firmware)


def _read(service, name, t=T, **kw) -> ReadMachine:
    machine = ReadMachine(VEHICLE, name, encoding=_encoding(service), timeouts=t)
    _link(service, **kw).run(machine)
    return machine


@pytest.mark.parametrize("firmware", [Firmware.ARDUPILOT, Firmware.PX4])
def test_read_by_name_gives_value_type_and_the_vehicles_count(firmware):
    got = _read(ParamService(copter_table(), firmware=firmware), "LOG_BITMASK").result()
    assert (got.name, got.value, got.type_name, got.count) == ("LOG_BITMASK", 180222, "INT32", 40)
    assert isinstance(got.value, int)
    assert got.index == (4 if firmware is Firmware.PX4 else None)  # ArduPilot answers -1


def test_read_survives_loss_and_ignores_values_the_vehicle_sends_unasked():
    service = ParamService(copter_table(), notify_s=0.01)
    machine = _read(service, "WPNAV_SPEED", LT, faults=LOSSY, seed=4)
    assert machine.result().value == 1000.0
    assert service.heard.count("PARAM_REQUEST_READ") >= 1


def test_ardupilot_silence_for_a_name_is_no_such_parameter_once_index_0_answers():
    service = ParamService(copter_table())
    machine = _read(service, "NO_SUCH_PARAM")
    assert machine.result() is None  # the operation turns this into InputError (exit 2)
    assert machine.name_tries == T.retries + 1
    assert service.heard == ["PARAM_REQUEST_READ"] * (T.retries + 2)  # 3 by name, 1 probe


def test_px4_says_does_not_exist_at_once():
    service = ParamService(copter_table(), firmware=Firmware.PX4)
    machine = _read(service, "NO_SUCH_PARAM")
    assert machine.result() is None and machine.name_tries == 1


def test_a_vehicle_that_answers_nothing_fails_naming_both_requests():
    service = ParamService(copter_table(), mute_after=0)
    machine = _read(service, "ANGLE_MAX")
    with pytest.raises(TransferError, match=r"param get TIMEOUT: no answer for ANGLE_MAX after "
                                            r"3 tries, nor for parameter 0 after 3"):
        machine.result()


def _set(service, name, value, param_type, t=T, **kw) -> SetMachine:
    encoding = _encoding(service)
    wanted = stored_value(name, value, param_type, encoding)
    machine = SetMachine(VEHICLE, name, wanted, param_type, encoding=encoding, timeouts=t)
    _link(service, **kw).run(machine)
    return machine


@pytest.mark.parametrize("firmware", [Firmware.ARDUPILOT, Firmware.PX4])
@pytest.mark.parametrize(("name", "value", "kind"), [
    ("ANGLE_MAX", 4500, I16), ("WPNAV_SPEED", 1234.56, F32), ("LOG_BITMASK", -7, I32),
    ("FRAME_CLASS", -128, I8)])
def test_set_is_verified_by_read_back_through_loss(firmware, name, value, kind):
    service = ParamService(copter_table(), firmware=firmware)
    machine = _set(service, name, value, kind, LT, faults=LOSSY, seed=7)
    got = machine.result()
    expected = struct.unpack("<f", struct.pack("<f", value))[0] if kind == F32 else value
    assert got.value == expected and type(got.value) is type(expected)
    assert service.table[service._find(name)].value == expected  # really stored


def test_set_waits_out_a_stale_answer_and_verifies_the_real_one():
    service = ParamService(copter_table())
    machine = SetMachine(VEHICLE, "ANGLE_MAX", 4500, I16, encoding="c_cast", timeouts=T)
    machine.start(0.0)
    codec = Codec(VEHICLE)
    stale = mavlink.MAVLink_param_value_message(b"ANGLE_MAX", 3000.0, I16, 40, NO_INDEX)
    for msg in codec.parse(codec.pack(stale)):  # a duplicate of an earlier read, delayed
        assert machine.on_message(msg, 0.01) == []
    assert not machine.done and machine.last is not None and machine.last.value == 3000
    fresh = mavlink.MAVLink_param_value_message(b"ANGLE_MAX", 4500.0, I16, 40, NO_INDEX)
    for msg in codec.parse(codec.pack(fresh)):
        machine.on_message(msg, 0.02)
    assert machine.result().value == 4500 and service.heard == []


def test_a_read_only_parameter_fails_with_both_values_named():
    service = ParamService(copter_table())
    machine = _set(service, "STAT_BOOTCNT", 9, I16)
    with pytest.raises(TransferError, match=r"param set MISMATCH: STAT_BOOTCNT reads back 3, "
                                            r"not the 9 sent \(3 tries\)"):
        machine.result()
    assert service.heard.count("PARAM_SET") == 3


def test_px4_ignores_a_set_of_the_wrong_type_so_the_machine_times_out():
    service = ParamService(copter_table(), firmware=Firmware.PX4)
    machine = SetMachine(VEHICLE, "ANGLE_MAX", 4500, I32, encoding="bytewise", timeouts=T)
    _link(service).run(machine)
    with pytest.raises(TransferError, match="no answer for ANGLE_MAX after 3 tries"):
        machine.result()


def _list(service, t=T, **kw) -> tuple[ListMachine, list]:
    events: list = []
    machine = ListMachine(VEHICLE, encoding=_encoding(service), timeouts=t,
                          progress=events.append)
    _link(service, **kw).run(machine)
    return machine, events


@pytest.mark.parametrize("firmware", [Firmware.ARDUPILOT, Firmware.PX4])
def test_list_collects_every_index_through_loss_re_requesting_the_missing(firmware):
    service = ParamService(copter_table(120), firmware=firmware, notify_s=0.05)
    machine, events = _list(service, LT, faults=LOSSY, seed=2)
    got = machine.result()
    assert [p.index for p in got] == list(range(120))
    for p, want in zip(got, service.table, strict=True):
        assert (p.name, p.param_type) == (want.name, want.type)
        if p.name != "BARO1_GND_PRESS":  # changing all along; its latest copy may be lost
            assert p.value == pytest.approx(want.value, rel=1e-7)
    assert machine.rerequested > 0 and service.heard.count("PARAM_REQUEST_READ") > 0
    assert [e.done for e in events] == sorted(e.done for e in events)
    assert events[-1].done == events[-1].total == 120 and events[-1].stage == "param list"
    assert all(p.name != "_HASH_CHECK" for p in got)


def test_list_keeps_the_latest_value_the_vehicle_sends_unasked():
    service = ParamService(copter_table(), per_tick=1, notify_s=0.02)
    machine, _ = _list(service)
    baro = next(p for p in machine.result() if p.name == "BARO1_GND_PRESS")
    assert baro.value == pytest.approx(service.table[6].value) and baro.index == 6


def test_same_seed_gives_identical_list_run():
    runs = []
    for _ in range(2):
        service = ParamService(copter_table(80))
        lb = _link(service, faults=LOSSY, seed=9)
        machine = lb.run(ListMachine(VEHICLE, encoding="c_cast", timeouts=LT))
        runs.append((lb.now, machine.rerequested, lb.down.dropped, machine.result()))
    assert runs[0] == runs[1]


def test_a_list_that_stops_short_fails_saying_how_far_it_got():
    service = ParamService(copter_table(), mute_after=7)
    machine, _ = _list(service)
    with pytest.raises(TransferError, match=r"param list TIMEOUT: stalled at 7 of 40 "
                                            r"parameters: no PARAM_VALUE for 1.5 s"):
        machine.result()


def test_a_vehicle_that_never_lists_fails_after_its_tries():
    machine, _ = _list(ParamService(copter_table(), mute_after=0))
    with pytest.raises(TransferError, match="no answer after 3 tries"):
        machine.result()


# -- value encoding -------------------------------------------------------------------------

@pytest.mark.parametrize("kind", sorted(_BYTES))
@pytest.mark.parametrize("end", [0, 1])
def test_bytewise_round_trips_both_ends_of_every_integer_type(kind, end):
    fmt = _BYTES[kind]
    bits = struct.calcsize(fmt) * 8
    low, high = (0, 2**bits - 1) if fmt.isupper() else (-(2 ** (bits - 1)), 2 ** (bits - 1) - 1)
    value = (low, high)[end]
    if kind == I32 and value == low:
        value = -4194304  # -2**31's bytes are a float; the far end of the qNaN range is tested
    raw = encode_value(value, kind, "bytewise")
    assert decode_value(raw, kind, "bytewise") == value
    assert stored_value("X", value, kind, "bytewise") == value


def test_px4_integer_is_its_bytes_not_its_float_value():
    raw = encode_value(5, I32, "bytewise")
    assert raw != 5.0 and struct.pack("<f", raw) == struct.pack("<i", 5)
    assert decode_value(5.0, I32, "bytewise") == 1084227584  # 5.0's bits read as an int32


def test_c_cast_integers_travel_as_their_float32():
    assert stored_value("LOG_BITMASK", 16777217, I32, "c_cast") == 16777216
    assert stored_value("LOG_BITMASK", 16777217, I32, "bytewise") == 16777217
    assert stored_value("WPNAV_SPEED", 0.1, F32, "c_cast") == struct.unpack(
        "<f", struct.pack("<f", 0.1))[0]
    assert decode_value(2.5, I16, "c_cast") == 2.5  # never a value the vehicle did not send


@pytest.mark.parametrize(("value", "kind", "match"), [
    (4500.5, I16, r"field 'ANGLE_MAX': an integer parameter \(INT16\) cannot take the fraction"),
    (40000, I16, r"INT16 takes -32768..32767, got 40000"),
    (-1, mavlink.MAV_PARAM_TYPE_UINT8, r"UINT8 takes 0..255, got -1"),
    (math.inf, F32, "not a finite number"), (math.nan, I16, "not a finite number"),
    (1e39, F32, "beyond the float32 range"),
    (1, mavlink.MAV_PARAM_TYPE_REAL64, "REAL64 parameter cannot be set"),
])
def test_values_the_type_cannot_hold_are_refused_before_sending(value, kind, match):
    with pytest.raises(InputError, match=match):
        stored_value("ANGLE_MAX", value, kind, "c_cast")


def test_a_bytewise_integer_that_is_a_signalling_nan_is_refused():
    with pytest.raises(InputError, match="signalling NaN"):
        stored_value("X", -8388607, I32, "bytewise")  # 0xff800001


def test_encoding_follows_the_firmware():
    assert encoding_for(Firmware.ARDUPILOT) == "c_cast"
    assert encoding_for(Firmware.PX4) == encoding_for(Firmware.GENERIC) == "bytewise"


# -- planning a file load -------------------------------------------------------------------

def _held(*values: tuple[str, float, int]) -> dict[str, ParamValue]:
    return {n: ParamValue(n, v, k, i, len(values)) for i, (n, v, k) in enumerate(values)}


HELD = _held(("ANGLE_MAX", 3000, I16), ("INS_GYROFFS_X", 2.3449767e-05, F32),
             ("WPNAV_SPEED", 1000.0, F32), ("FORMAT_VERSION", 120, I16))


def test_plan_sets_only_what_differs_and_skips_what_no_ground_station_loads():
    wanted = [FileParam("ANGLE_MAX", 3000, 1), FileParam("INS_GYROFFS_X", 0.000023, 2),
              FileParam("WPNAV_SPEED", 1500.0, 3), FileParam("FORMAT_VERSION", 5, 4),
              FileParam("SYSID_SW_MREV", 1, 5)]
    plan = plan_load(wanted, HELD, "c_cast", path="a.parm")
    assert [(cur.name, value) for cur, value in plan.changes] == [("WPNAV_SPEED", 1500.0)]
    assert plan.unchanged == ("ANGLE_MAX", "INS_GYROFFS_X")  # %f's 6 decimals: unchanged
    assert plan.skipped == ("FORMAT_VERSION", "SYSID_SW_MREV")


def test_plan_names_every_missing_parameter_and_sets_nothing():
    wanted = [FileParam("NOPE_A", 1, 3), FileParam("ANGLE_MAX", 1, 4), FileParam("NOPE_B", 2, 9)]
    with pytest.raises(InputError, match=r"a.param:3: the vehicle has no parameters NOPE_A, "
                                         r"NOPE_B; nothing was set"):
        plan_load(wanted, HELD, "c_cast", path="a.param")


def test_plan_refuses_a_value_the_type_cannot_hold_with_its_line():
    with pytest.raises(InputError, match=r"a.parm:7: field 'ANGLE_MAX': an integer parameter"):
        plan_load([FileParam("ANGLE_MAX", 2.5, 7)], HELD, "c_cast", path="a.parm")
