"""The PARAM_* protocol as sans-IO machines: read one parameter, set one and read it back,
fetch them all; and the value encoding of each firmware (operations: ``param_ops``)."""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from enum import Enum
from typing import Literal, TypeVar

from gcs_planner.errors import InputError
from gcs_planner.link.mav import GCS, Message, Peer, mavlink
from gcs_planner.link.transfer import Machine, Timeouts
from gcs_planner.mission.model import Firmware
from gcs_planner.param_files import format_value
from gcs_planner.progress import ProgressEvent, ProgressFn, report
from gcs_planner.vehicles import PROFILES

__all__ = ["Encoding", "Number", "ParamValue", "ParamState", "ReadMachine", "SetMachine",
           "ListMachine", "encoding_for", "type_name", "decode_value", "encode_value",
           "stored_value"]

Encoding = Literal["c_cast", "bytewise"]
Number = int | float
R = TypeVar("R")

# Integer MAV_PARAM_TYPEs: range and the struct format of their bytes in the float field.
_INTS: dict[int, tuple[int, int, str]] = {
    mavlink.MAV_PARAM_TYPE_UINT8: (0, 2**8 - 1, "<B"),
    mavlink.MAV_PARAM_TYPE_INT8: (-(2**7), 2**7 - 1, "<b"),
    mavlink.MAV_PARAM_TYPE_UINT16: (0, 2**16 - 1, "<H"),
    mavlink.MAV_PARAM_TYPE_INT16: (-(2**15), 2**15 - 1, "<h"),
    mavlink.MAV_PARAM_TYPE_UINT32: (0, 2**32 - 1, "<I"),
    mavlink.MAV_PARAM_TYPE_INT32: (-(2**31), 2**31 - 1, "<i"),
}
_NO_INDEX = 65535  # param_index -1 (answers by name, changes the vehicle made) in the uint16


def encoding_for(firmware: Firmware) -> Encoding:
    """How integer values travel in PARAM_VALUE's float field: ArduPilot casts them to float
    (``cast_to_float`` in GCS_Param.cpp; MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST), PX4
    copies their bytes (``memcpy`` in mavlink_parameters.cpp), as the spec's bytewise
    encoding does, which any other autopilot is taken to use (``vehicles`` ParamSet)."""
    return PROFILES[firmware].params.encoding


def type_name(param_type: int) -> str:
    """``INT16``, ``REAL32``... for a MAV_PARAM_TYPE."""
    entry = mavlink.enums["MAV_PARAM_TYPE"].get(param_type)
    return entry.name.removeprefix("MAV_PARAM_TYPE_") if entry else f"TYPE_{param_type}"


def _float32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


def decode_value(raw: float, param_type: int, encoding: Encoding) -> Number:
    """The value a PARAM_VALUE's float field ``raw`` carries: an int for integer types (a
    C-cast one that is not whole stays a float: never a value the vehicle did not send)."""
    spec = _INTS.get(param_type)
    if spec is None:
        return raw
    if encoding == "bytewise":
        size = struct.calcsize(spec[2])
        return int(struct.unpack(spec[2], struct.pack("<f", raw)[:size])[0])
    return int(raw) if math.isfinite(raw) and raw.is_integer() else raw


def encode_value(value: Number, param_type: int, encoding: Encoding) -> float:
    """The float PARAM_SET carries for ``value`` (already checked by ``stored_value``)."""
    spec = _INTS.get(param_type)
    if spec is None or encoding == "c_cast":
        return float(value)
    bits = struct.pack(spec[2], int(value)).ljust(4, b"\0")
    return float(struct.unpack("<f", bits)[0])


def stored_value(name: str, value: Number, param_type: int, encoding: Encoding) -> Number:
    """What the vehicle will hold, and report back, when ``name`` of ``param_type`` is set
    to ``value``: the nearest float32 for REAL32; for integer types the integer itself, or
    with C-cast the float32 it travels as (exact to 2**24).

    Raises InputError (field ``name``) for what the type cannot hold: a value that is not
    finite, beyond float32, a fraction or out of range for an integer type, a 64-bit type
    (PARAM_SET has 4 bytes), or a bytewise integer whose bytes form a signalling NaN,
    which pymavlink's float field cannot carry unchanged.
    """
    kind = type_name(param_type)
    if not math.isfinite(value):
        raise InputError(f"{value} is not a finite number", field=name)
    if param_type == mavlink.MAV_PARAM_TYPE_REAL32:
        try:
            return _float32(float(value))
        except OverflowError:
            raise InputError(f"{value:g} is beyond the float32 range of REAL32",
                             field=name) from None
    spec = _INTS.get(param_type)
    if spec is None:
        raise InputError(f"a {kind} parameter cannot be set through PARAM_SET", field=name)
    low, high, _ = spec
    if not float(value).is_integer():
        raise InputError(f"an integer parameter ({kind}) cannot take the fraction {value:g}",
                         field=name)
    if not low <= value <= high:
        raise InputError(f"{kind} takes {low}..{high}, got {value:g}", field=name)
    whole = int(value)
    if encoding == "c_cast":
        return min(max(int(_float32(whole)), low), high)
    raw = encode_value(whole, param_type, encoding)
    if decode_value(raw, param_type, encoding) != whole:
        raise InputError(f"{whole} cannot travel bytewise as a float (a signalling NaN)",
                         field=name)
    return whole


@dataclass(frozen=True, slots=True)
class ParamValue:
    """One parameter as the vehicle reported it: ``value`` decoded (an int for integer
    types), ``param_type`` its MAV_PARAM_TYPE, ``index`` its place in the vehicle's list
    (None when the vehicle sent -1: answers by name, values it changed itself) and ``count``
    the vehicle's number of parameters."""

    name: str
    value: Number
    param_type: int
    index: int | None
    count: int

    @property
    def type_name(self) -> str:
        return type_name(self.param_type)

    @property
    def text(self) -> str:
        """The value as the operator reads it: ``3000``, ``0.1`` (float32, shortest)."""
        return format_value(self.value, "param")

    @classmethod
    def from_msg(cls, msg: Message, encoding: Encoding) -> ParamValue:
        index = None if msg.param_index == _NO_INDEX else int(msg.param_index)
        return cls(_name(msg), decode_value(float(msg.param_value), msg.param_type, encoding),
                   int(msg.param_type), index, int(msg.param_count))


def _name(msg: Message) -> str:
    return str(msg.param_id).split("\0", 1)[0]


class ParamState(Enum):
    """Where a parameter read, set or list stands."""

    IDLE = "idle"
    WAITING = "waiting"
    PROBING = "probing"
    LISTING = "listing"
    DONE = "done"
    FAILED = "failed"


class _Param(Machine[ParamState, R]):
    """A parameter machine: the vehicle's encoding, and PARAM_ERROR naming our parameter
    (PX4 sends it for unknown names; ArduPilot stays silent) read as ``error_name``."""

    def __init__(self, vehicle: Peer, *, encoding: Encoding, timeouts: Timeouts | None = None,
                 me: Peer = GCS) -> None:
        super().__init__(vehicle, ParamState.WAITING, timeouts=timeouts, me=me)
        self.encoding = encoding

    @staticmethod
    def _error_for(msg: Message, name: str) -> str | None:
        if msg.get_type() != "PARAM_ERROR" or _name(msg) != name:
            return None
        entry = mavlink.enums["MAV_PARAM_ERROR"].get(msg.error)
        return entry.name.removeprefix("MAV_PARAM_ERROR_") if entry else f"ERROR_{msg.error}"


class ReadMachine(_Param[ParamValue | None]):
    """PARAM_REQUEST_READ by ``name``, re-sent every ``ack_s`` up to ``retries`` times, until
    a PARAM_VALUE of that name (an answer, or the vehicle announcing a change itself).

    ArduPilot does not answer a name it lacks, so silence is ambiguous; the machine then asks
    for parameter 0 by index (every vehicle with parameters has one). An answer there proves
    the link and the vehicle's parameter service work, and the outcome is None: the vehicle
    has no such parameter. PX4's PARAM_ERROR DOES_NOT_EXIST says so at once. Silence to both
    fails (TIMEOUT): the vehicle does not answer parameter requests at all.
    """

    stage = "param get"

    def __init__(self, vehicle: Peer, name: str, *, encoding: Encoding,
                 timeouts: Timeouts | None = None, me: Peer = GCS) -> None:
        super().__init__(vehicle, encoding=encoding, timeouts=timeouts, me=me)
        self.name = name
        self.name_tries = 0  # requests by name sent before probing

    def _request(self) -> Message:
        if self.state is ParamState.PROBING:
            return mavlink.MAVLink_param_request_read_message(
                self.vehicle.system, self.vehicle.component, b"", 0)
        return mavlink.MAVLink_param_request_read_message(
            self.vehicle.system, self.vehicle.component, self.name.encode(), -1)

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        error = self._error_for(msg, self.name)
        if error == "DOES_NOT_EXIST":
            self.name_tries = self.name_tries or self._tries
            self._finish(None)
        elif error is not None:
            self._fail(f"the vehicle refused to read {self.name}", result=error)
        elif msg.get_type() == "PARAM_VALUE":
            if _name(msg) == self.name:
                self._finish(ParamValue.from_msg(msg, self.encoding))
            elif self.state is ParamState.PROBING and msg.param_index == 0:
                self._finish(None)
        return []

    def _on_tick(self, now: float) -> list[Message]:
        t = self.timeouts
        if (self.state is ParamState.WAITING and now - self._sent_at >= t.ack_s
                and self._tries > t.retries):
            self.name_tries, self._tries = self._tries, 0
            self.state = ParamState.PROBING
            return self._send(now)
        return self._retry(now)

    def _no_answer(self) -> str:
        return (f"no answer for {self.name} after {self.name_tries} tries, nor for parameter "
                f"0 after {self._tries}: the vehicle does not answer parameter requests")


class SetMachine(_Param[ParamValue]):
    """PARAM_SET ``name`` to ``value`` (what the vehicle will store: ``stored_value``),
    re-sent every ``ack_s`` up to ``retries`` times until a PARAM_VALUE of that name reports
    exactly ``value``. Both firmwares answer a set with the value they now hold, whatever it
    is (ArduPilot clamps and truncates, refuses read-only parameters by sending the old
    value); an answer that differs may also be stale (a duplicate of an earlier read), so it
    is only remembered: when the tries run out the failure names both values (MISMATCH).
    PX4 ignores a PARAM_SET whose param_type is not the parameter's, hence ``param_type``.
    """

    stage = "param set"

    def __init__(self, vehicle: Peer, name: str, value: Number, param_type: int, *,
                 encoding: Encoding, timeouts: Timeouts | None = None, me: Peer = GCS) -> None:
        super().__init__(vehicle, encoding=encoding, timeouts=timeouts, me=me)
        self.name, self.value, self.param_type = name, value, param_type
        self.raw = encode_value(value, param_type, encoding)
        self.last: ParamValue | None = None

    def _request(self) -> Message:
        return mavlink.MAVLink_param_set_message(
            self.vehicle.system, self.vehicle.component, self.name.encode(), self.raw,
            self.param_type)

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        error = self._error_for(msg, self.name)
        if error is not None:
            self._fail(f"the vehicle refused to set {self.name} to "
                       f"{format_value(self.value, 'param')}", result=error)
        elif msg.get_type() == "PARAM_VALUE" and _name(msg) == self.name:
            got = ParamValue.from_msg(msg, self.encoding)
            if got.value == self.value:
                self._finish(got)
            else:
                self.last = got
        return []

    def _on_tick(self, now: float) -> list[Message]:
        t = self.timeouts
        if self.last is not None and now - self._sent_at >= t.ack_s and self._tries > t.retries:
            self._fail(f"{self.name} reads back {self.last.text}, not the "
                       f"{format_value(self.value, 'param')} sent ({self._tries} tries)",
                       result="MISMATCH")
            return []
        return self._retry(now)

    def _no_answer(self) -> str:
        return f"no answer for {self.name} after {self._tries} tries"


class ListMachine(_Param[tuple[ParamValue, ...]]):
    """PARAM_REQUEST_LIST (re-sent until the first indexed PARAM_VALUE), then every value
    collected by ``param_index`` up to the vehicle's ``param_count``, as MAVProxy does:
    after ``ack_s`` without a PARAM_VALUE the missing indexes are asked for again by
    PARAM_REQUEST_READ(index), ``batch`` at a time, lowest first. Values the vehicle sends
    unasked (index -1) update a parameter already held. ``progress`` hears (stage ``param
    list``) the count held of the count announced. Fails (TIMEOUT) after ``idle_s`` of
    silence or past ``deadline_s(count)``; the outcome is ordered by index.
    """

    stage = "param list"

    def __init__(self, vehicle: Peer, *, encoding: Encoding, timeouts: Timeouts | None = None,
                 me: Peer = GCS, progress: ProgressFn | None = None, batch: int = 10) -> None:
        super().__init__(vehicle, encoding=encoding, timeouts=timeouts, me=me)
        self.progress, self.batch = progress, batch
        self.count = 0
        self.got: dict[int, ParamValue] = {}
        self.rerequested = 0
        self._index_of: dict[str, int] = {}
        self._asked_at = 0.0

    def _request(self) -> Message:
        return mavlink.MAVLink_param_request_list_message(self.vehicle.system,
                                                          self.vehicle.component)

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        if msg.get_type() != "PARAM_VALUE":
            return []
        got = ParamValue.from_msg(msg, self.encoding)
        if got.index is None:
            at = self._index_of.get(got.name)
            if at is not None:
                self.got[at] = ParamValue(got.name, got.value, got.param_type, at, self.count)
            return []
        if self.state is ParamState.WAITING:
            self.state, self.count = ParamState.LISTING, got.count
        if got.index >= self.count or got.index in self.got:
            return []
        self.got[got.index] = got
        self._index_of[got.name] = got.index
        self._heard_at = now
        report(self.progress, ProgressEvent(self.stage, len(self.got), self.count))
        if len(self.got) == self.count:
            self._finish(tuple(self.got[i] for i in range(self.count)))
        return []

    def _on_tick(self, now: float) -> list[Message]:
        if self.state is ParamState.WAITING:
            return self._retry(now)
        held = f"{len(self.got)} of {self.count} parameters"
        if self._overdue(now, self.count, f"not all {self.count} parameters", seq=None):
            return []
        silence = now - self._heard_at
        if silence >= self.timeouts.idle_s:
            self._fail(f"stalled at {held}: no PARAM_VALUE for {self.timeouts.idle_s:g} s",
                       result="TIMEOUT")
            return []
        if silence < self.timeouts.ack_s or now - self._asked_at < self.timeouts.ack_s:
            return []
        self._asked_at = now
        missing = [i for i in range(self.count) if i not in self.got][:self.batch]
        self.rerequested += len(missing)
        return [mavlink.MAVLink_param_request_read_message(
            self.vehicle.system, self.vehicle.component, b"", i) for i in missing]
