"""A simple kinematic flight of a copter through a mission: straight legs at the mission's
speed, takeoff and landing in place (``plane.PlaneFlight`` flies a fixed wing).

Terrain-frame items (MAV_FRAME_GLOBAL_TERRAIN_ALT) follow the vehicle's own terrain when it
has a database (``Flight.follow``), as ArduCopter does: the target moves along the straight
line from where the leg starts to the waypoint in a frame whose height is above terrain
(``AC_WPNav::set_wp_destination`` converts the origin to height above terrain), and the
terrain under the vehicle is added (``AC_WPNav::get_terrain_offset``). Without a height
there the leg cannot start (``ModeAuto::wp_start``: ``set_wp_destination_loc`` fails) and
``terrain_missing`` is set for the vehicle's failsafe.

Ground contact (``Flight.ground``), as ArduPilot SITL's ``Aircraft::update_position``: a leg
(not the descent of a landing) that takes the vehicle below the ground stops it there, the
altitude clamped to the ground, ground speed 0; ``hit`` records the descent rate for the
vehicle's "SIM Hit ground" and the vehicle stays where it is (``wrecked``) until it is given
something else to fly. It reports no item reached meanwhile.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

from gcs_planner.link.mav import mavlink
from gcs_planner.mission.commands import (
    DO_CHANGE_SPEED,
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
from gcs_planner.mission.track import item_alt_amsl
from gcs_planner.terrain.dem import HeightSource
from gcs_planner.vehicles.rates import ARDUCOPTER_RATES, FlightRates

__all__ = ["Phase", "TrackSample", "Flight", "TerrainDatum", "Ground"]

TerrainDatum = Callable[[float, float], "float | None"]
"""(lat_deg, lon_deg) -> the AMSL altitude a terrain-frame altitude of 0 means there, from
the vehicle's own terrain database; None when it has no height there."""
Ground = Callable[[float, float], "float | None"]
"""(lat_deg, lon_deg) -> the AMSL height of the simulated ground there; None: no ground."""
_GROUND_MARGIN_M = 0.01  # below the ground by more than this: contact (not rounding)

_M_PER_DEG = 111_319.49  # WGS84 equatorial metres per degree; legs are short (NOTES 2.6)
_FLY_TO = frozenset({NAV_WAYPOINT, NAV_LOITER_UNLIM, mavlink.MAV_CMD_NAV_LOITER_TURNS,
                     mavlink.MAV_CMD_NAV_LOITER_TIME, mavlink.MAV_CMD_NAV_LOITER_TO_ALT,
                     mavlink.MAV_CMD_NAV_SPLINE_WAYPOINT})
_LANDS = frozenset({NAV_LAND, NAV_RETURN_TO_LAUNCH})
_TERRAIN_FRAMES = frozenset({FRAME_TERRAIN, FRAME_TERRAIN_INT})


class Phase(Enum):
    """What the simulated vehicle is doing."""

    GROUND = "ground"
    MISSION = "mission"
    HOLD = "hold"  # loiter at the end of the mission or after an unlimited loiter
    LANDED = "landed"


@dataclass(frozen=True, slots=True)
class TrackSample:
    """One physics step: simulated time (s), position, and the item being flown."""

    t_s: float
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    seq: int


class Flight:
    """Flies ``items`` (vehicle numbering) from ``home``; ``step`` returns reached seqs.

    Horizontal and vertical motion share one straight 3-D line per leg (what the planner's
    clearance check assumes), flown as ArduCopter's waypoint navigation flies it: at the
    horizontal speed unless the climb or descent at the firmware's vertical rates
    (``rates``) needs longer (measured on SITL: descents at WPNAV_SPEED_DN to the tenth of a
    second, climbs at WPNAV_SPEED_UP). Takeoff climbs vertically at the takeoff rate; a
    landing descends at the descent rate, the last ``land_slow_m`` at the landing rate. With
    ``follow`` set, terrain-frame items fly above the vehicle's terrain instead of ``terrain``
    (which stays the ground it lands on).
    """

    def __init__(self, home: Home, *, speed_m_s: float = 10.0,
                 rates: FlightRates = ARDUCOPTER_RATES,
                 terrain: HeightSource | None = None) -> None:
        self.home, self.terrain = home, terrain
        self.lat, self.lon, self.alt = home.lat_deg, home.lon_deg, home.alt_amsl_m
        self.speed_m_s, self.rates = speed_m_s, rates
        self.phase = Phase.GROUND
        self.items: tuple[MissionItem, ...] = ()
        self.seq = 0
        self.t_s = 0.0
        self.track: list[TrackSample] = []
        self._landing = False
        self._from_ground = False
        self.follow: TerrainDatum | None = None
        self.terrain_missing = False  # a terrain-frame item found no terrain height
        self.ground: Ground | None = None
        self.wrecked = False  # stopped in the ground by a contact, until the next start
        self.hit: float | None = None  # descent rate (m/s, down) of a contact not yet told
        self.velocity_ned = (0.0, 0.0, 0.0)  # m/s over the last step

    @property
    def on_ground(self) -> bool:
        return self.phase in (Phase.GROUND, Phase.LANDED)

    @property
    def moves_in_hold(self) -> bool:
        """A copter hovers when it holds: ``step`` has nothing to do (a plane circles)."""
        return False

    @property
    def landed_state(self) -> int:
        """MAV_LANDED_STATE as a copter reports it: TAKEOFF until the takeoff item's altitude
        is reached from the ground, LANDING while descending onto the ground, ON_GROUND."""
        if self.on_ground:
            return mavlink.MAV_LANDED_STATE_ON_GROUND
        if self.phase is Phase.MISSION and self.seq < len(self.items):
            command = self.items[self.seq].command
            if command == NAV_TAKEOFF and self._from_ground:
                return mavlink.MAV_LANDED_STATE_TAKEOFF
            if command in _LANDS and self._landing:
                return mavlink.MAV_LANDED_STATE_LANDING
        return mavlink.MAV_LANDED_STATE_IN_AIR

    def start(self, items: tuple[MissionItem, ...], seq: int) -> None:
        """Begin flying ``items`` at ``seq`` (from the ground or from where it is)."""
        self._from_ground = self.on_ground
        self.items, self.seq, self.phase = items, seq, Phase.MISSION
        self._landing = self.wrecked = False

    def hold(self) -> None:
        """Stop where it is: in the air it hovers (HOLD), on the ground it stays."""
        if self.phase is Phase.MISSION:
            self.phase = Phase.HOLD

    def step(self, dt_s: float) -> list[int]:
        """Advance ``dt_s`` simulated seconds; the seqs reached meanwhile, in order."""
        self.t_s += dt_s
        reached: list[int] = []
        budget = dt_s
        before = (self.lat, self.lon, self.alt)
        while self.phase is Phase.MISSION and budget > 0 and len(reached) < 50 \
                and not self.wrecked:
            if self.seq >= len(self.items):
                self.phase = Phase.HOLD
                break
            budget, done = self._advance(self.items[self.seq], budget)
            if self._into_ground(before, dt_s):
                break
            if not done:
                break
            reached.append(self.seq)
            if self.items[self.seq].positional:  # took off (DO_ items do not lift it)
                self._from_ground = False
            if self.phase is Phase.MISSION:
                self.seq += 1
        self._velocity(before, dt_s)
        if self.phase is not Phase.GROUND:
            self.track.append(TrackSample(self.t_s, self.lat, self.lon, self.alt, self.seq))
        return reached

    def _into_ground(self, before: tuple[float, float, float], dt_s: float) -> bool:
        """Stop in the ground when a leg went below it (a landing's descent excepted)."""
        if self.ground is None or self.phase is not Phase.MISSION or self._landing:
            return False
        ground = self.ground(self.lat, self.lon)
        if ground is None or not math.isfinite(ground) or self.alt >= ground - _GROUND_MARGIN_M:
            return False
        self.hit = (before[2] - self.alt) / dt_s if dt_s > 0 else 0.0
        self.alt, self.wrecked = ground, True
        return True

    def _velocity(self, before: tuple[float, float, float], dt_s: float) -> None:
        if dt_s <= 0:
            return
        north = (self.lat - before[0]) * _M_PER_DEG
        east = (self.lon - before[1]) * _M_PER_DEG * math.cos(math.radians(self.lat))
        self.velocity_ned = (north / dt_s, east / dt_s, (before[2] - self.alt) / dt_s)

    def _advance(self, item: MissionItem, budget: float) -> tuple[float, bool]:
        """Spend up to ``budget`` s on ``item``; (time left, item reached)."""
        cmd = item.command
        follow = self.follow is not None and item.frame in _TERRAIN_FRAMES
        if cmd == NAV_TAKEOFF:
            up = self.rates.takeoff_m_s
            if follow:
                return self._follow_to(self.lat, self.lon, item.z, budget, self.speed_m_s, up)
            return self._move(self.lat, self.lon, self._alt_of(item), budget, self.speed_m_s, up)
        if cmd in _FLY_TO:
            lat, lon = self._where(item)
            if follow:
                left, done = self._follow_to(lat, lon, item.z, budget, self.speed_m_s)
            else:
                left, done = self._move(lat, lon, self._alt_of(item), budget, self.speed_m_s)
            if done and cmd == NAV_LOITER_UNLIM:
                self.phase = Phase.HOLD
            return left, done
        if cmd in _LANDS:
            return self._land(item, budget)
        if cmd == DO_CHANGE_SPEED and item.param2 > 0:
            self.speed_m_s = item.param2
        return budget, True

    def _land(self, item: MissionItem, budget: float) -> tuple[float, bool]:
        if item.command == NAV_RETURN_TO_LAUNCH:
            lat, lon, ground = self.home.lat_deg, self.home.lon_deg, self.home.alt_amsl_m
        else:
            (lat, lon), ground = self._where(item), self._alt_of(item)
        if not self._landing:
            budget, arrived = self._move(lat, lon, self.alt, budget, self.speed_m_s)
            if not arrived:
                return budget, False
            self._landing = True
        slow = ground + self.rates.land_slow_m
        if self.alt > slow:
            budget, above = self._move(lat, lon, slow, budget, self.speed_m_s)
            if not above:
                return budget, False
        budget, down = self._move(lat, lon, ground, budget, self.speed_m_s,
                                  down=self.rates.land_m_s)
        if down:
            self.phase = Phase.LANDED
        return budget, down

    def _where(self, item: MissionItem) -> tuple[float, float]:
        if item.x == 0 and item.y == 0:  # ArduPilot: 0/0 means "here"
            return self.lat, self.lon
        return item.lat_deg, item.lon_deg

    def _alt_of(self, item: MissionItem) -> float:
        lat, lon = self._where(item)
        alt = item_alt_amsl(item, self.home, self.terrain, lat_deg=lat, lon_deg=lon)
        return self.alt if math.isnan(alt) else alt

    def _move(self, lat: float, lon: float, alt: float, budget: float, speed: float,
              up: float | None = None, down: float | None = None) -> tuple[float, bool]:
        f, left = self._progress(lat, lon, alt - self.alt, budget, speed, up, down)
        if f == 1.0:
            self.lat, self.lon, self.alt = lat, lon, alt
            return left, True
        self.lat += f * (lat - self.lat)
        self.lon += f * (lon - self.lon)
        self.alt += f * (alt - self.alt)
        return 0.0, False

    def _progress(self, lat: float, lon: float, climb: float, budget: float, speed: float,
                  up: float | None = None, down: float | None = None) -> tuple[float, float]:
        """Fraction of the straight line to (lat, lon, +climb) flown in ``budget`` s, and the
        time left over when it is all flown: the line takes its horizontal length at
        ``speed`` or its climb at ``up`` (descent at ``down``; default the leg rates),
        whichever is longer."""
        north = (lat - self.lat) * _M_PER_DEG
        east = (lon - self.lon) * _M_PER_DEG * math.cos(math.radians(self.lat))
        up = self.rates.climb_m_s if up is None else up
        down = self.rates.descent_m_s if down is None else down
        duration = max(math.hypot(north, east) / speed, climb / up, -climb / down)
        if duration <= budget:
            return 1.0, budget - duration
        return budget / duration, 0.0

    def _follow_to(self, lat: float, lon: float, agl_m: float, budget: float,
                   speed: float, up: float | None = None) -> tuple[float, bool]:
        """Fly towards (lat, lon) at ``agl_m`` above the vehicle's terrain: the height above
        terrain changes linearly along the line (``AC_WPNav::update_wpnav``); the terrain
        under the new position is then added. Sets ``terrain_missing`` (and holds) when the
        vehicle has no terrain height here."""
        assert self.follow is not None
        datum = self.follow(self.lat, self.lon)
        if datum is None:  # on the ground it stays there (the vehicle then disarms)
            self.terrain_missing = True
            self.phase = Phase.GROUND if self._from_ground else Phase.HOLD
            return 0.0, False
        agl = self.alt - datum
        f, left = self._progress(lat, lon, agl_m - agl, budget, speed, up)
        if f == 1.0:
            self.lat, self.lon = lat, lon
        else:
            self.lat, self.lon = self.lat + f * (lat - self.lat), self.lon + f * (lon - self.lon)
        here = self.follow(self.lat, self.lon)
        self.alt = (datum if here is None else here) + agl + f * (agl_m - agl)
        return left, f == 1.0
