"""What an airframe can fly, from its profile's parameter defaults: a plane's cruise airspeed,
the steepest climb its TECS holds at it, and how far its flown path departs from the mission's
lines (``PlaneFlight``), as measured on ArduPlane SITL (May 2025 build, plane.parm).

Measured there (46.06 N, 1417 m AMSL, no wind; ``docs/missions.md`` "Fixed wing"):

- Airspeed 22 m/s (AIRSPEED_CRUISE) was 22.1, 23.4 and 25.4 m/s over the ground at 60, 600 and
  1477 m AMSL: the ISA density ratio rho0 / rho (``tas_factor``; real air gives its square
  root). We plan its climb with x1.193 (``TAS_FACTOR``, 26.2 m/s), which covers SITL up to
  1800 m AMSL and real air up to about 4000 m, so the plane climbs at least as steeply as
  planned there.
- It flies circles wider than commanded: 92, 97 and 103 m for 80 m at those altitudes
  (``radius_factor``).
- A climbing leg lags the altitude ArduPlane slopes between waypoints: 8-9 m at 2.6 m/s and
  11 m at 3.4 m/s, about 3.3 s of climb; we bound it by ``lag_s`` = 4 s of the leg's climb
  rate, reached within ``lag_s`` of flight and decaying after it.
- Turns: it turns inside WP_RADIUS before the waypoint and swings wide after it: 24 m beyond
  the next leg's line at a 90 deg turn, 72 m at 130 deg. ``sway_m`` bounds the sideways
  departure from a leg by the larger turn at its ends.
- NAV_TAKEOFF: a ground run of about 40 m, then a climb at about 21 deg (10-11 m/s) along the
  heading until the takeoff altitude. We bound it by a 60 m run and the planned climb angle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gcs_planner.planning.limits import ParamValue, VehicleParams
from gcs_planner.vehicles.profile import FirmwareProfile

__all__ = ["PlaneLimits", "PlaneFlight", "plane_limits", "TAS_FACTOR", "SWAY_TABLE",
           "ALT_SLOPE_MIN_M", "tas_factor", "radius_factor"]

TAS_FACTOR = 1.193
"""Ground speed over airspeed the climb limit is planned with: ``tas_factor`` at 1800 m."""


def tas_factor(alt_amsl_m: float) -> float:
    """Ground speed over airspeed in still air at ``alt_amsl_m``, as ArduPlane SITL flew it:
    the ISA density ratio rho0 / rho(h) (1.006 at 60 m, 1.060 at 600 m, 1.155 at 1477 m)."""
    return float((1.0 - 2.25577e-5 * min(max(alt_amsl_m, -500.0), 11_000.0)) ** -4.2559)


def radius_factor(alt_amsl_m: float) -> float:
    """Flown over commanded circle radius at ``alt_amsl_m``: a line through SITL's 1.150 at
    60 m, 1.218 at 590 m and 1.292 at 1477 m AMSL."""
    return 1.144 + 1.0e-4 * max(alt_amsl_m, 0.0)

SWAY_TABLE = ((0.0, 10.0), (90.0, 30.0), (135.0, 75.0), (180.0, 100.0))
"""(turn deg, sideways departure m): measured 24 m at 90 deg and 72 m at 130 deg, rounded up."""
ALT_SLOPE_MIN_M = 15.0
"""ArduPlane's ALT_SLOPE_MIN default (GLIDE_SLOPE_MIN before 4.7): a smaller change of
altitude between waypoints is targeted at once, not sloped along the leg."""


@dataclass(frozen=True, slots=True)
class PlaneFlight:
    """How a plane flies a mission, for the proof of its flown path (``mission.plane_track``).

    Speeds m/s, distances m. ``ground_speed_m_s`` is the airspeed times ``TAS_FACTOR`` (what
    its climb is planned with); ``climb_m_s``/``sink_m_s`` TECS_CLMB_MAX/TECS_SINK_MAX;
    ``loiter_radius_m`` WP_LOITER_RAD; ``rtl_alt_m`` RTL_ALTITUDE above home;
    ``roll_limit_deg`` ROLL_LIMIT_DEG; ``alt_slope_min_m`` ALT_SLOPE_MIN (a smaller
    change of altitude between waypoints is flown at once, not sloped).
    """

    airspeed_m_s: float
    climb_m_s: float
    sink_m_s: float
    loiter_radius_m: float
    rtl_alt_m: float
    roll_limit_deg: float = 65.0
    alt_slope_min_m: float = ALT_SLOPE_MIN_M
    lag_s: float = 4.0
    ground_run_m: float = 60.0

    @property
    def ground_speed_m_s(self) -> float:
        return self.airspeed_m_s * TAS_FACTOR

    @property
    def climb_deg(self) -> float:
        """The steepest climb over the ground: TECS_CLMB_MAX at the true airspeed."""
        return math.degrees(math.atan2(self.climb_m_s, self.ground_speed_m_s))

    @property
    def min_turn_radius_m(self) -> float:
        """The tightest level turn at the true airspeed and ROLL_LIMIT_DEG: v^2 / (g tan)."""
        return self.ground_speed_m_s ** 2 / (9.80665 * math.tan(math.radians(
            min(self.roll_limit_deg, 89.0))))

    @property
    def lag_m(self) -> float:
        """How far along a leg the climb lag builds up (``lag_s`` of flight)."""
        return self.lag_s * self.ground_speed_m_s

    def takeoff_run_m(self, climb_m: float) -> float:
        """Horizontal distance from the launch point to where NAV_TAKEOFF reaches
        ``climb_m`` above it, at the latest: the ground run and the steepest climb."""
        return self.ground_run_m + max(climb_m, 0.0) / math.tan(math.radians(self.climb_deg))

    @staticmethod
    def sway_m(turn_deg: float) -> float:
        """The most the plane departs sideways from a leg whose larger turn is ``turn_deg``."""
        turns, sways = zip(*SWAY_TABLE, strict=True)
        return float(np.interp(min(abs(turn_deg), 180.0), turns, sways))


@dataclass(frozen=True, slots=True)
class PlaneLimits:
    """A plane's cruise ``airspeed`` and its steepest climb ``climb_deg`` at that speed,
    ``climb_source`` the parameters it is derived from, ``flight`` how it flies."""

    airspeed: ParamValue
    climb_deg: float
    climb_source: VehicleParams
    flight: PlaneFlight


def plane_limits(profile: FirmwareProfile) -> PlaneLimits:
    """The plane limits of ``profile`` (ArduPlane's AIRSPEED_CRUISE, TECS_CLMB_MAX, ...):
    the climb angle is ``atan(climb rate / true airspeed)``, TECS holding the airspeed."""
    defaults = profile.params

    def value(name: str) -> float:
        return float(defaults.default(name))

    airspeed = ParamValue("AIRSPEED_CRUISE", value("AIRSPEED_CRUISE"), "m/s")
    climb = ParamValue("TECS_CLMB_MAX", value("TECS_CLMB_MAX"), "m/s")
    flight = PlaneFlight(airspeed.value, climb.value, value("TECS_SINK_MAX"),
                         value("WP_LOITER_RAD"), value("RTL_ALTITUDE"),
                         value("ROLL_LIMIT_DEG"), value("ALT_SLOPE_MIN"))
    return PlaneLimits(airspeed, flight.climb_deg,
                       VehicleParams(profile.airframe.value, (climb, airspeed)), flight)
