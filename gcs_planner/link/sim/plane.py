"""``PlaneFlight``: a fixed wing's kinematic flight, as ArduPlane SITL flew it (May 2025 build,
plane.parm: AIRSPEED_CRUISE 22 m/s, WP_RADIUS 50 m, WP_LOITER_RAD 80 m, NAVL1_PERIOD 15).

Every figure below was measured on SITL (docs/simulator.md "Fixed wing" says where):

- Ground speed is the airspeed (AIRSPEED_CRUISE, then DO_CHANGE_SPEED) times ``tas_factor``
  of the altitude: SITL flew 22 m/s at 22.1 m/s over the ground at 60 m AMSL, 23.4 at 600 m
  and 25.4 at 1477 m, which the ISA density ratio rho0 / rho(h) matches to 0.5 %.
- NAV_TAKEOFF along the heading it points at (``heading_deg``: SITL's ``--home`` heading,
  ``SimConfig.heading_deg``): a ground run of ``RUN_M`` (lift-off at ``LIFTOFF_M_S``), then a
  climb at ``CLIMB_OUT_DEG`` while the speed rises to ``CLIMB_OUT_SPEED`` x the cruise
  ground speed, until the item's altitude ("Takeoff complete").
- Altitude (TECS): the target is the next item's altitude, sloped along the leg when the leg
  changes it by ``ALT_SLOPE_MIN_M`` or more (ArduPlane's ALT_SLOPE_MIN, 15 m; smaller
  steps are flown at once); the plane follows the target with a lag of ``TECS_LAG_S``,
  at most ``rates.climb_m_s``/``rates.descent_m_s`` (TECS_CLMB_MAX/TECS_SINK_MAX, 5 m/s) on a
  leg, ``LOITER_VZ_M_S`` on a circle (banked, it made 3.3-3.5 m/s where 5 were asked).
- Legs: L1-style: it steers at the point ``L1_S`` of flight ahead on the line from the last
  item to the next, turning at most ``TURN_RATE_DEG_S``. A waypoint is reached within its
  param2 (the acceptance radius; 0: WP_RADIUS scaled by the turn angle, as
  ``AP_L1_Control::turn_distance``) or once past the line through it across the leg.
- Circles (NAV_LOITER_TO_ALT, NAV_LOITER_UNLIM): clockwise for a positive radius, joined at
  the tangent; the radius flown is the item's (param2, resp. param3; 0: WP_LOITER_RAD) times
  ``radius_factor`` of the altitude (ArduPlane scales it by its EAS2TAS squared: 92 m for
  80 at 60 m AMSL, 97 at 590 m, 103 at 1477 m). NAV_LOITER_TO_ALT ends within 5 m of its
  altitude when the course points within 10 deg at the next item (at once when that lies
  within WP_LOITER_RAD of the circle's centre); NAV_LOITER_UNLIM never ends.
- RTL climbs or descends to RTL_ALTITUDE above home on the straight way there and circles
  it; a NAV_LAND glides straight to the landing point and stops; holding (LOITER, the end of
  RTL) it circles ``loiter_radius_m`` around where it began (not re-measured).
"""

from __future__ import annotations

import math

from gcs_planner.link.mav import mavlink
from gcs_planner.link.sim.flight import Flight, Phase, TrackSample
from gcs_planner.mission.commands import (
    FRAME_TERRAIN,
    FRAME_TERRAIN_INT,
    NAV_LAND,
    NAV_LOITER_UNLIM,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
)
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Home
from gcs_planner.terrain.dem import HeightSource
from gcs_planner.vehicles.flight_limits import ALT_SLOPE_MIN_M, radius_factor, tas_factor
from gcs_planner.vehicles.rates import ARDUPLANE_RATES, FlightRates

__all__ = ["PlaneFlight"]

_M_PER_DEG = 111_319.49  # as flight.py: WGS84 equatorial metres per degree, short legs
_LOITER_TO_ALT = mavlink.MAV_CMD_NAV_LOITER_TO_ALT
_STEP_S = 0.05  # integration step (simulated s)

RUN_M = 14.0  # ground run to lift-off (SITL, home 486 m AMSL: 14 m in 2.5 s)
LIFTOFF_M_S = 11.2  # ground speed at lift-off (uniform acceleration over RUN_M)
CLIMB_OUT_DEG = 19.5  # climb angle over the ground after lift-off (SITL 18-20 deg)
CLIMB_OUT_SPEED = 1.16  # climb-out ground speed / cruise ground speed (SITL 27 vs 23.4 m/s)
CLIMB_OUT_TAU_S = 1.0  # time constant of the speed rising to it after lift-off
TECS_LAG_S = 3.0  # altitude lag behind the target (SITL: a 9.7 m step decayed with 2-3 s)
LOITER_VZ_M_S = 3.5  # climb and sink on a circle (SITL: 3.4 up, 3.3 down on average)
L1_S = 3.6  # L1 distance in seconds of flight: NAVL1_PERIOD 15 x damping 0.75 / pi
TURN_RATE_DEG_S = 24.0  # the fastest turn (a 45 deg bank at 23 m/s)
WP_RADIUS_M = 50.0  # plane.parm WP_RADIUS
LOITER_ALT_M = 5.0  # NAV_LOITER_TO_ALT: altitude reached within this
EXIT_DEG = 10.0  # NAV_LOITER_TO_ALT: leaves when the course is within this of the next item


def _wrap180(deg: float) -> float:
    return (deg + 180.0) % 360.0 - 180.0


class PlaneFlight(Flight):
    """Flies ``items`` as a fixed wing does (see the module docstring).

    ``heading_deg`` is where it points (at boot: ``heading_deg``, as SITL's ``--home ...,H``;
    then its course); ``rtl_alt_m`` the RTL altitude above home (RTL_ALTITUDE).
    """

    def __init__(self, home: Home, *, rates: FlightRates = ARDUPLANE_RATES,
                 terrain: HeightSource | None = None, rtl_alt_m: float = 100.0,
                 heading_deg: float = 0.0) -> None:
        airspeed = rates.airspeed_m_s if rates.airspeed_m_s is not None else 20.0
        super().__init__(home, speed_m_s=airspeed, rates=rates, terrain=terrain)
        self.heading_deg = heading_deg % 360.0
        self.rtl_alt_m = rtl_alt_m
        self._centre: tuple[float, float] | None = None  # lat, lon of the circle held
        self._radius_m = self._bearing = 0.0  # on it: distance and bearing (rad) from it
        self._ground_m_s = 0.0  # ground speed now (the takeoff run starts from rest)
        self._vz = 0.0  # climb rate now (m/s, up)
        self._prev: tuple[float, float, float] | None = None  # last nav point: lat, lon, alt
        self._started = -1  # the seq whose nav state below belongs to it
        self._circling = False

    @property
    def moves_in_hold(self) -> bool:
        """In the air a plane holding circles, so ``step`` moves it."""
        return self.phase is Phase.HOLD

    def start(self, items: tuple[MissionItem, ...], seq: int) -> None:
        super().start(items, seq)
        self._centre, self._started = None, -1

    def hold(self) -> None:
        super().hold()
        self._centre = None

    def step(self, dt_s: float) -> list[int]:
        if self.phase is not Phase.HOLD:
            before = (self.lat, self.lon)
            reached = super().step(dt_s)
            if self._straight_line:
                self._turn(before)
            return reached
        self.t_s += dt_s
        before3 = (self.lat, self.lon, self.alt)
        self._circle(dt_s)
        self._velocity(before3, dt_s)
        self.track.append(TrackSample(self.t_s, self.lat, self.lon, self.alt, self.seq))
        return []

    @property
    def _straight_line(self) -> bool:
        """Flying RTL or a landing: straight lines (``Flight._move``), course from the step."""
        return (self.phase is not Phase.GROUND and self.seq < len(self.items)
                and self.items[self.seq].command in (NAV_RETURN_TO_LAUNCH, NAV_LAND))

    def _turn(self, before: tuple[float, float]) -> None:
        """Point along the course just flown (straight-line moves turn in no time)."""
        north, east = self._offset(before[0], before[1], self.lat, self.lon)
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

    # --- the mission ---------------------------------------------------------------------
    def _advance(self, item: MissionItem, budget: float) -> tuple[float, bool]:
        if self._started != self.seq:
            self._started, self._circling = self.seq, False
        if item.command == NAV_TAKEOFF:
            return self._take_off(item, budget)
        if item.command in (NAV_WAYPOINT, _LOITER_TO_ALT, NAV_LOITER_UNLIM):
            return self._navigate(item, budget)
        if item.command == NAV_RETURN_TO_LAUNCH:
            h = self.home
            left, done = self._move(h.lat_deg, h.lon_deg, h.alt_amsl_m + self.rtl_alt_m,
                                    budget, self.speed_m_s)
            if done:
                self.phase = Phase.HOLD  # circles over home
            return left, done
        return super()._advance(item, budget)

    def _target_alt(self, item: MissionItem) -> float:
        """The item's altitude AMSL (terrain frames over the vehicle's terrain database)."""
        if self.follow is not None and item.frame in (FRAME_TERRAIN, FRAME_TERRAIN_INT):
            datum = self.follow(*self._where(item))
            return self.alt if datum is None else datum + item.z
        return self._alt_of(item)

    def _take_off(self, item: MissionItem, budget: float) -> tuple[float, bool]:
        """Ground run along the heading, then the climb-out, to the item's altitude (its
        lat/lon are ignored)."""
        target = self._target_alt(item)
        if self.alt >= target:
            return budget, True
        cruise = self.speed_m_s * tas_factor(self.alt) * CLIMB_OUT_SPEED
        accel = LIFTOFF_M_S ** 2 / (2.0 * RUN_M)
        while budget > 1e-9:
            h = min(_STEP_S, budget)
            budget -= h
            airborne = self._ground_m_s >= LIFTOFF_M_S
            if airborne:
                rise = 1.0 - math.exp(-h / CLIMB_OUT_TAU_S)
                self._ground_m_s += (cruise - self._ground_m_s) * rise
                self._vz = self._ground_m_s * math.tan(math.radians(CLIMB_OUT_DEG))
            else:
                self._ground_m_s = min(LIFTOFF_M_S, self._ground_m_s + accel * h)
                self._vz = 0.0
            self._forward(self._ground_m_s * h)
            self.alt += self._vz * h
            if self.alt >= target:
                self.alt = target
                self._prev = (self.lat, self.lon, target)
                return budget, True
        return 0.0, False

    def _navigate(self, item: MissionItem, budget: float) -> tuple[float, bool]:
        """A waypoint leg or a circle, in steps of ``_STEP_S``."""
        lat, lon = self._where(item)
        final = self._target_alt(item)
        if self._prev is None:
            self._prev = (self.lat, self.lon, self.alt)
        while budget > 1e-9:
            h = min(_STEP_S, budget)
            budget -= h
            if item.command == NAV_WAYPOINT:
                done = self._leg_step(item, lat, lon, final, h)
            else:
                done = self._circle_step(item, lat, lon, final, h)
            if done:
                self._prev = (lat, lon, final)
                return budget, True
        return 0.0, False

    def _leg_step(self, item: MissionItem, lat: float, lon: float, final: float,
                  h: float) -> bool:
        p_lat, p_lon, p_alt = self._prev  # type: ignore[misc]
        leg_n, leg_e = self._offset(p_lat, p_lon, lat, lon)
        leg = math.hypot(leg_n, leg_e)
        pos_n, pos_e = self._offset(p_lat, p_lon, self.lat, self.lon)
        along = (pos_n * leg_n + pos_e * leg_e) / leg if leg > 1e-6 else leg
        target = final
        if abs(final - p_alt) >= ALT_SLOPE_MIN_M and leg > 1e-6:
            target = p_alt + (final - p_alt) * min(max(along / leg, 0.0), 1.0)
        speed = self.speed_m_s * tas_factor(self.alt)
        # L1: aim at the point L1_S of flight ahead along the line (the waypoint at the end)
        ahead = along + L1_S * speed
        if leg > 1e-6 and ahead < leg:
            aim_n, aim_e = leg_n * ahead / leg - pos_n, leg_e * ahead / leg - pos_e
        else:
            aim_n, aim_e = leg_n - pos_n, leg_e - pos_e
        self._fly(math.degrees(math.atan2(aim_e, aim_n)), speed, target, self.rates.climb_m_s,
                  self.rates.descent_m_s, h)
        to_n, to_e = self._offset(self.lat, self.lon, lat, lon)
        radius = item.param2 if item.param2 > 0 else WP_RADIUS_M * min(
            abs(self._next_turn_deg(lat, lon, leg_n, leg_e)), 90.0) / 90.0
        passed = leg > 1e-6 and (to_n * leg_n + to_e * leg_e) <= 0.0
        return passed or math.hypot(to_n, to_e) <= radius

    def _next_turn_deg(self, lat: float, lon: float, leg_n: float, leg_e: float) -> float:
        nxt = self._next_nav()
        if nxt is None:
            return 0.0
        n, e = self._offset(lat, lon, *self._where(nxt))
        if math.hypot(n, e) < 1e-3:
            return 0.0
        return _wrap180(math.degrees(math.atan2(e, n) - math.atan2(leg_e, leg_n)))

    def _next_nav(self) -> MissionItem | None:
        for item in self.items[self.seq + 1:]:
            if item.positional:
                return item
        return None

    def _circle_step(self, item: MissionItem, lat: float, lon: float, final: float,
                     h: float) -> bool:
        """Join and fly the item's circle; True when a NAV_LOITER_TO_ALT is done."""
        raw = item.param2 if item.command == _LOITER_TO_ALT else item.param3
        if raw == 0:
            raw = self.rates.loiter_radius_m
        sense = 1.0 if raw > 0 else -1.0  # positive: clockwise
        radius = max(abs(raw) * radius_factor(self.alt), 1.0)
        from_n, from_e = self._offset(lat, lon, self.lat, self.lon)
        d = math.hypot(from_n, from_e)
        out = math.degrees(math.atan2(from_e, from_n))  # bearing from the centre
        bend = math.degrees(math.acos(radius / d) if d >= radius else -math.acos(d / radius))
        speed = self.speed_m_s * tas_factor(self.alt)
        self._fly(out + sense * (90.0 + bend), speed, final, LOITER_VZ_M_S, LOITER_VZ_M_S, h)
        self._circling = self._circling or abs(d - radius) < 0.1 * radius
        if item.command != _LOITER_TO_ALT or not self._circling:
            return False
        if abs(self.alt - final) >= LOITER_ALT_M:
            return False
        nxt = self._next_nav()
        if nxt is None:
            return True
        n, e = self._offset(self.lat, self.lon, *self._where(nxt))
        c_n, c_e = self._offset(lat, lon, *self._where(nxt))
        if math.hypot(c_n, c_e) < self.rates.loiter_radius_m:
            return True
        return abs(_wrap180(math.degrees(math.atan2(e, n)) - self.heading_deg)) <= EXIT_DEG

    def _fly(self, want_deg: float, speed: float, target_alt: float, up: float, down: float,
             h: float) -> None:
        """One step: turn towards ``want_deg`` at the turn rate, fly ``speed`` ahead, and
        climb towards ``target_alt`` with the TECS lag, at most ``up``/``down``."""
        turn = max(-TURN_RATE_DEG_S * h, min(TURN_RATE_DEG_S * h,
                                              _wrap180(want_deg - self.heading_deg)))
        self.heading_deg = (self.heading_deg + turn) % 360.0
        self._ground_m_s = speed
        self._vz = max(-down, min(up, (target_alt - self.alt) / TECS_LAG_S))
        self._forward(speed * h)
        self.alt += self._vz * h

    def _forward(self, metres: float) -> None:
        heading = math.radians(self.heading_deg)
        self.lat += metres * math.cos(heading) / _M_PER_DEG
        self.lon += metres * math.sin(heading) / (_M_PER_DEG * math.cos(math.radians(self.lat)))

    @staticmethod
    def _offset(lat0: float, lon0: float, lat1: float, lon1: float) -> tuple[float, float]:
        """(north, east) metres from the first point to the second (short distances)."""
        return ((lat1 - lat0) * _M_PER_DEG,
                (lon1 - lon0) * _M_PER_DEG * math.cos(math.radians(lat0)))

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
