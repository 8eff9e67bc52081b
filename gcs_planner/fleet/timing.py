"""How long a mission takes and where the vehicle is when: its flight as a timed trajectory.

The model copies the defaults of the mission's firmware on its airframe
(``vehicles.FlightRates``): the vertical takeoff at the takeoff rate, every leg at the
mission's cruise speed unless its climb or descent at the vertical rates needs longer
(ArduCopter's and PX4's waypoint navigation limit the vertical speed apart from the
horizontal), then a landing at the descent rate and, for its last metres, the landing rate;
every change of speed costs the ramp its acceleration and jerk allow (``_ramped``;
ArduCopter's). Corners are not modelled (none cost time measurably on SITL), nor an airframe
that cannot reach the mission's speed; the fleet schedule's timing margin covers the rest.

A plane (``Airframe.PLANE``) keeps its airspeed, so its flight is timed along the path it
flies (``mission.plane_track.plane_path``) at one ground speed: the mission's airspeed
(DO_CHANGE_SPEED, else AIRSPEED_CRUISE, within AIRSPEED_MIN..MAX) as true airspeed
(the airspeed times ``tas_factor`` of each leg's altitude, as SITL flew it; circles
``radius_factor`` wider than commanded). Its takeoff runs along the heading at that speed from the
first metre (lift-off speed taken as the ground speed) for ``LIFT_OFF_M`` and climbs out at
``CLIMB_OUT_DEG`` (SITL's, not the latest the clearance proof allows) to the takeoff's
altitude, then flies on to the next item; a straight leg slopes to its end's altitude, at
most at TECS_CLMB_MAX/TECS_SINK_MAX. A circle is joined at its tangent (from
inside it: straight out along the course) and flown in its direction (positive radius
clockwise) in ``RING_CHORDS`` chords a lap, climbing or sinking at ``CIRCLE_VZ_SHARE`` of
those rates; a NAV_LOITER_TO_ALT is left once at its altitude, where its tangent points at
the next item (at once when that lies within WP_LOITER_RAD of the centre), as ArduPlane
does. What it circles for good (NAV_LOITER_UNLIM, an RTL's circle over home at RTL_ALTITUDE,
the last item) is its hold: ``FlightProfile.hold_centre`` and ``hold_radius_m``, the whole
circle (see ``FlightProfile``). A landing glides at the ground speed to touchdown. The
plane's moves and the constants measured for them are ``plane_kinematics``'s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
import pymap3d
from numpy.typing import NDArray

from gcs_planner.fleet.plane_kinematics import FlownPlane
from gcs_planner.mission import Home, Mission
from gcs_planner.mission.commands import (
    DO_CHANGE_SPEED,
    NAV_LAND,
    NAV_LOITER_TO_ALT,
    NAV_LOITER_TURNS,
    NAV_LOITER_UNLIM,
    NAV_RETURN_TO_LAUNCH,
)
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.legs import LegKind
from gcs_planner.mission.plane_track import plane_path
from gcs_planner.mission.track import flight_track, track_array
from gcs_planner.planning.separation import Trajectory, trajectory_from_path
from gcs_planner.terrain.dem import HeightSource, Terrain
from gcs_planner.vehicles.airframes import Airframe, airframe_of
from gcs_planner.vehicles.flight_limits import (
    PlaneFlight,
    plane_limits,
    radius_factor,
    tas_factor,
)
from gcs_planner.vehicles.lookup import profile_for
from gcs_planner.vehicles.profile import FirmwareProfile
from gcs_planner.vehicles.rates import FlightRates

__all__ = ["LocalFrame", "FlightProfile", "fleet_frame", "flight_profile", "home_frame"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class LocalFrame:
    """The fleet's east/north/up frame, tangent at (``lat0``, ``lon0``, ``alt0``).

    Over a fleet's few kilometres the plane departs from the local vertical by metres far
    away, but two nearby points are displaced alike, so a pair's distances are kept to
    centimetres.
    """

    lat0: float
    lon0: float
    alt0: float

    def to_enu(self, lat_lon_alt: FloatArray) -> FloatArray:
        e, n, u = pymap3d.geodetic2enu(lat_lon_alt[:, 0], lat_lon_alt[:, 1],
                                       lat_lon_alt[:, 2], self.lat0, self.lon0, self.alt0)
        return np.column_stack((e, n, u))

    def to_geodetic(self, enu: FloatArray) -> tuple[float, float, float]:
        lat, lon, alt = pymap3d.enu2geodetic(float(enu[0]), float(enu[1]), float(enu[2]),
                                             self.lat0, self.lon0, self.alt0)
        return float(lat), float(lon), float(alt)


def fleet_frame(missions: Sequence[Mission]) -> LocalFrame:
    """The frame at the mean of the missions' homes."""
    homes = np.array([(m.home.lat_deg, m.home.lon_deg, m.home.alt_amsl_m)
                      for m in missions if m.home is not None])
    if homes.size == 0:
        raise ValueError("no mission has a home position")
    lat, lon, alt = homes.mean(axis=0)
    return LocalFrame(float(lat), float(lon), float(alt))


@dataclass(frozen=True, slots=True)
class FlightProfile:
    """One vehicle's modelled flight, time 0 at its departure (the takeoff's first metre).

    ``air`` runs from the pad to touchdown (or to where it holds for good, ``ends_airborne``);
    ``speed_m_s``/``vertical_m_s`` are its top horizontal and vertical speeds.

    The hold, for good from ``air``'s end: at ``hold_centre`` (east, north, up; None: the last
    point of ``air``), and anywhere within ``hold_radius_m`` of it horizontally: a plane
    circles there, a copter (0) hovers. The whole circle counts, at every instant: after
    minutes of circling its place on the circle is not known to better than the timing
    margin (a lap of 80 m is 20 s), so a lap-by-lap trajectory would claim what the model
    cannot keep, and would cost a vertex every second for good. The radius is the circle's
    and the sway its ring is proven clear over (``PlaneFlight.sway_m(90)``, 30 m), which
    holds SITL's flown 92-103 m of an 80 m circle.
    """

    name: str
    air: Trajectory
    ends_airborne: bool
    speed_m_s: float
    vertical_m_s: float
    hold_radius_m: float = 0.0
    hold_centre: FloatArray | None = None

    @property
    def duration_s(self) -> float:
        return float(self.air.t[-1] - self.air.t[0])


def flight_profile(name: str, mission: Mission, terrain: HeightSource,
                   frame: LocalFrame) -> FlightProfile:
    """The timed flight of ``mission`` (see the module docstring) in ``frame``."""
    if mission.home is None:
        raise ValueError(f"{name}: the mission has no home position")
    if airframe_of(mission.vehicle_type) is Airframe.PLANE:
        return _plane_profile(name, mission, terrain, frame)
    rates = profile_for(mission.firmware, mission.vehicle_type).rates
    home = mission.home
    track = flight_track(mission, terrain)
    points = [np.array((home.lat_deg, home.lon_deg, home.alt_amsl_m))]
    points += list(track_array(track))
    last = mission.items[-1].command
    # at rest: on the pad, atop the takeoff, at the last item (before any landing descent)
    stops = {0, 1, len(points) - 1}
    climb = [rates.takeoff_m_s] + [rates.climb_m_s] * (len(points) - 2)
    descent = [rates.descent_m_s] * (len(points) - 1)
    if last in (NAV_LAND, NAV_RETURN_TO_LAUNCH):
        end = points[-1]
        ground = (home.alt_amsl_m if last == NAV_RETURN_TO_LAUNCH
                  else terrain.height_at(float(end[0]), float(end[1])))
        slow = ground + rates.land_slow_m
        if end[2] > slow:
            points.append(np.array((end[0], end[1], slow)))
            climb.append(rates.climb_m_s)
            descent.append(rates.descent_m_s)
        points.append(np.array((end[0], end[1], ground)))
        climb.append(rates.climb_m_s)
        descent.append(rates.land_m_s)
        stops.add(len(points) - 1)
    enu = frame.to_enu(np.array(points))
    keep = np.concatenate(([True], np.any(np.abs(np.diff(enu, axis=0)) > 1e-6, axis=1)))
    legs_kept = keep[1:]
    air = trajectory_from_path(enu[keep], mission.cruise_speed_m_s, 0.0,
                               np.array(climb)[legs_kept], np.array(descent)[legs_kept])
    renumbered = np.cumsum(keep) - 1
    air = _ramped(air, {int(renumbered[i]) for i in stops}, rates)
    step = np.diff(air.positions, axis=0) / np.diff(air.t)[:, None]
    return FlightProfile(name, air, last == NAV_LOITER_UNLIM,
                         float(np.max(np.hypot(step[:, 0], step[:, 1]), initial=0.0)),
                         float(np.max(np.abs(step[:, 2]), initial=0.0)))


def _ramped(air: Trajectory, stops: set[int], rates: FlightRates) -> Trajectory:
    """``air`` with each leg lengthened by what its speed changes cost.

    Each leg is flown at one speed along it; where the speed changes (between legs, and at
    every vertex ``stops`` where the vehicle is at rest) the faster leg loses
    ``(dv / a + a / j) * dv / (2 v)``: the ramp of an acceleration ``a`` reached at jerk
    ``j``, for the leg's direction (the horizontal and vertical limits, each divided by the
    leg's share along that axis, whichever binds). Measured against ArduCopter SITL over a
    25 min flight at 10 m/s (``bench/trajectory_timing.py``): with the landing's LAND_SPEED,
    the lag against the model fell from 16.2 s to 2.8 s.
    """
    if None in (rates.accel_m_s2, rates.accel_z_m_s2, rates.jerk_m_s3, rates.jerk_z_m_s3):
        return air
    legs = np.diff(air.positions, axis=0)
    durations = np.diff(air.t)
    length = np.linalg.norm(legs, axis=1)
    speed = length / durations
    across, up = np.hypot(legs[:, 0], legs[:, 1]) / length, np.abs(legs[:, 2]) / length
    with np.errstate(divide="ignore"):
        accel = np.minimum(rates.accel_m_s2 / across, rates.accel_z_m_s2 / up)
        jerk = np.minimum(rates.jerk_m_s3 / across, rates.jerk_z_m_s3 / up)
    extra = np.zeros_like(durations)

    def change(leg: int, dv: float) -> None:
        extra[leg] += (dv / accel[leg] + accel[leg] / jerk[leg]) * dv / (2.0 * speed[leg])

    n = durations.size
    for vertex in range(n + 1):
        before, after = vertex - 1, vertex
        if vertex in stops or vertex in (0, n):
            if before >= 0:
                change(before, speed[before])
            if after < n:
                change(after, speed[after])
        elif speed[before] != speed[after]:
            faster = before if speed[before] > speed[after] else after
            change(faster, abs(speed[before] - speed[after]))
    t = air.t[0] + np.concatenate(([0.0], np.cumsum(durations + extra)))
    return Trajectory(t, air.positions)


def home_frame(mission: Mission) -> LocalFrame:
    """The frame at the mission's home (one vehicle's own)."""
    return fleet_frame([mission])


def _plane_profile(name: str, mission: Mission, terrain: HeightSource,
                   frame: LocalFrame) -> FlightProfile:
    """A plane's timed flight along its flown legs (module docstring)."""
    firmware = profile_for(mission.firmware, mission.vehicle_type)
    flight = plane_limits(firmware).flight
    # plane_path reads heights only (height_at), which every HeightSource has
    legs = plane_path(mission, cast(Terrain, terrain), flight)
    if not legs:
        raise ValueError(f"{name}: the plane's mission flies no leg")
    # each leg at the ground speed SITL flies at its altitude (the climb limit is planned
    # with the higher TAS_FACTOR; timing wants the likely speed, not the bound)
    airspeed = _airspeed(mission, firmware, flight)
    speed = airspeed * tas_factor(legs[0].end[2])
    items = {p.wire_seq: mission.items[p.seq] for p in flight_track(mission, terrain)}
    home = cast(Home, mission.home)  # flight_profile has checked it

    def enu(point: tuple[float, float, float]) -> FloatArray:
        return frame.to_enu(np.array([point]))[0]

    fly = FlownPlane(enu(legs[0].start), speed, flight)
    hold: FloatArray | None = None
    radius = flight.loiter_radius_m
    for i, leg in enumerate(legs):
        end = enu(leg.end)
        after = legs[i + 1] if i + 1 < len(legs) else None
        speed = fly.speed = airspeed * tas_factor(leg.end[2])
        if leg.kind is LegKind.TAKEOFF:
            fly.take_off(end)
        elif leg.kind is LegKind.LOITER:
            item = items[leg.to_seq]
            radius, sense = _circle_of(item, flight)
            if item.command == NAV_RETURN_TO_LAUNCH:  # at RTL_ALTITUDE (-1: as it came)
                radius, sense = flight.loiter_radius_m, 1.0
                if flight.rtl_alt_m >= 0:
                    end[2] = enu((home.lat_deg, home.lon_deg,
                                  home.alt_amsl_m + flight.rtl_alt_m))[2]
                else:
                    end[2] = fly.here[2]
            radius *= radius_factor(leg.end[2])  # it flies circles wider than commanded
            theta = fly.join(end, radius, sense)
            if item.command in (NAV_LOITER_UNLIM, NAV_RETURN_TO_LAUNCH) or after is None:
                fly.orbit(end, radius, sense, theta, None)
                hold = end
                break
            if item.command == NAV_LOITER_TO_ALT:
                to = enu(after.end)[:2]
                near = float(np.hypot(*(to - end[:2]))) < flight.loiter_radius_m
                fly.orbit(end, radius, sense, theta, None if near else to)
            else:  # LOITER_TURNS (param1 turns) or LOITER_TIME (param1 s), then on
                turns = item.param1 if item.command == NAV_LOITER_TURNS else (
                    item.param1 * speed / (2.0 * math.pi * radius))
                fly.orbit(end, radius, sense, theta, None, sweep=2.0 * math.pi * max(turns, 0))
        elif after is not None and after.kind is LegKind.LOITER and after.to_seq == leg.to_seq:
            continue  # the leg to a circle: joined at its tangent, not flown to its centre
        else:
            fly.line(end)
            if leg.kind is LegKind.LANDING:
                break
    else:  # the mission ends on a waypoint: ArduPlane circles there
        centre, radius = fly.here.copy(), flight.loiter_radius_m
        fly.orbit(centre, radius, 1.0, fly.join(centre, radius, 1.0), None)
        hold = centre
    air = fly.trajectory()
    step = np.diff(air.positions, axis=0) / np.diff(air.t)[:, None]
    return FlightProfile(
        name, air, hold is not None,
        max(speed, float(np.max(np.hypot(step[:, 0], step[:, 1]), initial=0.0))),
        float(np.max(np.abs(step[:, 2]), initial=0.0)),
        radius + flight.sway_m(90.0) if hold is not None else 0.0, hold)


def _airspeed(mission: Mission, firmware: FirmwareProfile, flight: PlaneFlight) -> float:
    """The airspeed the mission flies: its first DO_CHANGE_SPEED of airspeed (type 0), else
    AIRSPEED_CRUISE, held within AIRSPEED_MIN..AIRSPEED_MAX as ArduPlane holds it."""
    speed = next((item.param2 for item in mission.items if item.command == DO_CHANGE_SPEED
                  and item.param1 == 0 and item.param2 > 0), flight.airspeed_m_s)
    params = firmware.params
    try:
        low, high = float(params.default("AIRSPEED_MIN")), float(params.default("AIRSPEED_MAX"))
    except KeyError:
        return float(speed)
    return float(min(max(speed, low), high))


def _circle_of(item: MissionItem, flight: PlaneFlight) -> tuple[float, float]:
    """A loiter item's radius (param2 of LOITER_TO_ALT, else param3; 0: WP_LOITER_RAD) and
    sense (1 clockwise for a positive radius, -1 anticlockwise)."""
    raw = item.param2 if item.command == NAV_LOITER_TO_ALT else item.param3
    if not (raw and math.isfinite(raw)):
        return flight.loiter_radius_m, 1.0
    return abs(raw), (1.0 if raw > 0 else -1.0)
