"""How long a mission takes and where the vehicle is when: its flight as a timed trajectory.

The model copies the defaults of the mission's firmware on its airframe
(``vehicles.FlightRates``): the vertical takeoff at the takeoff rate, every leg at the
mission's cruise speed unless its climb or descent at the vertical rates needs longer
(ArduCopter's and PX4's waypoint navigation limit the vertical speed apart from the
horizontal), then a landing at the descent rate and, for its last metres, the landing rate;
every change of speed costs the ramp its acceleration and jerk allow (``_ramped``;
ArduCopter's). Corners are not modelled (none cost time measurably on SITL), nor an airframe
that cannot reach the mission's speed; the fleet schedule's timing margin covers the rest.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pymap3d
from numpy.typing import NDArray

from gcs_planner.mission import Mission
from gcs_planner.mission.commands import NAV_LAND, NAV_LOITER_UNLIM, NAV_RETURN_TO_LAUNCH
from gcs_planner.mission.track import flight_track, track_array
from gcs_planner.planning.separation import Trajectory, trajectory_from_path
from gcs_planner.terrain.dem import HeightSource
from gcs_planner.vehicles.lookup import profile_for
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

    ``air`` runs from the pad to touchdown (or to the loiter point, ``ends_airborne``);
    ``speed_m_s``/``vertical_m_s`` are its top horizontal and vertical speeds.
    """

    name: str
    air: Trajectory
    ends_airborne: bool
    speed_m_s: float
    vertical_m_s: float

    @property
    def duration_s(self) -> float:
        return float(self.air.t[-1] - self.air.t[0])


def flight_profile(name: str, mission: Mission, terrain: HeightSource,
                   frame: LocalFrame) -> FlightProfile:
    """The timed flight of ``mission`` (see the module docstring) in ``frame``."""
    if mission.home is None:
        raise ValueError(f"{name}: the mission has no home position")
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
