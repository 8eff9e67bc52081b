"""``PlaneFlight``: a fixed wing's kinematic flight, as ArduPlane SITL flew it (May 2025).

Measured there with plane.parm (AIRSPEED_CRUISE 22 m/s, WP_LOITER_RAD 80 m) from a home
heading north: armed in AUTO it takes off along the heading it points at, climbing at about
TECS_CLMB_MAX (5 m/s) until the takeoff altitude ("Takeoff complete"), then flies each leg
straight at its airspeed with the height changing evenly along the leg (ArduPlane slopes
the altitude between waypoints); RTL climbs or descends to RTL_ALTITUDE (100 m) above home
on the way there and circles it; a NAV_LAND glides straight from where the approach starts
to the landing point ("Landing glide slope") and stops there. It never hovers: where a
copter would hold, it circles (clockwise, ``loiter_radius_m``) around the point where it
began to hold, home after an RTL (SITL circled home at about 100 m). Turns take no time
and airspeed is ground speed (no wind); SITL's ground speed was 25.5 m/s at 1.4 km AMSL
(true airspeed).
"""

from __future__ import annotations

import math

from gcs_planner.link.sim.flight import Flight, Phase, TrackSample
from gcs_planner.mission.commands import (
    FRAME_TERRAIN,
    FRAME_TERRAIN_INT,
    NAV_LAND,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
)
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Home
from gcs_planner.terrain.dem import HeightSource
from gcs_planner.vehicles.rates import ARDUPLANE_RATES, FlightRates

__all__ = ["PlaneFlight"]

_M_PER_DEG = 111_319.49  # as flight.py: WGS84 equatorial metres per degree, short legs


class PlaneFlight(Flight):
    """Flies ``items`` as a fixed wing does (see the module docstring).

    ``heading_deg`` is where it points (north at boot, as SITL's ``--home ...,0``; then the
    course it last flew); ``rtl_alt_m`` the RTL altitude above home (RTL_ALTITUDE).
    """

    def __init__(self, home: Home, *, rates: FlightRates = ARDUPLANE_RATES,
                 terrain: HeightSource | None = None, rtl_alt_m: float = 100.0) -> None:
        airspeed = rates.airspeed_m_s if rates.airspeed_m_s is not None else 20.0
        super().__init__(home, speed_m_s=airspeed, rates=rates, terrain=terrain)
        self.heading_deg = 0.0
        self.rtl_alt_m = rtl_alt_m
        self._centre: tuple[float, float] | None = None  # lat, lon of the circle held
        self._radius_m = self._bearing = 0.0  # on it: distance and bearing (rad) from it

    @property
    def moves_in_hold(self) -> bool:
        """In the air a plane holding circles, so ``step`` moves it."""
        return self.phase is Phase.HOLD

    def start(self, items: tuple[MissionItem, ...], seq: int) -> None:
        super().start(items, seq)
        self._centre = None

    def hold(self) -> None:
        super().hold()
        self._centre = None

    def step(self, dt_s: float) -> list[int]:
        if self.phase is not Phase.HOLD:
            before = (self.lat, self.lon)
            reached = super().step(dt_s)
            self._turn(before)
            return reached
        self.t_s += dt_s
        before3 = (self.lat, self.lon, self.alt)
        self._circle(dt_s)
        self._velocity(before3, dt_s)
        self.track.append(TrackSample(self.t_s, self.lat, self.lon, self.alt, self.seq))
        return []

    def _turn(self, before: tuple[float, float]) -> None:
        """Point along the course just flown (turns take no time)."""
        north = (self.lat - before[0]) * _M_PER_DEG
        east = (self.lon - before[1]) * _M_PER_DEG * math.cos(math.radians(self.lat))
        if math.hypot(north, east) > 1e-3:
            self.heading_deg = math.degrees(math.atan2(east, north)) % 360.0

    def _circle(self, dt_s: float) -> None:
        """Clockwise around the point where the hold began (home after an RTL), spiralling
        out to ``loiter_radius_m`` at half the airspeed while it turns at the circle's rate."""
        r = max(self.rates.loiter_radius_m, 1.0)
        if self._centre is None:
            self._centre = (self.lat, self.lon)
            self._radius_m, self._bearing = 0.0, math.radians(self.heading_deg)
        self._radius_m = min(r, self._radius_m + 0.5 * self.speed_m_s * dt_s)
        self._bearing += self.speed_m_s * dt_s / r
        c_lat, c_lon = self._centre
        cos_lat = math.cos(math.radians(c_lat))
        self.lat = c_lat + self._radius_m * math.cos(self._bearing) / _M_PER_DEG
        self.lon = c_lon + self._radius_m * math.sin(self._bearing) / (_M_PER_DEG * cos_lat)
        self.heading_deg = (math.degrees(self._bearing) + 90.0) % 360.0

    def _advance(self, item: MissionItem, budget: float) -> tuple[float, bool]:
        if item.command == NAV_TAKEOFF:
            return self._take_off(item, budget)
        if item.command == NAV_RETURN_TO_LAUNCH:
            h = self.home
            left, done = self._move(h.lat_deg, h.lon_deg, h.alt_amsl_m + self.rtl_alt_m,
                                    budget, self.speed_m_s)
            if done:
                self.phase = Phase.HOLD  # circles over home
            return left, done
        return super()._advance(item, budget)

    def _take_off(self, item: MissionItem, budget: float) -> tuple[float, bool]:
        """Climb at the takeoff rate along the heading, at the airspeed, to the item's
        altitude (its lat/lon are ignored)."""
        target = self._alt_of(item)
        if self.follow is not None and item.frame in (FRAME_TERRAIN, FRAME_TERRAIN_INT):
            datum = self.follow(self.lat, self.lon)
            target = self.alt if datum is None else datum + item.z
        climb = target - self.alt
        if climb <= 0:
            return budget, True
        need = climb / self.rates.takeoff_m_s
        t = min(budget, need)
        ahead = self.speed_m_s * t
        heading = math.radians(self.heading_deg)
        self.lat += ahead * math.cos(heading) / _M_PER_DEG
        self.lon += ahead * math.sin(heading) / (_M_PER_DEG * math.cos(math.radians(self.lat)))
        if t >= need:
            self.alt = target
            return budget - need, True
        self.alt += self.rates.takeoff_m_s * t
        return 0.0, False

    def _land(self, item: MissionItem, budget: float) -> tuple[float, bool]:
        """Glide straight to the landing point (descending no faster than the sink rate)
        and stop there."""
        if item.command != NAV_LAND:
            return super()._land(item, budget)
        (lat, lon), ground = self._where(item), self._alt_of(item)
        self._landing = True
        budget, down = self._move(lat, lon, ground, budget, self.speed_m_s)
        if down:
            self.phase = Phase.LANDED
        return budget, down
