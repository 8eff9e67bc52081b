"""The stored-altitude rule: what a vehicle keeps, and reads back, of an altitude it is sent."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ardupilot_centimetres", "wire_altitude", "float32_altitude",
           "centimetre_altitude"]

_F32_100 = np.float32(100.0)


def ardupilot_centimetres(z: float) -> int:
    """What ArduPilot stores for an altitude received as float32 ``z``: ``(int32)(z * 100.0f)``,
    truncated (AP_Mission::mavlink_int_to_mission_cmd)."""
    return math.trunc(float(np.float32(z) * _F32_100))


def wire_altitude(z: float) -> float:
    """The float32 to send for altitude ``z`` so that what the vehicle stores is never lower.

    The nearest float32 can lie below ``z``, and ArduPilot truncates ``z * 100.0f`` to whole
    centimetres, which for one centimetre value in 18 gives the centimetre below. So: the
    smallest float32 >= z whose ArduPilot centimetres are >= ``ceil(z * 100)``; PX4 keeps that
    float32 itself. A value within one float32 step above a whole centimetre counts as that
    centimetre, so a value read back from a vehicle goes out again unchanged.
    """
    f = np.float32(z)
    if float(f) < z:
        f = np.nextafter(f, np.float32(np.inf))
    cm = math.ceil(z * 100.0)
    if (cm - 1) / 100.0 >= z - abs(float(np.spacing(f))):
        cm -= 1
    # up to the centimetre itself at once, then a step or two
    if ardupilot_centimetres(float(f)) < cm:
        f = max(f, np.float32(cm / 100.0))
    while ardupilot_centimetres(float(f)) < cm:
        f = np.nextafter(f, np.float32(np.inf))
    return float(f)


def float32_altitude(z: float) -> float:
    """PX4 and the spec: the vehicle keeps the float32 it was sent (``wire_altitude``)."""
    return float(np.float32(wire_altitude(z)))


def centimetre_altitude(z: float) -> float:
    """ArduPilot: whole centimetres (int32, truncated) of the float32 it was sent."""
    f = np.float32(wire_altitude(z))
    return float(np.float32(ardupilot_centimetres(float(f)) / 100.0))
