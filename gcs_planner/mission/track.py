"""Where a mission flies: AMSL positions of its flight items and the legs between them.

The legs are the track's consecutive pairs plus, for every DO_JUMP, the leg it flies from the
last position before it back to its target, so ``mission_clearance`` judges every line the
vehicle can fly, and ``mission_legs`` reports each (``mission.legs.LegReport``). A leg to an
item in frame 10 (MAV_FRAME_GLOBAL_TERRAIN_ALT) is not a straight line in AMSL: ArduPilot
flies it at a height above its own terrain database that changes linearly along the leg
(``terrain.terrain_follow``), and that flown profile is what ``mission_clearance`` judges.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from gcs_planner.errors import InputError
from gcs_planner.mission.commands import (
    DO_JUMP,
    FRAME_RELATIVE,
    FRAME_TERRAIN,
    NAV_LAND,
    NAV_RETURN_TO_LAUNCH,
    NAV_VTOL_LAND,
    NAV_WAYPOINT,
    command_name,
)
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.legs import (
    LegReport,
    climb_angles_deg,
    leg_kinds,
    reports_from_clearance,
)
from gcs_planner.mission.model import Home, Mission
from gcs_planner.terrain.dem import HeightSource, Terrain
from gcs_planner.vehicles.lookup import profile_for

if TYPE_CHECKING:  # the exact check is compiled (numba): loaded only when a leg is checked
    from gcs_planner.terrain.clearance import PathClearance
    from gcs_planner.terrain.terrain_follow import VehicleTerrain
    from gcs_planner.vehicles.flight_limits import PlaneFlight

__all__ = ["TrackPoint", "TrackLeg", "item_alt_amsl", "flight_track", "flight_legs",
           "track_array", "mission_clearance", "mission_legs", "follows_terrain",
           "terrain_frame_note", "plane_flight", "is_flown"]

# NAV_ROI (80) and NAV_PATHPLANNING (81) carry a location the vehicle does not fly to.
_NOT_FLOWN = frozenset({80, 81})


@dataclass(frozen=True, slots=True)
class TrackPoint:
    """One vertex of the flight track: the item that put the vehicle there and where it is.

    ``seq`` is the neutral item index (``mission.items[seq]``); ``wire_seq`` is the number
    the vehicle, files and every message use (ArduPilot: ``seq + 1``). ``agl_m`` is the
    height above the vehicle's terrain the item asks for (frame 10; NaN otherwise): the leg
    to it follows terrain.
    """

    seq: int
    command: int
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    wire_seq: int
    agl_m: float = math.nan


@dataclass(frozen=True, slots=True)
class TrackLeg:
    """Where a leg the vehicle flies runs, ``start`` to ``end``; ``jump`` for a DO_JUMP's leg
    back to its target (the track has it only once, however often it is flown). Its report,
    with the exact clearance, is a ``LegReport`` (``mission_legs``)."""

    start: TrackPoint
    end: TrackPoint
    jump: bool = False


def _ground(terrain: HeightSource | None, lat: float, lon: float) -> float:
    if terrain is None:
        return math.nan
    return terrain.height_at(lat, lon)


def item_alt_amsl(item: MissionItem, home: Home | None, terrain: HeightSource | None = None,
                  *, lat_deg: float | None = None, lon_deg: float | None = None,
                  seq_offset: int = 0) -> float:
    """Altitude AMSL (metres) of a positional item; NaN when it needs a DEM we lack.

    Frame 3 adds the home altitude (InputError without a home); frame 10 adds the DEM
    height at the item (or at ``lat_deg``/``lon_deg`` when the item says "here" with 0/0);
    frames 0 and 2 are AMSL (ArduPilot reads MISSION on a position as AMSL). The error
    names the item as ``item.seq + seq_offset`` (pass the profile's offset for a neutral
    item, 0 for a wire item).
    """
    if item.frame == FRAME_RELATIVE:
        if home is None:
            raise InputError(f"item {item.seq + seq_offset} is relative to home but the "
                             "mission has no home position", field="home")
        return home.alt_amsl_m + item.z
    if item.frame == FRAME_TERRAIN:
        lat = item.lat_deg if lat_deg is None else lat_deg
        lon = item.lon_deg if lon_deg is None else lon_deg
        return _ground(terrain, lat, lon) + item.z
    return item.z


def _flown(item: MissionItem) -> bool:
    return item.positional and item.command < 100 and item.command not in _NOT_FLOWN


def is_flown(item: MissionItem) -> bool:
    """True for an item the vehicle flies to (a NAV command with a position, not an ROI)."""
    return _flown(item)


def flight_track(mission: Mission, terrain: HeightSource | None = None
                 ) -> tuple[TrackPoint, ...]:
    """The vertices the vehicle flies through, in order (DO_JUMP loops are not followed).

    Starts at the first flight item (the climb above home is vertical). An item with lat/lon
    0/0 means "here" (ArduPilot), so takeoff climbs over home. LAND is approached at the
    previous altitude and its descent is not a leg; RTL flies home at the current altitude
    (the vehicle's RTL_ALT may differ). Frame-10 altitudes here are over ``terrain``;
    ``mission_clearance`` puts them over the vehicle's terrain.
    """
    home = mission.home
    offset = profile_for(mission.firmware, mission.vehicle_type).seq_offset
    here = (home.lat_deg, home.lon_deg) if home else None
    alt = agl = math.nan
    points: list[TrackPoint] = []
    for item in mission.items:
        wire = item.seq + offset
        if item.command == NAV_RETURN_TO_LAUNCH and home is not None and points:
            points.append(TrackPoint(item.seq, item.command, home.lat_deg, home.lon_deg, alt,
                                     wire))
            agl = math.nan
            continue
        if not _flown(item):
            continue
        if item.x == 0 and item.y == 0 and here is not None:
            lat, lon = here
        else:
            lat, lon = item.lat_deg, item.lon_deg
        if item.command not in (NAV_LAND, NAV_VTOL_LAND) or not points:
            alt = item_alt_amsl(item, home, terrain, lat_deg=lat, lon_deg=lon,
                                seq_offset=offset)
            agl = item.z if item.frame == FRAME_TERRAIN else math.nan
        points.append(TrackPoint(item.seq, item.command, lat, lon, alt, wire, agl))
        here = (lat, lon)
    return tuple(points)


def track_array(track: tuple[TrackPoint, ...]) -> NDArray[np.float64]:
    """(N, 3) array of (lat_deg, lon_deg, alt_amsl_m), the layout terrain.clearance takes.

    Raises InputError if an altitude is unknown (terrain frame without ground data).
    """
    arr = np.array([(p.lat_deg, p.lon_deg, p.alt_amsl_m) for p in track], dtype=np.float64)
    arr = arr.reshape(-1, 3)
    for p in track:
        if math.isnan(p.alt_amsl_m):
            raise InputError(f"item {p.wire_seq} {command_name(p.command)}: altitude above "
                             "terrain but no ground height there (DEM void or outside)",
                             field="terrain")
    return arr


def flight_legs(mission: Mission, track: tuple[TrackPoint, ...]) -> tuple[TrackLeg, ...]:
    """The legs of ``track`` in order, then one leg per DO_JUMP (repeat count not 0) from the
    last position before it to the first flown item at or after its target."""
    legs = [TrackLeg(a, b) for a, b in zip(track[:-1], track[1:], strict=True)]
    for item in mission.items:
        if item.command != DO_JUMP or item.param2 == 0:
            continue
        before = [p for p in track if p.seq < item.seq]
        after = [p for p in track if p.seq >= int(item.param1)]
        if before and after and after[0] is not before[-1]:
            legs.append(TrackLeg(before[-1], after[0], jump=True))
    return tuple(legs)


def follows_terrain(mission: Mission) -> bool:
    """True if some flown item is in frame 10, so that the vehicle follows its own terrain."""
    return any(_flown(item) and item.frame == FRAME_TERRAIN for item in mission.items)


def terrain_frame_note(mission: Mission, *, served: bool) -> str | None:
    """What the check of a frame-10 mission assumes about the vehicle's terrain (None: no
    frame-10 item, or the vehicle's terrain is ours because we ``served`` it)."""
    if served or not follows_terrain(mission):
        return None
    from gcs_planner.terrain.terrain_follow import DEFAULT_SPACING_M

    return (f"terrain frame: checked as ArduPilot flies it over this DEM served at "
            f"{DEFAULT_SPACING_M:g} m posts (TERRAIN_SPACING default, whole metres); if the "
            "vehicle's terrain comes from elsewhere (another ground station, its SD card) or "
            "another spacing, the check does not hold for it")


def _vehicle_heights(track: tuple[TrackPoint, ...], home: Home | None,
                     vehicle: VehicleTerrain) -> tuple[tuple[TrackPoint, ...], float]:
    """The track at the heights the vehicle flies, and its home offset (metres).

    A frame-10 point is at the vehicle's terrain there plus its ``agl_m``, plus the offset:
    home AMSL minus the vehicle's terrain at home, since the vehicle holds its terrain
    relative to home (``AP_Terrain::height_terrain_difference_home``); 0 without a home.
    """
    from gcs_planner.terrain.terrain_follow import vehicle_height

    offset = 0.0
    if home is not None:
        offset = home.alt_amsl_m - float(vehicle_height(vehicle, home.lat_deg, home.lon_deg))
        if not math.isfinite(offset):
            raise InputError("terrain frame: the vehicle's terrain has no height at home, so "
                             "it cannot follow terrain", field="terrain")
    lat = np.array([p.lat_deg for p in track])
    own = vehicle_height(vehicle, lat, np.array([p.lon_deg for p in track]))
    flown: list[TrackPoint] = []
    for i, p in enumerate(track):
        if not math.isnan(p.agl_m):
            p = dataclasses.replace(p, alt_amsl_m=float(own[i]) + offset + p.agl_m)
        elif p.command == NAV_RETURN_TO_LAUNCH and flown:  # home at the height it starts
            p = dataclasses.replace(p, alt_amsl_m=flown[-1].alt_amsl_m)
        flown.append(p)
    return tuple(flown), offset


def mission_clearance(mission: Mission, terrain: Terrain, *,
                      vehicle: VehicleTerrain | None = None
                      ) -> tuple[tuple[TrackLeg, ...], PathClearance | None]:
    """Every leg the mission flies (``flight_legs``) and its exact clearance above ``terrain``.

    Leg i of the clearance is ``legs[i]``; legs name their ends by item (``seq``) and wire seq
    (``wire_seq``). The takeoff and landing legs (``PathClearance.terminal``) are those at the
    ends of the track; a DO_JUMP leg never is one. The clearance is None when the track has
    fewer than two points.

    A leg to a frame-10 item is flown as ArduPilot flies it (``terrain.terrain_follow``):
    at the vehicle's terrain, ``vehicle`` (default: ``terrain`` served at
    ``TERRAIN_SPACING`` 100 m), plus a height above it linear along the leg, from the
    start's height above that terrain (its own ``agl_m``, or its AMSL altitude converted as
    ``AC_WPNav::set_wp_destination`` converts the origin) to the end's; the clearance is
    that profile's, exact, over ``terrain``. Frame-10 points in ``legs`` carry the flown
    altitude. Raises InputError for a track the check refuses (e.g. across the
    antimeridian) or an unknown altitude.
    """
    from gcs_planner.terrain.clearance import segment_clearance, terminal_legs
    from gcs_planner.terrain.terrain_follow import FollowedLegs, served_terrain, vehicle_height

    track = flight_track(mission, terrain)
    if len(track) < 2:
        return (), None
    follow, offset = follows_terrain(mission), 0.0
    if follow:
        vehicle = vehicle if vehicle is not None else served_terrain(terrain)
        track, offset = _vehicle_heights(track, mission.home, vehicle)
    points = track_array(track)
    legs = flight_legs(mission, track)
    index = {id(p): i for i, p in enumerate(track)}
    ends = np.array([(index[id(leg.start)], index[id(leg.end)]) for leg in legs])
    followed = None
    if follow and vehicle is not None:
        own = vehicle_height(vehicle, points[:, 0], points[:, 1]) + offset
        # the start of a leg to a frame-10 item, as high above the vehicle's terrain as it is
        start = np.array([p.agl_m for p in track])
        start = np.where(np.isnan(start), points[:, 2] - own, start)
        end = np.array([p.agl_m for p in track])
        agl = np.column_stack([start[ends[:, 0]], end[ends[:, 1]]])
        agl[np.isnan(agl[:, 1])] = np.nan
        followed = FollowedLegs(vehicle, agl, offset)
    try:
        terminal = np.append(terminal_legs(points), np.zeros(len(legs) - len(track) + 1, bool))
        return legs, segment_clearance(points[ends[:, 0]], points[ends[:, 1]], terrain,
                                       terminal=terminal, follow=followed)
    except ValueError as err:
        raise InputError(f"cannot check the mission's legs: {err}", field="track") from None


def plane_flight(mission: Mission) -> PlaneFlight | None:
    """How the mission's vehicle flies, if it is a plane (None: a copter or other)."""
    from gcs_planner.vehicles.airframes import Airframe, airframe_of

    if airframe_of(mission.vehicle_type) is not Airframe.PLANE:
        return None
    from gcs_planner.vehicles.flight_limits import plane_limits

    return plane_limits(profile_for(mission.firmware, mission.vehicle_type)).flight


def mission_legs(mission: Mission, terrain: Terrain, *,
                 route_legs: Sequence[LegReport] | None = None,
                 vehicle: VehicleTerrain | None = None) -> tuple[LegReport, ...]:
    """Every leg the mission flies (``mission_clearance``) with its exact clearance and kind,
    numbered by wire seq; () with fewer than two flight positions.

    A plane's mission is judged on the path a plane flies (``mission.plane_track``: its
    climb-out, swaths as wide as its turns swing, loiter circles), with its turns and climbs
    from that path. Legs between two waypoints are ``route`` legs; given the planner's
    reports of them
    (``route_legs``, in order), they take its turn and climb (those limits are judged on
    the planner's geometry); every other leg has no turn and the climb of its ends.
    """
    flight = plane_flight(mission)
    if flight is not None:
        from gcs_planner.mission.plane_track import plane_legs

        return plane_legs(mission, terrain, flight)
    legs, clearance = mission_clearance(mission, terrain, vehicle=vehicle)
    if clearance is None:
        return ()
    route = np.array([not leg.jump and leg.start.command == NAV_WAYPOINT
                      and leg.end.command == NAV_WAYPOINT for leg in legs])
    alts = np.array([(leg.start.alt_amsl_m, leg.end.alt_amsl_m) for leg in legs])
    turns = np.zeros(clearance.n_legs)
    climbs = climb_angles_deg(alts[:, 1] - alts[:, 0], clearance.horizontal_m)
    if route_legs is not None:
        if int(route.sum()) != len(route_legs):
            raise RuntimeError(f"the mission has {int(route.sum())} waypoint legs for "
                               f"{len(route_legs)} planned legs")  # a builder bug, not input
        turns[route] = [leg.turn_deg for leg in route_legs]
        climbs[route] = [leg.climb_deg for leg in route_legs]
    kinds = leg_kinds(clearance.terminal, route, jump=[leg.jump for leg in legs],
                      returns=[leg.end.command == NAV_RETURN_TO_LAUNCH for leg in legs])
    seqs = [(leg.start.wire_seq, leg.end.wire_seq) for leg in legs]
    return reports_from_clearance(clearance, seqs, alts, kinds, turn_deg=turns,
                                  climb_deg=climbs)

