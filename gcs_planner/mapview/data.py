"""What a map page shows, as the plain data the page's script draws (``page_data`` for one
vehicle, ``fleet_page_data`` for a fleet: one vehicle's data each, the same shape).

Everything comes from the one judged leg report (``mission.legs.Verdict``): the lowest
clearance is ``Verdict.min_clearance_m``, the figure ``plan --json`` and ``check --json``
give, and each item's clearance is that of the leg ending at it (as ``show``). The profile
under the map samples each leg on the straight line between its ends, for drawing only;
each leg's exact lowest point is one of its samples. A fleet's timed paths and pair minima
are the separation check's own (``app.map.fleet_view`` builds them), not redrawn here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from gcs_planner.airspace.model import Circle, Zone
from gcs_planner.mission.commands import (
    DO_LAND_START,
    NAV_LAND,
    NAV_LOITER_TIME,
    NAV_LOITER_TO_ALT,
    NAV_LOITER_TURNS,
    NAV_LOITER_UNLIM,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_VTOL_LAND,
    NAV_VTOL_TAKEOFF,
    command_name,
    frame_name,
)
from gcs_planner.mission.legs import LegReport, Verdict
from gcs_planner.mission.model import Mission
from gcs_planner.mission.track import TrackPoint, flight_track, item_alt_amsl
from gcs_planner.terrain.dem import Terrain
from gcs_planner.vehicles.lookup import profile_for

if TYPE_CHECKING:  # a route's page never loads the survey modules (shapely)
    from gcs_planner.survey.plan import SurveyPlan

__all__ = ["MapView", "FleetVehicle", "FleetPair", "FleetView", "page_data",
           "fleet_page_data", "vehicle_data", "PROFILE_SAMPLES", "COLOURS"]

PROFILE_SAMPLES = 4000  # samples of the whole profile at most (the page stays small)
# a fleet's vehicles, in request order: far apart in hue, none the verdicts' green or red
COLOURS = ("#1565c0", "#ef6c00", "#6a1b9a", "#00838f", "#ad1457", "#4e342e", "#37474f",
           "#9e9d24")
LOITERS = (NAV_LOITER_UNLIM, NAV_LOITER_TURNS, NAV_LOITER_TIME, NAV_LOITER_TO_ALT)


@dataclass(frozen=True, slots=True)
class MapView:
    """One page: ``mission`` as judged (``judged``) over ``terrain`` (None: no DEM, so no
    base layer, clearance or profile), with ``zones`` and the mission's rally points;
    ``title`` the request's or the file's name, ``dem_name`` the DEM's, ``tiles`` an online
    tile URL the user asked for (None: offline only), ``survey`` the plan's survey (None:
    a route)."""

    title: str
    mission: Mission
    judged: Verdict
    terrain: Terrain | None = None
    dem_name: str = ""
    zones: tuple[Zone, ...] = ()
    tiles: str | None = None
    survey: SurveyPlan | None = None


@dataclass(frozen=True, slots=True)
class FleetVehicle:
    """One vehicle of a fleet page: its plan's page (``view``), its departure hold and the
    timed path the separation check flies it on (``timed``: seconds after the fleet's start,
    lat, lon, alt AMSL per vertex; before the first it waits on the pad, after the last it has
    landed or holds there, ``ends_airborne``)."""

    name: str
    view: MapView
    delay_s: float
    timed: tuple[tuple[float, float, float, float], ...]
    ends_airborne: bool = False


@dataclass(frozen=True, slots=True)
class FleetPair:
    """A pair's least horizontal distance on the schedule (``horizontal_m``, the figure of
    ``plan --json``'s ``pairs``) at ``at_s``, each vehicle's position then (lat, lon, alt),
    the height difference then and the least one while closer than the minimum."""

    a: str
    b: str
    horizontal_m: float
    at_s: float
    vertical_m: float
    a_at: tuple[float, float, float]
    b_at: tuple[float, float, float]
    separated: bool
    vertical_within_m: float | None = None


@dataclass(frozen=True, slots=True)
class FleetView:
    """A fleet's page: every vehicle over the fleet's ``terrain``, the pairs, the minima."""

    title: str
    vehicles: tuple[FleetVehicle, ...]
    pairs: tuple[FleetPair, ...]
    separation_m: float
    vertical_separation_m: float
    terrain: Terrain | None = None
    dem_name: str = ""
    zones: tuple[Zone, ...] = ()
    tiles: str | None = None

    @property
    def min_clearance_m(self) -> float:
        """The fleet's lowest clearance: the least of its vehicles' (NaN: none known)."""
        lows = [v.view.judged.min_clearance_m for v in self.vehicles]
        known = [low for low in lows if not math.isnan(low)]
        return min(known) if known else math.nan


def _num(value: float, digits: int = 2) -> float | None:
    """JSON has no NaN: unknown is null; figures rounded for the page's size."""
    return round(float(value), digits) if math.isfinite(value) else None


def _positions(track: tuple[TrackPoint, ...]) -> dict[int, tuple[float, float]]:
    """Where the vehicle is at each wire seq of the track (items "here" at 0/0 resolved)."""
    return {p.wire_seq: (p.lat_deg, p.lon_deg) for p in track}


def _items(view: MapView, where: dict[int, tuple[float, float]]) -> list[dict[str, Any]]:
    mission, terrain = view.mission, view.terrain
    offset = profile_for(mission.firmware, mission.vehicle_type).seq_offset
    ending = {leg.to_seq: leg.min_clearance_m for leg in view.judged.legs if not leg.jump}
    rows = []
    for item in mission.items:
        seq = item.seq + offset
        lat = lon = None
        amsl = agl = math.nan
        if item.positional:
            lat, lon = where.get(seq, (item.lat_deg, item.lon_deg) if item.x or item.y
                                 else (None, None))
            amsl = item_alt_amsl(item, mission.home, terrain, seq_offset=offset)
            if (terrain is not None and lat is not None and lon is not None
                    and not math.isnan(amsl)):
                agl = amsl - terrain.height_at(lat, lon)
        rows.append({"seq": seq, "command": item.command, "name": command_name(item.command),
                     "frame": item.frame, "frame_name": frame_name(item.frame),
                     "lat": lat, "lon": lon, "z": item.z, "amsl": _num(amsl),
                     "agl": _num(agl), "clearance": _num(ending.get(seq, math.nan))})
    return rows


def _legs(view: MapView, where: dict[int, tuple[float, float]]) -> list[dict[str, Any]]:
    required = view.judged.required_m
    rows = []
    for leg in view.judged.legs:
        start = where.get(leg.from_seq) if leg.from_seq is not None else None
        end = where.get(leg.to_seq)
        rows.append({"leg": leg.index, "from": leg.from_seq, "to": leg.to_seq,
                     "kind": leg.kind.value, "status": leg.status(required).value,
                     "clearance": _num(leg.min_clearance_m, 3),
                     "at": None if math.isnan(leg.min_lat) else
                     [round(leg.min_lat, 7), round(leg.min_lon, 7)],
                     "start": None if start is None else list(start),
                     "end": None if end is None else list(end)})
    return rows


def _profile(view: MapView, where: dict[int, tuple[float, float]], samples: int
             ) -> dict[str, list[Any]]:
    """Clearance along the flown legs (not a DO_JUMP's way back): distance from the start
    (m), clearance (m), place and leg number per sample."""
    out: dict[str, list[Any]] = {"d": [], "c": [], "lat": [], "lon": [], "leg": []}
    terrain = view.terrain
    legs = [leg for leg in view.judged.legs if not leg.jump and leg.from_seq in where
            and leg.to_seq in where]
    if terrain is None or not legs:
        return out
    total = sum(leg.horizontal_m for leg in legs) or 1.0
    step = max(terrain.min_spacing_m, total / samples)
    along = 0.0
    for leg in legs:
        lat, lon, alt, fraction = _leg_samples(leg, where, step)
        clearance = alt - terrain.height(lat, lon)
        exact = math.isfinite(leg.min_clearance_m) and not leg.terminal
        if exact:  # the exact lowest point, where the report says it lies
            k = int(np.searchsorted(fraction, leg.min_fraction))
            fraction = np.insert(fraction, k, leg.min_fraction)
            lat, lon = np.insert(lat, k, leg.min_lat), np.insert(lon, k, leg.min_lon)
            clearance = np.insert(clearance, k, leg.min_clearance_m)
        out["d"] += [round(float(v), 1) for v in along + fraction * leg.horizontal_m]
        out["c"] += [_num(v) for v in clearance]
        out["lat"] += [round(float(v), 7) for v in lat]
        out["lon"] += [round(float(v), 7) for v in lon]
        out["leg"] += [leg.index] * len(lat)
        along += leg.horizontal_m
    return out


def _leg_samples(leg: LegReport, where: dict[int, tuple[float, float]], step_m: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    (lat0, lon0), (lat1, lon1) = where[leg.from_seq], where[leg.to_seq]  # type: ignore[index]
    count = max(2, int(math.ceil(leg.horizontal_m / step_m)) + 1)
    f = np.linspace(0.0, 1.0, count)
    return (lat0 + f * (lat1 - lat0), lon0 + f * (lon1 - lon0),
            leg.start_alt_m + f * (leg.end_alt_m - leg.start_alt_m), f)


def loiter_radius_m(mission: Mission, command: int, param2: float, param3: float) -> float:
    """The radius a loiter item circles at: its own (param3; NAV_LOITER_TO_ALT's param2),
    else the vehicle's WP_LOITER_RAD default (0: it has none, it holds over the point)."""
    own = param2 if command == NAV_LOITER_TO_ALT else param3
    if own and math.isfinite(own):
        return abs(own)
    try:
        return float(abs(profile_for(mission.firmware, mission.vehicle_type).params.default(
            "WP_LOITER_RAD")))
    except KeyError:  # a copter: no such parameter, it hovers over the point
        return 0.0


def _geometry(view: MapView, track: tuple[TrackPoint, ...]) -> dict[str, Any]:
    """Takeoff, landing (a plane's approach line from DO_LAND_START's waypoint to the
    touchdown) and every loiter circle at its radius, where the track puts them."""
    mission = view.mission
    items = {item.seq: item for item in mission.items}
    loiters, takeoff, landing = [], None, None
    for p in track:
        item = items[p.seq]
        place = {"seq": p.wire_seq, "lat": p.lat_deg, "lon": p.lon_deg,
                 "name": command_name(p.command)}
        if p.command in LOITERS:
            loiters.append({**place, "radius_m": loiter_radius_m(
                mission, p.command, item.param2, item.param3)})
        elif p.command in (NAV_TAKEOFF, NAV_VTOL_TAKEOFF) and takeoff is None:
            takeoff = place
        elif p.command in (NAV_LAND, NAV_VTOL_LAND):
            landing = {**place, "approach": _approach(mission, track, p)}
        elif p.command == NAV_RETURN_TO_LAUNCH and mission.home is not None:
            landing = {**place, "lat": mission.home.lat_deg, "lon": mission.home.lon_deg,
                       "approach": None}
    return {"loiters": loiters, "takeoff": takeoff, "landing": landing}


def _approach(mission: Mission, track: tuple[TrackPoint, ...], land: TrackPoint
              ) -> list[list[float]] | None:
    """A landing sequence's approach, DO_LAND_START's first waypoint to the touchdown."""
    starts = [item.seq for item in mission.items
              if item.command == DO_LAND_START and item.seq < land.seq]
    if not starts:
        return None
    before = [p for p in track if starts[-1] < p.seq < land.seq]
    if not before:
        return None
    return [[before[0].lat_deg, before[0].lon_deg], [land.lat_deg, land.lon_deg]]


def _zones(zones: tuple[Zone, ...]) -> list[dict[str, Any]]:
    rows = []
    for zone in zones:
        shape = zone.shape
        row: dict[str, Any] = {"name": zone.name, "keep": zone.keep.value,
                               "floor": zone.floor_m, "ceiling": zone.ceiling_m,
                               "alt_ref": zone.alt_ref.value}
        if isinstance(shape, Circle):
            row["circle"] = {"lat": shape.lat, "lon": shape.lon, "radius_m": shape.radius_m}
        else:
            row["polygon"] = [list(v) for v in shape.vertices]
        rows.append(row)
    return rows


def vehicle_data(view: MapView, *, samples: int = PROFILE_SAMPLES) -> dict[str, Any]:
    """One vehicle's part of a page: ``firmware``, ``required_m``, ``verdict``, ``lowest``
    (the plan's lowest clearance, exact, the leg and where; null without legs with ground
    data), ``home``, ``items``, ``path`` (the flight track's [lat, lon]), ``legs``,
    ``profile`` (at most ``samples`` samples) and ``geometry`` (takeoff, landing, loiters)."""
    track = flight_track(view.mission, view.terrain)
    where = _positions(track)
    mission, judged = view.mission, view.judged
    low = judged.lowest
    lowest = None if low is None else {
        "clearance_m": judged.min_clearance_m, "leg": low.index, "from": low.from_seq,
        "to": low.to_seq, "lat": low.min_lat, "lon": low.min_lon}
    home = mission.home
    return {
        "firmware": mission.firmware.name,
        "required_m": judged.required_m, "clearance_m": judged.clearance_m,
        "vertical_error_m": judged.vertical_error_m, "verdict": judged.status.value,
        "lowest": lowest,
        "home": None if home is None else {"lat": home.lat_deg, "lon": home.lon_deg,
                                           "amsl": home.alt_amsl_m},
        "items": _items(view, where),
        "path": [[p.lat_deg, p.lon_deg] for p in track],
        "legs": _legs(view, where), "profile": _profile(view, where, samples),
        "geometry": _geometry(view, track),
    }


def _rally(mission: Mission) -> list[dict[str, Any]]:
    return [{"lat": r.lat, "lon": r.lon, "alt_m": r.alt_m, "relative": r.relative}
            for r in mission.rally]


def page_data(view: MapView) -> dict[str, Any]:
    """The page's data: ``title``, ``dem``, ``zones``, ``rally``, ``tiles`` and the vehicle's
    (``vehicle_data``) beside them, and ``survey`` (``mapview.survey.survey_data``; None for
    a route); the base layer is added by the page."""
    survey = None
    if view.survey is not None:
        from gcs_planner.mapview.survey import survey_data

        survey = survey_data(view.survey)
    return {"title": view.title, "dem": view.dem_name, **vehicle_data(view),
            "zones": _zones(view.zones), "rally": _rally(view.mission), "tiles": view.tiles,
            "survey": survey}


def _timed(vehicle: FleetVehicle) -> dict[str, list[float]]:
    t, lat, lon, alt = (zip(*vehicle.timed, strict=True) if vehicle.timed
                        else ((), (), (), ()))
    return {"t": [round(v, 3) for v in t], "lat": [round(v, 7) for v in lat],
            "lon": [round(v, 7) for v in lon], "alt": [round(v, 2) for v in alt]}


def _pair(pair: FleetPair) -> dict[str, Any]:
    finite = math.isfinite(pair.horizontal_m)
    return {"a": pair.a, "b": pair.b, "horizontal_m": pair.horizontal_m if finite else None,
            "at_s": pair.at_s if finite else None,
            "vertical_m": pair.vertical_m if finite else None,
            "vertical_within_m": pair.vertical_within_m, "separated": pair.separated,
            "a_at": list(pair.a_at) if finite else None,
            "b_at": list(pair.b_at) if finite else None}


def fleet_page_data(fleet: FleetView) -> dict[str, Any]:
    """A fleet page's data: ``title``, ``dem``, ``zones``, ``rally``, ``tiles``,
    ``vehicles`` (each ``vehicle_data`` with ``name``, ``colour``, ``delay_s``, ``timed``
    and ``ends_airborne``) and ``fleet`` (the minima, the fleet's ``lowest_m``, ``end_s``
    and the ``pairs``)."""
    samples = max(500, PROFILE_SAMPLES // max(len(fleet.vehicles), 1))
    vehicles = []
    for k, v in enumerate(fleet.vehicles):
        vehicles.append({"name": v.name, "colour": COLOURS[k % len(COLOURS)],
                         "delay_s": v.delay_s, "timed": _timed(v),
                         "ends_airborne": v.ends_airborne,
                         **vehicle_data(v.view, samples=samples)})
    ends = [v.timed[-1][0] for v in fleet.vehicles if v.timed]
    low = fleet.min_clearance_m
    return {"title": fleet.title, "dem": fleet.dem_name, "vehicles": vehicles,
            "zones": _zones(fleet.zones),
            "rally": [r for v in fleet.vehicles for r in _rally(v.view.mission)],
            "tiles": fleet.tiles,
            "fleet": {"separation_m": fleet.separation_m,
                      "vertical_separation_m": fleet.vertical_separation_m,
                      "lowest_m": None if math.isnan(low) else low,
                      "end_s": max(ends, default=0.0),
                      "pairs": [_pair(p) for p in fleet.pairs]}}
