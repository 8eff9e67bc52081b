"""The simulated vehicle's parameters and the PARAM_* protocol, as ArduPilot and PX4 serve it.

ArduPilot (``GCS_Param.cpp``, ``AP_Param::set_float``; measured on ArduCopter SITL, May 2025):

- PARAM_REQUEST_LIST: the banner (STATUSTEXT firmware, board id, frame) then every parameter,
  ``param_index`` 0.. and ``param_count``; ignored while the vehicle boots (``params_ready``).
- PARAM_REQUEST_READ by name answers one PARAM_VALUE with ``param_index`` 65535 (-1); by
  index, with that index. An unknown name or index gets no answer at all.
- PARAM_SET: NaN, infinity or an unknown name get no answer; a read-only parameter
  (``AP_PARAM_FLAG_INTERNAL_USE_ONLY``) answers its old value, then STATUSTEXT warning
  "Param write denied (NAME)"; otherwise the value is stored (integers as
  ``trunc(value +- 0.01)`` clamped to the type, floats as float32) and PARAM_VALUE (index
  65535) says what was stored. Values travel C-cast (an integer as its float value).
- It sends PARAM_VALUE unasked for parameters it changes itself (STAT_RUNTIME every 30
  simulated seconds), so a client must match answers by name.

PX4 (``mavlink_parameters.cpp``): values travel bytewise (an integer's bytes in the float
field); every answer carries the real index; an unknown name or a type mismatch on PARAM_SET
gets STATUSTEXT "[pm] unknown param: NAME" / "[pm] param types mismatch param: NAME".
"""

from __future__ import annotations

import math
import struct
from collections.abc import Mapping

from gcs_planner.link.mav import Message, Peer, addressed_to, mavlink
from gcs_planner.mission.model import Firmware
from gcs_planner.vehicles.ardupilot import ARDUCOPTER_BANNER, ARDUCOPTER_PARAMS
from gcs_planner.vehicles.lookup import PROFILES
from gcs_planner.vehicles.params import Param, ParamSet
from gcs_planner.vehicles.px4 import PX4_PARAMS

__all__ = ["Param", "ParamTable", "ARDUCOPTER_PARAMS", "PX4_PARAMS", "params_for",
           "stored_value", "NO_INDEX", "LIST_PER_TICK", "ARDUPILOT_BANNER"]

NO_INDEX = 65535  # param_index -1 in the uint16 field: an answer by name, an unasked change
LIST_PER_TICK = 5  # queued_param_send: at most 5 per update on a link without flow control
ARDUPILOT_BANNER = ARDUCOPTER_BANNER

_F, _I8, _I16, _I32 = (mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_INT8,
                       mavlink.MAV_PARAM_TYPE_INT16, mavlink.MAV_PARAM_TYPE_INT32)
_RANGES = {_I8: (-(2**7), 2**7 - 1), _I16: (-(2**15), 2**15 - 1), _I32: (-(2**31), 2**31 - 1),
           mavlink.MAV_PARAM_TYPE_UINT8: (0, 2**8 - 1),
           mavlink.MAV_PARAM_TYPE_UINT16: (0, 2**16 - 1),
           mavlink.MAV_PARAM_TYPE_UINT32: (0, 2**32 - 1)}
_PACK = {_I8: "<b", _I16: "<h", _I32: "<i", mavlink.MAV_PARAM_TYPE_UINT8: "<B",
         mavlink.MAV_PARAM_TYPE_UINT16: "<H", mavlink.MAV_PARAM_TYPE_UINT32: "<I"}


def params_for(firmware: Firmware) -> tuple[Param, ...]:
    """The parameter table of a firmware's multicopter (the generic vehicle has none)."""
    return PROFILES[firmware].params.table


def stored_value(value: float, ptype: int) -> float | None:
    """What ``AP_Param::set_float`` stores for ``value``: None for NaN or infinity (nothing
    changes), a float32 for REAL32, else ``trunc(value +- 0.01)`` clamped to the type."""
    if not math.isfinite(value):
        return None
    if ptype not in _RANGES:
        return float(struct.unpack("<f", struct.pack("<f", value))[0])
    low, high = _RANGES[ptype]
    nudged = value + (0.01 if value >= 0 else -0.01)  # "avoid truncating to the next lower"
    return float(min(max(math.trunc(nudged), low), high))


def _name(raw: object) -> str:
    text = raw.decode("utf-8", "replace") if isinstance(raw, bytes) else str(raw)
    return text.split("\x00", 1)[0]


class ParamTable:
    """A vehicle's parameters, answering PARAM_* messages (``on_message``/``on_tick``), as
    its firmware's ``ParamSet`` says (table, encoding, banner, unknown names).

    ``overrides`` sets starting values by name (the simulator's own settings, such as
    DISARM_DELAY); ValueError for a name the table lacks.
    """

    def __init__(self, param_set: ParamSet, *, overrides: Mapping[str, float] | None = None
                 ) -> None:
        self.param_set = param_set
        self.params = param_set.table
        self._index = {p.name: i for i, p in enumerate(self.params)}
        self.values = {p.name: float(p.default) for p in self.params}
        for name, value in (overrides or {}).items():
            if name not in self._index:
                raise ValueError(f"no parameter {name!r} in the table")
            stored = stored_value(value, self.params[self._index[name]].type)
            if stored is None:
                raise ValueError(f"parameter {name} must be finite, got {value}")
            self.values[name] = stored
        self._listing: int | None = None  # next index of a PARAM_REQUEST_LIST in progress
        self._bytewise = param_set.encoding == "bytewise"

    def __contains__(self, name: str) -> bool:
        return name in self._index

    def __getitem__(self, name: str) -> float:
        return self.values[name]

    @property
    def listing(self) -> bool:
        """True while a PARAM_REQUEST_LIST is being answered."""
        return self._listing is not None

    def handles(self, msg: Message) -> bool:
        return msg.get_type() in ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET")

    def on_message(self, msg: Message, me: Peer, *, ready: bool = True) -> list[Message]:
        """Answer one PARAM_* message addressed to ``me``; ``ready`` False while booting."""
        if not self.params or not addressed_to(msg, me):
            return []
        kind = msg.get_type()
        if kind == "PARAM_REQUEST_LIST":
            return self._start_list(ready)
        if kind == "PARAM_REQUEST_READ":
            return self._read(_name(msg.param_id), int(msg.param_index))
        return self._set(_name(msg.param_id), float(msg.param_value), int(msg.param_type))

    def on_tick(self) -> list[Message]:
        """The next few PARAM_VALUE of a list in progress."""
        if self._listing is None:
            return []
        start = self._listing
        end = min(start + LIST_PER_TICK, len(self.params))
        self._listing = None if end >= len(self.params) else end
        return [self.value_message(self.params[i].name, i) for i in range(start, end)]

    def set_internal(self, name: str, value: float) -> Message:
        """The vehicle changes a parameter itself (``set_and_save``): the PARAM_VALUE it then
        sends to every ground station, unasked."""
        stored = stored_value(value, self.params[self._index[name]].type)
        if stored is not None:
            self.values[name] = stored
        return self.value_message(name, None)

    def value_message(self, name: str, index: int | None) -> Message:
        """PARAM_VALUE of ``name``; ``index`` None answers by name (ArduPilot 65535)."""
        i = self._index[name]
        p = self.params[i]
        wire_index = i if self._bytewise else (NO_INDEX if index is None else index)
        return mavlink.MAVLink_param_value_message(
            name.encode(), self._encode(self.values[name], p.type), p.type, len(self.params),
            wire_index)

    def _encode(self, value: float, ptype: int) -> float:
        if self._bytewise and ptype in _PACK:
            return float(struct.unpack("<f", struct.pack(_PACK[ptype], int(value)))[0])
        return value

    def _decode(self, value: float, ptype: int) -> float:
        if self._bytewise and ptype in _PACK:
            return float(struct.unpack(_PACK[ptype], struct.pack("<f", value)[:struct.calcsize(
                _PACK[ptype])])[0])
        return value

    def _start_list(self, ready: bool) -> list[Message]:
        if not ready:  # ArduPilot: params_ready() is false until the vehicle initialised
            return []
        self._listing = 0  # ArduPilot's banner: "a convenient way to get extra information"
        return [mavlink.MAVLink_statustext_message(6, text.encode())
                for text in self.param_set.banner]

    def _read(self, name: str, index: int) -> list[Message]:
        if index >= 0:
            if index >= len(self.params):
                return self._unknown(f"[pm] unknown param ID: {index}")
            return [self.value_message(self.params[index].name, index)]
        if name not in self._index:
            return self._unknown(f"[pm] unknown param: {name}")
        return [self.value_message(name, None)]

    def _set(self, name: str, value: float, ptype: int) -> list[Message]:
        if name not in self._index:
            return self._unknown(f"[pm] unknown param: {name}")
        p = self.params[self._index[name]]
        if self._bytewise:
            if (ptype in _PACK) != (p.type in _PACK):
                return self._unknown(f"[pm] param types mismatch param: {name}")
            value = self._decode(value, p.type)
        stored = stored_value(value, p.type)
        if stored is None:
            return []
        if p.read_only:
            return [self.value_message(name, None),
                    mavlink.MAVLink_statustext_message(4, f"Param write denied ({name})"
                                                       .encode()[:50])]
        self.values[name] = stored
        return [self.value_message(name, None)]

    def _unknown(self, px4_text: str) -> list[Message]:
        """ArduPilot says nothing; PX4 says so in a STATUSTEXT (info)."""
        if not self.param_set.unknown_texts:
            return []
        return [mavlink.MAVLink_statustext_message(6, px4_text.encode()[:50])]
