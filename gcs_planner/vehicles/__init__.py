"""Every per-firmware and per-airframe fact, in one place: ArduCopter, ArduPlane, PX4 and the
generic MAVLink vehicle.

``profile_for(firmware, airframe)`` gives one ``FirmwareProfile``: flight modes (name <->
custom_mode, what each mode flies), how a mission is started, the home-row and
stored-altitude rules, what the vehicle's mission server accepts, its telemetry streams,
its parameters and their defaults, and how it arms, changes mode and reports. The facts are
data and import nothing of ``mission``: ``mission.wire`` builds and checks wire lists from
them (``to_vehicle_items``, ``diff_items``), and the simulator (``link.sim``) behaves by them.
"""

from gcs_planner.vehicles.airframes import Airframe, airframe_class, airframe_of
from gcs_planner.vehicles.altitude import ardupilot_centimetres, wire_altitude
from gcs_planner.vehicles.ardupilot import ARDUCOPTER, ARDUPLANE
from gcs_planner.vehicles.ardupilot_modes import CopterMode, PlaneMode, ardupilot_mode_names
from gcs_planner.vehicles.generic import GENERIC
from gcs_planner.vehicles.lookup import ALL_PROFILES, PROFILES, profile_for, stored_altitude
from gcs_planner.vehicles.modes import Px4Auto, Px4Main, px4_custom_mode, px4_mode
from gcs_planner.vehicles.profile import FirmwareProfile, FlightStart
from gcs_planner.vehicles.px4 import PX4
from gcs_planner.vehicles.rates import ARDUCOPTER_RATES, PX4_RATES, FlightRates

__all__ = [
    "ALL_PROFILES", "ARDUCOPTER", "ARDUCOPTER_RATES", "ARDUPLANE", "Airframe", "CopterMode",
    "FirmwareProfile", "FlightRates", "FlightStart", "GENERIC", "PROFILES", "PX4",
    "PX4_RATES", "PlaneMode", "Px4Auto", "Px4Main", "airframe_class", "airframe_of",
    "ardupilot_centimetres", "ardupilot_mode_names", "profile_for", "px4_custom_mode",
    "px4_mode", "stored_altitude", "wire_altitude",
]
