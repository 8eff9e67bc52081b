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
from dataclasses import dataclass

from gcs_planner.link.mav import Message, Peer, addressed_to, mavlink
from gcs_planner.mission.model import Firmware

__all__ = ["Param", "ParamTable", "ARDUCOPTER_PARAMS", "PX4_PARAMS", "params_for",
           "stored_value", "NO_INDEX", "LIST_PER_TICK", "ARDUPILOT_BANNER"]

NO_INDEX = 65535  # param_index -1 in the uint16 field: an answer by name, an unasked change
LIST_PER_TICK = 5  # queued_param_send: at most 5 per update on a link without flow control
ARDUPILOT_BANNER = ("ArduCopter V4.7.0-dev (90700977)", "5d1219c7c4c5404aaa1f6d2a48adfda4",
                    "Frame: QUAD/PLUS")  # send_banner, measured on SITL

_F, _I8, _I16, _I32 = (mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_INT8,
                       mavlink.MAV_PARAM_TYPE_INT16, mavlink.MAV_PARAM_TYPE_INT32)
_RANGES = {_I8: (-(2**7), 2**7 - 1), _I16: (-(2**15), 2**15 - 1), _I32: (-(2**31), 2**31 - 1),
           mavlink.MAV_PARAM_TYPE_UINT8: (0, 2**8 - 1),
           mavlink.MAV_PARAM_TYPE_UINT16: (0, 2**16 - 1),
           mavlink.MAV_PARAM_TYPE_UINT32: (0, 2**32 - 1)}
_PACK = {_I8: "<b", _I16: "<h", _I32: "<i", mavlink.MAV_PARAM_TYPE_UINT8: "<B",
         mavlink.MAV_PARAM_TYPE_UINT16: "<H", mavlink.MAV_PARAM_TYPE_UINT32: "<I"}


@dataclass(frozen=True, slots=True)
class Param:
    """One parameter: its 16-character name, MAV_PARAM_TYPE, default and write access."""

    name: str
    type: int
    default: float
    read_only: bool = False


# ArduCopter, values and types read from SITL (copter.parm defaults, May 2025 build): the
# parameters a ground station reads before a flight and those the simulator gives a meaning.
# SITL's build names the system ids MAV_SYSID / MAV_GCS_SYSID (SYSID_THISMAV / SYSID_MYGCS
# before 4.7).
ARDUCOPTER_PARAMS = (
    Param("FORMAT_VERSION", _I16, 120), Param("RTL_ALT", _I32, 1500),
    Param("RTL_SPEED", _I16, 0), Param("RTL_ALT_FINAL", _I16, 0),
    Param("RTL_LOIT_TIME", _I32, 5000), Param("WPNAV_SPEED", _F, 1000),
    Param("WPNAV_SPEED_UP", _F, 250), Param("WPNAV_SPEED_DN", _F, 150),
    Param("WPNAV_RADIUS", _F, 200), Param("WPNAV_ACCEL", _F, 250),
    Param("LAND_SPEED", _I16, 50), Param("LAND_ALT_LOW", _I16, 1000),
    Param("PILOT_SPEED_UP", _I16, 250), Param("WP_YAW_BEHAVIOR", _I8, 2),
    Param("ANGLE_MAX", _I16, 3000), Param("TERRAIN_ENABLE", _I8, 1),
    Param("TERRAIN_SPACING", _I16, 100), Param("TERRAIN_OFS_MAX", _F, 30),
    Param("DISARM_DELAY", _I8, 10), Param("ARMING_CHECK", _I32, 1),
    Param("MAV_SYSID", _I16, 1), Param("MAV_GCS_SYSID", _I16, 255),
    Param("FENCE_ENABLE", _I8, 0), Param("FENCE_TYPE", _I8, 7),
    Param("FENCE_ACTION", _I8, 1), Param("FENCE_ALT_MAX", _F, 100),
    Param("FENCE_RADIUS", _F, 150), Param("FS_GCS_ENABLE", _I8, 0),
    Param("FS_THR_ENABLE", _I8, 1), Param("BATT_MONITOR", _I8, 4),
    Param("BATT_CAPACITY", _I32, 3300), Param("BATT_LOW_VOLT", _F, 10.5),
    Param("BATT_CRT_VOLT", _F, 0), Param("BATT_LOW_MAH", _F, 0),
    Param("BATT_ARM_VOLT", _F, 0), Param("BATT_FS_LOW_ACT", _I8, 0),
    Param("GPS1_TYPE", _I8, 1), Param("MIS_TOTAL", _I16, 0, read_only=True),
    Param("MIS_RESTART", _I8, 0), Param("STAT_BOOTCNT", _I16, 1),
    Param("STAT_FLTTIME", _I32, 0), Param("STAT_RUNTIME", _I32, 0),
    Param("BARO1_GND_PRESS", _F, 101324.9765625, read_only=True),
)

# PX4 (parameter defaults of PX4 v1.14, multicopter): speeds in m/s, delays in s.
PX4_PARAMS = (
    Param("MAV_SYS_ID", _I32, 1), Param("MAV_COMP_ID", _I32, 1),
    Param("MPC_XY_CRUISE", _F, 5.0), Param("MPC_XY_VEL_MAX", _F, 12.0),
    Param("MPC_Z_V_AUTO_UP", _F, 3.0), Param("MPC_Z_V_AUTO_DN", _F, 1.5),
    Param("MPC_LAND_SPEED", _F, 0.7), Param("MIS_TAKEOFF_ALT", _F, 2.5),
    Param("NAV_ACC_RAD", _F, 10.0), Param("RTL_RETURN_ALT", _F, 60.0),
    Param("RTL_DESCEND_ALT", _F, 30.0), Param("COM_DISARM_PRFLT", _F, 10.0),
    Param("COM_DISARM_LAND", _F, 2.0), Param("COM_ARM_WO_GPS", _I32, 1),
    Param("GF_ACTION", _I32, 2), Param("GF_MAX_HOR_DIST", _F, 0.0),
    Param("GF_MAX_VER_DIST", _F, 0.0), Param("BAT1_N_CELLS", _I32, 3),
    Param("BAT1_CAPACITY", _F, -1.0), Param("BAT_LOW_THR", _F, 0.15),
    Param("BAT_CRIT_THR", _F, 0.07), Param("BAT_EMERGEN_THR", _F, 0.05),
    Param("SYS_AUTOSTART", _I32, 4001),
)


def params_for(firmware: Firmware) -> tuple[Param, ...]:
    """The parameter table of a firmware (the generic vehicle has none)."""
    return {Firmware.ARDUPILOT: ARDUCOPTER_PARAMS, Firmware.PX4: PX4_PARAMS}.get(firmware, ())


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
    """A vehicle's parameters, answering PARAM_* messages (``on_message``/``on_tick``).

    ``overrides`` sets starting values by name (the simulator's own settings, such as
    DISARM_DELAY); ValueError for a name the table lacks.
    """

    def __init__(self, firmware: Firmware, *, overrides: Mapping[str, float] | None = None,
                 params: tuple[Param, ...] | None = None) -> None:
        self.firmware = firmware
        self.params = params_for(firmware) if params is None else params
        self._index = {p.name: i for i, p in enumerate(self.params)}
        self.values = {p.name: float(p.default) for p in self.params}
        for name, value in (overrides or {}).items():
            if name not in self._index:
                raise ValueError(f"no parameter {name!r} in the {firmware.name} table")
            stored = stored_value(value, self.params[self._index[name]].type)
            if stored is None:
                raise ValueError(f"parameter {name} must be finite, got {value}")
            self.values[name] = stored
        self._listing: int | None = None  # next index of a PARAM_REQUEST_LIST in progress
        self._bytewise = firmware is not Firmware.ARDUPILOT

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
        self._listing = 0
        if self.firmware is Firmware.ARDUPILOT:  # "a convenient way to get extra information"
            return [mavlink.MAVLink_statustext_message(6, text.encode())
                    for text in ARDUPILOT_BANNER]
        return []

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
        if self.firmware is Firmware.ARDUPILOT:
            return []
        return [mavlink.MAVLink_statustext_message(6, px4_text.encode()[:50])]
