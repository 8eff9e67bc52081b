"""One mission item, exactly as MISSION_ITEM_INT carries it: ints for lat/lon, explicit frame."""

from __future__ import annotations

import math
import struct
from collections.abc import Mapping
from dataclasses import dataclass

from gcs_planner.mission.commands import (
    CANONICAL_FRAMES,
    canonical_frame,
    frame_name,
    has_location,
)

__all__ = [
    "MissionItem", "ItemValueError", "NAN_ALLOWED", "INT_FIELDS",
    "lat_to_e7", "lon_to_e7", "e7_to_deg", "sanitize_params", "wire_float", "wire_int32",
    "FLOAT32_MAX",
]

INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
FLOAT32_MAX = struct.unpack("<f", b"\xff\xff\x7f\x7f")[0]
"""Largest finite float32, 3.4028234663852886e38: MISSION_ITEM_INT's params and z are float32."""
# (command -> 1-based param numbers that may be NaN): ArduPilot's AP_Mission accepts NaN only
# in these slots and answers INVALID_PARAMn elsewhere (NOTES 2.3); PX4 accepts at least these.
NAN_ALLOWED: dict[int, frozenset[int]] = {
    16: frozenset({4}), 21: frozenset({4}), 22: frozenset({4}), 84: frozenset({4}),
    85: frozenset({3, 4}),
}
INT_FIELDS = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2",
              "param3", "param4", "x", "y", "z", "mission_type")
"""MISSION_ITEM_INT field names (after target_system/target_component), in message order."""


class ItemValueError(ValueError):
    """A value no mission may hold; ``field`` names it, ``index`` the item when known."""

    def __init__(self, field: str, message: str, *, index: int | None = None) -> None:
        self.field = field
        self.index = index
        super().__init__(message)


def e7_to_deg(value_e7: int) -> float:
    """degE7 integer to float degrees (the nearest double to value * 1e-7)."""
    return value_e7 / 1e7


def _to_e7(value_deg: float, limit: float, field: str) -> int:
    if not (isinstance(value_deg, int | float) and math.isfinite(value_deg)):
        raise ItemValueError(field, f"{field} must be a finite number, got {value_deg!r}")
    if abs(value_deg) > limit:
        raise ItemValueError(field, f"{field} {value_deg} outside [-{limit:g}, {limit:g}]")
    # round(), never int(): int() truncates and moves a point by up to 1.1 cm (mavwp, MAVProxy).
    return round(value_deg * 1e7)


def lat_to_e7(lat_deg: float, field: str = "latitude") -> int:
    """Latitude in degrees to degE7, rounded; raises ItemValueError outside [-90, 90]."""
    return _to_e7(lat_deg, 90.0, field)


def lon_to_e7(lon_deg: float, field: str = "longitude") -> int:
    """Longitude in degrees to degE7, rounded; raises ItemValueError outside [-180, 180]."""
    return _to_e7(lon_deg, 180.0, field)


def sanitize_params(command: int, params: tuple[float, float, float, float]
                    ) -> tuple[float, float, float, float]:
    """Replace NaN by 0 in every param slot where the autopilot would reject it."""
    allowed = NAN_ALLOWED.get(command, frozenset())
    return tuple(  # type: ignore[return-value]
        0.0 if (math.isnan(p) and i + 1 not in allowed) else float(p)
        for i, p in enumerate(params)
    )


def _check_int(field: str, value: object, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ItemValueError(field, f"{field} must be an integer, got {value!r}")
    if not low <= value <= high:
        raise ItemValueError(field, f"{field} {value} outside [{low}, {high}]")
    return value


def wire_float(field: str, value: object, *, nan_ok: bool = False) -> float:
    """``value`` as a float the wire's float32 fields carry: finite (NaN only if ``nan_ok``)
    and within float32 range (``FLOAT32_MAX``, about 3.4e38).

    The one range rule for param1..param4 and z of every item, for the home altitude and for
    any request number that ends up in an item; a double beyond it would overflow when packed.
    Raises ItemValueError naming ``field``.
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ItemValueError(field, f"{field} must be a number, got {value!r:.40}")
    try:
        value = float(value)
        struct.pack("<f", value)  # exactly what packing MISSION_ITEM_INT does
    except OverflowError:
        raise ItemValueError(field, f"{field} {value:.6g} does not fit the wire's float32 "
                             f"(|value| <= {FLOAT32_MAX:.7g})") from None
    if math.isinf(value) or (math.isnan(value) and not nan_ok):
        raise ItemValueError(field, f"{field} must be finite here, got {value}")
    return value


def wire_int32(field: str, value: float) -> int:
    """A raw param5/param6 (x/y of an item without a position) rounded to the int32 that
    MISSION_ITEM_INT carries; raises ItemValueError naming ``field`` if it is not finite or
    outside int32."""
    if not math.isfinite(value):
        raise ItemValueError(field, f"{field} must be finite, got {value}")
    rounded = round(value)
    if not INT32_MIN <= rounded <= INT32_MAX:
        raise ItemValueError(field, f"{field} {value:.6g} outside int32 [{INT32_MIN}, "
                             f"{INT32_MAX}] (a raw param of a command without a position)")
    return rounded


@dataclass(frozen=True, slots=True)
class MissionItem:
    """A MISSION_ITEM_INT without the target ids; immutable and validated on creation.

    ``x``/``y`` are lat/lon in degE7 when the command has a location (see ``positional``),
    else the raw int32 param5/param6. ``z`` is the altitude in metres in ``frame`` (0 AMSL,
    3 above home, 10 above terrain) or the raw param7. Frames are canonical (0, 2, 3, 10); use
    ``from_int_fields`` to read superseded 5/6/11. NaN params only where ``NAN_ALLOWED`` says.
    """

    seq: int
    frame: int
    command: int
    current: int = 0
    autocontinue: int = 1
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    mission_type: int = 0

    def __post_init__(self) -> None:
        _check_int("seq", self.seq, 0, 65535)
        _check_int("command", self.command, 0, 65535)
        _check_int("current", self.current, 0, 1)
        _check_int("autocontinue", self.autocontinue, 0, 1)
        _check_int("mission_type", self.mission_type, 0, 2)
        if self.frame not in CANONICAL_FRAMES:
            raise ItemValueError("frame", f"unsupported frame {self.frame!r} "
                                 f"({frame_name(self.frame)}); expected one of 0, 2, 3, 10")
        allowed = NAN_ALLOWED.get(self.command, frozenset())
        for i in range(1, 5):
            name = f"param{i}"
            object.__setattr__(self, name, wire_float(name, getattr(self, name),
                                                      nan_ok=i in allowed))
        object.__setattr__(self, "z", wire_float("z", self.z))
        self._check_xy()

    def _check_xy(self) -> None:
        if self.positional:
            _check_int("x", self.x, -900_000_000, 900_000_000)
            _check_int("y", self.y, -1_800_000_000, 1_800_000_000)
        else:
            _check_int("x", self.x, INT32_MIN, INT32_MAX)
            _check_int("y", self.y, INT32_MIN, INT32_MAX)

    @property
    def positional(self) -> bool:
        """True when x/y/z are a position (lat/lon degE7, altitude in ``frame``)."""
        return has_location(self.command, self.frame)

    @property
    def params(self) -> tuple[float, float, float, float]:
        """param1..param4."""
        return (self.param1, self.param2, self.param3, self.param4)

    @property
    def lat_deg(self) -> float:
        """x as degrees (meaningful for positional items)."""
        return e7_to_deg(self.x)

    @property
    def lon_deg(self) -> float:
        """y as degrees (meaningful for positional items)."""
        return e7_to_deg(self.y)

    def to_int_fields(self) -> dict[str, int | float]:
        """The MISSION_ITEM_INT fields by name (``INT_FIELDS``), ready for ``*_send``."""
        return {name: getattr(self, name) for name in INT_FIELDS}

    @classmethod
    def from_int_fields(cls, fields: Mapping[str, int | float]) -> MissionItem:
        """Build from MISSION_ITEM_INT fields (a dict or a decoded message's ``to_dict()``).

        Superseded frames 5/6/11 become 0/3/10; extra keys (target ids, mavpackettype) are
        ignored; raises ItemValueError naming the field.
        """
        values = {}
        for name in INT_FIELDS:
            if name not in fields:
                raise ItemValueError(name, f"missing field {name!r}")
            values[name] = fields[name]
        values["frame"] = canonical_frame(values["frame"])  # type: ignore[arg-type]
        return cls(**values)  # type: ignore[arg-type]
