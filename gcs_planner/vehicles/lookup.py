"""Which ``FirmwareProfile`` a vehicle gets: by firmware, then by airframe."""

from __future__ import annotations

from collections.abc import Mapping

from gcs_planner.mavlink_ids import Firmware
from gcs_planner.vehicles.airframes import Airframe, parse_airframe
from gcs_planner.vehicles.ardupilot import ARDUCOPTER, ARDUPLANE
from gcs_planner.vehicles.generic import GENERIC
from gcs_planner.vehicles.profile import FirmwareProfile
from gcs_planner.vehicles.px4 import PX4

__all__ = ["PROFILES", "ALL_PROFILES", "profile_for", "stored_altitude"]

PROFILES: Mapping[Firmware, FirmwareProfile] = {
    Firmware.ARDUPILOT: ARDUCOPTER, Firmware.GENERIC: GENERIC, Firmware.PX4: PX4}
"""Each firmware's profile when the airframe is not known: its multicopter."""

ALL_PROFILES: tuple[FirmwareProfile, ...] = (ARDUCOPTER, ARDUPLANE, PX4, GENERIC)

# ArduPlane flies fixed wings and QuadPlanes (pymavlink maps VTOL types 19-21 to its modes);
# PX4's and the spec's modes do not depend on the airframe, and only their multicopter is
# modelled.
_BY_AIRFRAME: Mapping[tuple[Firmware, Airframe], FirmwareProfile] = {
    (Firmware.ARDUPILOT, Airframe.PLANE): ARDUPLANE,
    (Firmware.ARDUPILOT, Airframe.VTOL): ARDUPLANE,
}


def profile_for(firmware: Firmware | str | int,
                airframe: Airframe | str | int | None = None) -> FirmwareProfile:
    """The facts of ``firmware`` (a Firmware, its name or MAV_AUTOPILOT number) on
    ``airframe`` (an Airframe, ``"copter"``/``"plane"``/``"vtol"``, a HEARTBEAT MAV_TYPE, or
    None: the firmware's multicopter).

    Raises
    ------
    ValueError
        An unknown firmware or airframe name.
    """
    if isinstance(firmware, str):
        fw = Firmware.parse(firmware)
    else:
        fw = Firmware.of_autopilot(int(firmware))
    frame = parse_airframe(airframe)
    if frame is None:
        return PROFILES[fw]
    return _BY_AIRFRAME.get((fw, frame), PROFILES[fw])


def stored_altitude(z: float, firmware: Firmware) -> float:
    """The altitude a vehicle holds, and reads back, after ``z`` was sent (``wire_altitude``):
    ArduPilot whole centimetres, PX4 and generic vehicles the float32 itself."""
    return PROFILES[Firmware(firmware)].stored_altitude(z)
