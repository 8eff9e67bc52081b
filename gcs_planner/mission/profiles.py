"""Firmware profiles: moved to ``gcs_planner.vehicles``, which is their home; the names stay
importable from here for the modules that use them."""

from __future__ import annotations

# Submodules, never the package: importing gcs_planner.vehicles first loads this package.
from gcs_planner.vehicles.altitude import ardupilot_centimetres, wire_altitude
from gcs_planner.vehicles.ardupilot_modes import CopterMode
from gcs_planner.vehicles.lookup import PROFILES, stored_altitude
from gcs_planner.vehicles.modes import Px4Auto, Px4Main, px4_custom_mode, px4_mode
from gcs_planner.vehicles.profile import FirmwareProfile, FlightStart
from gcs_planner.vehicles.rates import ARDUCOPTER_RATES, PX4_RATES, FlightRates
from gcs_planner.vehicles.wire import (
    diff_items,
    from_vehicle_items,
    mission_warnings,
    to_vehicle_items,
)

__all__ = [
    "FirmwareProfile", "PROFILES", "FlightStart", "FlightRates", "CopterMode", "Px4Main",
    "Px4Auto", "px4_custom_mode", "px4_mode", "to_vehicle_items", "from_vehicle_items",
    "diff_items", "mission_warnings", "wire_altitude", "stored_altitude",
    "ardupilot_centimetres", "ARDUCOPTER_RATES", "PX4_RATES",
]
