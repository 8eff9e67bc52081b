"""Airframes: which MAV_TYPEs fly a mission alike (copter, plane, VTOL)."""

from __future__ import annotations

from enum import Enum

__all__ = ["Airframe", "COPTER_TYPES", "PLANE_TYPES", "VTOL_TYPES", "airframe_of",
           "airframe_class", "parse_airframe"]

# MAV_TYPE numbers (common.xml); pymavlink is kept out of vehicles/ (a test checks them).
COPTER_TYPES = frozenset({2, 3, 4, 13, 14, 15, 29, 35})  # quad, coax, heli, hexa, octo, tri,
# dodeca, deca: what ArduCopter flies (pymavlink's mode_mapping_acm types)
PLANE_TYPES = frozenset({1})  # FIXED_WING: ArduPlane
VTOL_TYPES = frozenset({*range(19, 26), 47})  # VTOL_DUOROTOR .. VTOL_RESERVED5, GYRODYNE


class Airframe(Enum):
    """What flies a mission alike: a copter climbs in place and hovers, a plane keeps its
    airspeed (it takes off along its heading and circles where a copter would hover)."""

    COPTER = "copter"
    PLANE = "plane"
    VTOL = "vtol"


def airframe_of(mav_type: int) -> Airframe | None:
    """The airframe of a HEARTBEAT's MAV_TYPE; None for any other vehicle (rover, boat...)."""
    if mav_type in COPTER_TYPES:
        return Airframe.COPTER
    if mav_type in PLANE_TYPES:
        return Airframe.PLANE
    if mav_type in VTOL_TYPES:
        return Airframe.VTOL
    return None


def airframe_class(mav_type: int) -> str:
    """``copter``, ``plane``, ``vtol`` or the MAV_TYPE number: what flies a mission alike."""
    airframe = airframe_of(mav_type)
    return f"type {mav_type}" if airframe is None else airframe.value


def parse_airframe(value: Airframe | str | int | None) -> Airframe | None:
    """An airframe from its name (``"copter"``, ``"plane"``, ``"vtol"``), a MAV_TYPE number
    or an Airframe; None stays None. ValueError names the choices."""
    if value is None or isinstance(value, Airframe):
        return value
    if isinstance(value, bool):
        raise ValueError(f"airframe must be a name or a MAV_TYPE, got {value!r}")
    if isinstance(value, int):
        return airframe_of(value)
    try:
        return Airframe(value.strip().lower())
    except ValueError:
        raise ValueError(f"unknown airframe {value!r}; expected copter, plane or "
                         "vtol") from None
