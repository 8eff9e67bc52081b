"""The simulated vehicle's mission-protocol profiles, by firmware (NOTES 1.9, 1.12, 5.2).

Their home is ``gcs_planner.vehicles`` (``MissionProtocol``): what each mission server
validates, accepts and stores, and its timers. ``SimConfig.profile`` takes one of these; the
vehicle's other facts (modes, telemetry, parameters, arming) come from the firmware's
``FirmwareProfile`` for the configured airframe.
"""

from __future__ import annotations

from gcs_planner.mavlink_ids import Firmware
from gcs_planner.vehicles.ardupilot import ARDUPILOT_PROTOCOL
from gcs_planner.vehicles.generic import GENERIC_PROTOCOL
from gcs_planner.vehicles.lookup import profile_for
from gcs_planner.vehicles.modes import px4_custom_mode
from gcs_planner.vehicles.protocol import MissionProtocol
from gcs_planner.vehicles.px4 import PX4_PROTOCOL

__all__ = ["VehicleProfile", "ARDUPILOT", "PX4", "GENERIC", "vehicle_profile",
           "px4_custom_mode"]

VehicleProfile = MissionProtocol
"""A firmware's mission-protocol behaviour (``vehicles.protocol.MissionProtocol``)."""
ARDUPILOT: VehicleProfile = ARDUPILOT_PROTOCOL
PX4: VehicleProfile = PX4_PROTOCOL
GENERIC: VehicleProfile = GENERIC_PROTOCOL


def vehicle_profile(name: str | Firmware) -> VehicleProfile:
    """``"ardupilot"``/``"px4"``/``"generic"`` (or a Firmware) to its profile; ValueError
    otherwise."""
    return profile_for(name).protocol
