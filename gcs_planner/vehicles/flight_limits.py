"""What an airframe can fly, from its profile's parameter defaults: a plane's cruise airspeed
and the steepest climb its TECS holds at it (ArduPlane: TECS_CLMB_MAX at AIRSPEED_CRUISE)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs_planner.planning.limits import ParamValue, VehicleParams
from gcs_planner.vehicles.profile import FirmwareProfile

__all__ = ["PlaneLimits", "plane_limits"]


@dataclass(frozen=True, slots=True)
class PlaneLimits:
    """A plane's cruise ``airspeed`` and its steepest climb ``climb_deg`` at that speed,
    ``climb_source`` the parameters it is derived from."""

    airspeed: ParamValue
    climb_deg: float
    climb_source: VehicleParams


def plane_limits(profile: FirmwareProfile) -> PlaneLimits:
    """The plane limits of ``profile`` (ArduPlane's AIRSPEED_CRUISE and TECS_CLMB_MAX):
    the climb angle is ``asin(climb rate / airspeed)``, TECS holding the airspeed."""
    defaults = profile.params
    airspeed = ParamValue("AIRSPEED_CRUISE", float(defaults.default("AIRSPEED_CRUISE")),
                          "m/s")
    climb = ParamValue("TECS_CLMB_MAX", float(defaults.default("TECS_CLMB_MAX")), "m/s")
    climb_deg = math.degrees(math.asin(min(1.0, climb.value / airspeed.value)))
    return PlaneLimits(airspeed, climb_deg, VehicleParams(profile.airframe.value,
                                                          (climb, airspeed)))
