"""Turn a planned path (geodetic nodes, AMSL) into a neutral Mission for one firmware."""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass
from enum import Enum, IntEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gcs_planner.errors import InputError
from gcs_planner.geo import ceil_cm
from gcs_planner.mission.commands import (
    DO_CHANGE_SPEED,
    DO_LAND_START,
    FRAME_GLOBAL,
    FRAME_MISSION,
    FRAME_RELATIVE,
    FRAME_TERRAIN,
    NAV_LAND,
    NAV_LOITER_TO_ALT,
    NAV_LOITER_UNLIM,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
)
from gcs_planner.mission.items import MissionItem, lat_to_e7, lon_to_e7
from gcs_planner.mission.model import Firmware, Home, Mission
from gcs_planner.terrain.dem import HeightSource
from gcs_planner.vehicles.airframes import Airframe, airframe_of
from gcs_planner.vehicles.flight_limits import PlaneFlight, plane_limits
from gcs_planner.vehicles.lookup import profile_for

__all__ = ["AltitudeFrame", "Finish", "BuildOptions", "build_mission",
           "OPTION_RANGES"]

logger = logging.getLogger(__name__)


TAKEOFF_PITCH_DEG = 10.0
"""A plane's NAV_TAKEOFF param1, its least climb-out pitch (ArduPlane takes 4 deg for 0)."""


class AltitudeFrame(IntEnum):
    """Altitude frame of the positional items; values are MAV_FRAME numbers."""

    AMSL = FRAME_GLOBAL
    RELATIVE = FRAME_RELATIVE
    TERRAIN = FRAME_TERRAIN


class Finish(Enum):
    """What the vehicle does at the goal."""

    LAND = "land"
    RTL = "rtl"
    LOITER = "loiter"


# What a small UAV and its autopilot accept, metres and m/s: a takeoff beyond 10 km above
# home or a speed outside 0.1..100 m/s is a typo, not a plan (DO_CHANGE_SPEED, WPNAV limits).
OPTION_RANGES = {"takeoff_alt_m": (0.0, 10_000.0), "cruise_speed_m_s": (0.1, 100.0),
                 "acceptance_radius_m": (0.0, 1_000.0)}


@dataclass(frozen=True, slots=True)
class BuildOptions:
    """Builder options; every field has a default.

    ``takeoff_alt_m`` is above home; ``cruise_speed_m_s`` goes into DO_CHANGE_SPEED (ground
    speed) and the .plan header; ``acceptance_radius_m`` into each waypoint's param2.
    """

    frame: AltitudeFrame = AltitudeFrame.AMSL
    takeoff_alt_m: float = 30.0
    cruise_speed_m_s: float = 10.0
    acceptance_radius_m: float = 2.0
    finish: Finish = Finish.LAND
    firmware: Firmware = Firmware.ARDUPILOT
    vehicle_type: int = 2

    def __post_init__(self) -> None:
        for name, (low, high) in OPTION_RANGES.items():
            value = getattr(self, name)
            zero_ok = low == 0 and name == "acceptance_radius_m"
            if not (math.isfinite(value) and (value > low or (zero_ok and value == low))
                    and value <= high):
                low_text = f">= {low:g}" if zero_ok else f"> {low:g}"
                raise InputError(f"must be {low_text} and <= {high:g}, got {value:g}",
                                 field=name)
        object.__setattr__(self, "frame", AltitudeFrame(self.frame))
        object.__setattr__(self, "finish", Finish(self.finish))
        object.__setattr__(self, "firmware", Firmware(self.firmware))
        profile = profile_for(self.firmware, self.vehicle_type)
        if self.frame is AltitudeFrame.TERRAIN and FRAME_TERRAIN not in profile.positional_frames:
            raise InputError(f"the terrain frame (10) is ArduPilot-only; {profile.label} "
                             "rejects it", field="frame")


def _nodes_array(nodes: ArrayLike) -> NDArray[np.float64]:
    arr = np.array(nodes, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 2:
        raise InputError(f"path nodes must be (n >= 2, 3) lat/lon/alt, got {arr.shape}",
                         field="nodes")
    if not np.all(np.isfinite(arr)):
        raise InputError("path nodes must be finite", field="nodes")
    return arr


def _frame_z(alt_amsl: NDArray[np.float64], lat: NDArray[np.float64],
             lon: NDArray[np.float64], home: Home, options: BuildOptions,
             terrain: HeightSource | None) -> NDArray[np.float64]:
    """Altitudes in the chosen frame (AMSL as is, minus home, or minus the ground), rounded
    up to the centimetre: what files and ArduPilot store, never below what was planned."""
    base = _frame_base(lat, lon, home, options, terrain)
    return np.array([ceil_cm(float(a), float(b)) for a, b in zip(alt_amsl, base, strict=True)])


def _frame_base(lat: NDArray[np.float64], lon: NDArray[np.float64], home: Home,
                options: BuildOptions, terrain: HeightSource | None) -> NDArray[np.float64]:
    """What each altitude is measured from: 0 (AMSL), home, or the ground under it."""
    if options.frame is AltitudeFrame.AMSL:
        return np.zeros_like(lat)
    if options.frame is AltitudeFrame.RELATIVE:
        return np.full_like(lat, home.alt_amsl_m)
    if terrain is None:
        raise InputError("the terrain frame needs ground heights (a DEM)", field="terrain")
    ground = np.asarray(terrain.height(lat, lon), dtype=np.float64)
    if np.any(np.isnan(ground)):
        bad = int(np.flatnonzero(np.isnan(ground))[0])
        raise InputError(f"no ground height under path node {bad} (DEM void or outside)",
                         field="terrain")
    return ground


def build_mission(nodes: ArrayLike, home: Home, options: BuildOptions | None = None, *,
                  terrain: HeightSource | None = None, takeoff_heading_deg: float | None = None,
                  finish_alt_amsl: float | None = None,
                  landing: tuple[tuple[float, float], tuple[float, float, float]] | None = None
                  ) -> Mission:
    """Mission for a planned path: takeoff, speed, one waypoint per node, then the finish.

    A plane (``options.vehicle_type`` a fixed wing) takes off to ``takeoff_alt_m`` along
    ``takeoff_heading_deg`` (NAV_TAKEOFF at 10 deg pitch; ``mission.plane_start`` puts the
    first node at the top of that climb-out), circles up to the first node's altitude if it
    is higher (NAV_LOITER_TO_ALT) and flies on from there, so the first node gets no
    waypoint; at the goal it circles down to ``finish_alt_amsl`` if that is lower. Its speed
    is an airspeed, and its circles have the radius its path is proven with
    (``mission.plane_track``). A plane landing (``landing``: the approach point, lat, lon,
    and the touchdown, lat, lon and the height AMSL it aims at; ``mission.plane_landing``)
    ends DO_LAND_START, a waypoint at the approach point at ``finish_alt_amsl`` and NAV_LAND
    at the touchdown.

    Parameters
    ----------
    nodes : (n, 3) array_like
        Path nodes (lat_deg, lon_deg, alt_amsl_m) from start to goal, n >= 2.
    home : Home
        Launch position; relative altitudes are above ``home.alt_amsl_m``.
    options : BuildOptions, optional
        Frame, takeoff altitude, speed, acceptance radius, finish, firmware.
    terrain : HeightSource, optional
        Ground heights; required for the terrain frame (and for LAND in AMSL to put the
        land altitude on the ground rather than at the goal node).

    Returns
    -------
    Mission
        Neutral items (seq from 0); see ``wire.to_vehicle_items`` for the wire list.

    Raises
    ------
    InputError
        Bad nodes, a position out of range, or a DEM void under a terrain-frame node.
    """
    options = options if options is not None else BuildOptions()
    arr = _nodes_array(nodes)
    lat, lon, alt = arr[:, 0], arr[:, 1], arr[:, 2]
    z = _frame_z(alt, lat, lon, home, options, terrain)
    plane = _plane(options)
    try:
        if plane is None:
            specs = [_takeoff(home, options), _speed(options)]
        else:
            specs, lat, lon, z = _plane_start(lat, lon, z, alt, home, options, plane)
        if plane is not None:  # 0: ArduPlane turns within WP_RADIUS, as its path is proven
            options = dataclasses.replace(options, acceptance_radius_m=0.0)
        specs += [_waypoint(la, lo, zz, options) for la, lo, zz in zip(lat, lon, z, strict=True)]
        end_alt, end_z = float(alt[-1]), float(z[-1])
        if plane is not None and finish_alt_amsl is not None and finish_alt_amsl < end_alt - 0.5:
            end_alt = finish_alt_amsl  # it circles down over the goal, then finishes there
            end_z = float(_frame_z(np.array([end_alt]), lat[-1:], lon[-1:], home, options,
                                   terrain)[0])
            specs.append(_loiter_to_alt(lat[-1], lon[-1], end_z, plane, options))
        if plane is not None and landing is not None and options.finish is Finish.LAND:
            specs += _plane_landing(*landing[0], end_z, landing[1], options, home.alt_amsl_m)
        else:
            finish = _finish(lat[-1], lon[-1], end_alt, end_z, options, terrain)
            if plane is not None and finish["command"] == NAV_LOITER_UNLIM:
                finish["param3"] = plane.loiter_radius_m  # the radius proven
            specs.append(finish)
    except ValueError as err:
        raise InputError(str(err), field="nodes") from None
    items = tuple(MissionItem(seq=i, **spec) for i, spec in enumerate(specs))
    speed = options.cruise_speed_m_s
    return Mission(items, home, options.firmware, options.vehicle_type,
                   cruise_speed_m_s=speed, hover_speed_m_s=speed,
                   takeoff_heading_deg=takeoff_heading_deg if plane is not None else None)


def _plane_start(lat: NDArray[np.float64], lon: NDArray[np.float64], z: NDArray[np.float64],
                 alt: NDArray[np.float64], home: Home, options: BuildOptions,
                 plane: PlaneFlight) -> tuple[list[dict], NDArray[np.float64],
                                              NDArray[np.float64], NDArray[np.float64]]:
    """A plane's takeoff and airspeed items, the climbing circle over the first node when it
    is above the takeoff's top, and the nodes left to fly to."""
    specs = [{**_takeoff(home, options), "param1": TAKEOFF_PITCH_DEG},
             {**_speed(options), "param1": 0.0}]  # 0: airspeed
    if float(alt[0]) > home.alt_amsl_m + options.takeoff_alt_m + 0.5:
        specs.append(_loiter_to_alt(lat[0], lon[0], float(z[0]), plane, options))
    return specs, lat[1:], lon[1:], z[1:]


def _plane_landing(lat: float, lon: float, z: float,
                   touchdown: tuple[float, float, float], options: BuildOptions,
                   home_alt: float) -> list[dict]:
    """DO_LAND_START and the approach waypoint at (``lat``, ``lon``, ``z``), NAV_LAND at the
    ``touchdown`` (at its height AMSL; 0 above the vehicle's terrain in the terrain frame):
    the glide ArduPlane flies between them."""
    at = {"x": lat_to_e7(float(lat)), "y": lon_to_e7(float(lon))}
    start = {"frame": int(options.frame), "command": DO_LAND_START, **at, "z": 0.0}
    approach = _waypoint(lat, lon, z, options)
    if options.frame is AltitudeFrame.TERRAIN:
        z_land = 0.0
    else:  # ArduPlane glides to NAV_LAND's altitude, in the frame
        base = 0.0 if options.frame is AltitudeFrame.AMSL else home_alt
        z_land = ceil_cm(touchdown[2], base)
    land = {"frame": int(options.frame), "command": NAV_LAND, "param4": math.nan,
            "x": lat_to_e7(touchdown[0]), "y": lon_to_e7(touchdown[1]), "z": z_land}
    return [start, approach, land]


def _loiter_to_alt(lat: float, lon: float, z: float, plane: PlaneFlight,
                   options: BuildOptions) -> dict:
    # param2 the radius (proven), param1 0 (no heading wanted), param4 0 (leave from the
    # circle's edge towards the next item)
    return {"frame": int(options.frame), "command": NAV_LOITER_TO_ALT,
            "param2": plane.loiter_radius_m, "x": lat_to_e7(float(lat)),
            "y": lon_to_e7(float(lon)), "z": float(z)}


def _plane(options: BuildOptions) -> PlaneFlight | None:
    """How the mission's vehicle flies if it is a plane (None: it climbs in place)."""
    if airframe_of(options.vehicle_type) is not Airframe.PLANE:
        return None
    return plane_limits(profile_for(options.firmware, options.vehicle_type)).flight


def _takeoff(home: Home, options: BuildOptions) -> dict:
    z = options.takeoff_alt_m
    if options.frame is AltitudeFrame.AMSL:
        z += home.alt_amsl_m
    z = ceil_cm(z)
    # ArduPilot ignores NAV_TAKEOFF's lat/lon (send 0/0); PX4 wants the launch point.
    takeoff_here = profile_for(options.firmware, options.vehicle_type).takeoff_here
    x, y = (0, 0) if takeoff_here else (home.lat_e7, home.lon_e7)
    return {"frame": int(options.frame), "command": NAV_TAKEOFF, "param4": math.nan,
            "x": x, "y": y, "z": z}


def _speed(options: BuildOptions) -> dict:
    # param1 1 = ground speed, param3 -1 = throttle unchanged.
    return {"frame": FRAME_MISSION, "command": DO_CHANGE_SPEED, "param1": 1.0,
            "param2": options.cruise_speed_m_s, "param3": -1.0}


def _waypoint(lat: float, lon: float, z: float, options: BuildOptions) -> dict:
    return {"frame": int(options.frame), "command": NAV_WAYPOINT,
            "param2": options.acceptance_radius_m, "param4": math.nan,
            "x": lat_to_e7(float(lat)), "y": lon_to_e7(float(lon)), "z": float(z)}


def _finish(lat: float, lon: float, alt_amsl: float, z: float, options: BuildOptions,
            terrain: HeightSource | None) -> dict:
    if options.finish is Finish.RTL:
        return {"frame": FRAME_MISSION, "command": NAV_RETURN_TO_LAUNCH}
    position = {"frame": int(options.frame), "x": lat_to_e7(float(lat)),
                "y": lon_to_e7(float(lon))}
    if options.finish is Finish.LOITER:
        return {**position, "command": NAV_LOITER_UNLIM, "z": float(z)}
    # Both autopilots fly to the land point and descend until touchdown; z is the ground.
    ground = _land_ground(lat, lon, alt_amsl, options, terrain)
    return {**position, "command": NAV_LAND, "param4": math.nan, "z": ground}


def _land_ground(lat: float, lon: float, alt_amsl: float, options: BuildOptions,
                 terrain: HeightSource | None) -> float:
    if options.frame is not AltitudeFrame.AMSL:
        return 0.0
    if terrain is None:
        return ceil_cm(float(alt_amsl))
    ground = terrain.height_at(float(lat), float(lon))
    return ceil_cm(float(alt_amsl) if math.isnan(ground) else ground)
