"""What a map page shows, as the plain data the page's script draws (``page_data``).

Everything comes from the one judged leg report (``mission.legs.Verdict``): the lowest
clearance is ``Verdict.min_clearance_m``, the figure ``plan --json`` and ``check --json``
give, and each item's clearance is that of the leg ending at it (as ``show``). The profile
under the map samples each leg on the straight line between its ends, for drawing only;
each leg's exact lowest point is one of its samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from gcs_planner.airspace.model import Circle, Zone
from gcs_planner.mission.commands import command_name, frame_name
from gcs_planner.mission.legs import LegReport, Verdict
from gcs_planner.mission.model import Mission
from gcs_planner.mission.track import TrackPoint, flight_track, item_alt_amsl
from gcs_planner.terrain.dem import Terrain
from gcs_planner.vehicles.lookup import profile_for

__all__ = ["MapView", "page_data", "PROFILE_SAMPLES"]

PROFILE_SAMPLES = 4000  # samples of the whole profile at most (the page stays small)


@dataclass(frozen=True, slots=True)
class MapView:
    """One page: ``mission`` as judged (``judged``) over ``terrain`` (None: no DEM, so no
    base layer, clearance or profile), with ``zones`` and the mission's rally points;
    ``title`` the request's or the file's name, ``dem_name`` the DEM's, ``tiles`` an online
    tile URL the user asked for (None: offline only)."""

    title: str
    mission: Mission
    judged: Verdict
    terrain: Terrain | None = None
    dem_name: str = ""
    zones: tuple[Zone, ...] = ()
    tiles: str | None = None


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


def _profile(view: MapView, where: dict[int, tuple[float, float]]) -> dict[str, list[Any]]:
    """Clearance along the flown legs (not a DO_JUMP's way back): distance from the start
    (m), clearance (m), place and leg number per sample."""
    out: dict[str, list[Any]] = {"d": [], "c": [], "lat": [], "lon": [], "leg": []}
    terrain = view.terrain
    legs = [leg for leg in view.judged.legs if not leg.jump and leg.from_seq in where
            and leg.to_seq in where]
    if terrain is None or not legs:
        return out
    total = sum(leg.horizontal_m for leg in legs) or 1.0
    step = max(terrain.min_spacing_m, total / PROFILE_SAMPLES)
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


def page_data(view: MapView) -> dict[str, Any]:
    """The page's data: ``title``, ``dem``, ``firmware``, ``required_m``, ``lowest`` (the
    plan's lowest clearance, exact, the leg and where; null without legs with ground data),
    ``home``, ``items``, ``path`` (the flight track's [lat, lon]), ``legs``, ``profile``,
    ``zones``, ``rally`` and ``tiles``; the base layer is added by the page."""
    track = flight_track(view.mission, view.terrain)
    where = _positions(track)
    mission, judged = view.mission, view.judged
    low = judged.lowest
    lowest = None if low is None else {
        "clearance_m": judged.min_clearance_m, "leg": low.index, "from": low.from_seq,
        "to": low.to_seq, "lat": low.min_lat, "lon": low.min_lon}
    home = mission.home
    return {
        "title": view.title, "dem": view.dem_name, "firmware": mission.firmware.name,
        "required_m": judged.required_m, "clearance_m": judged.clearance_m,
        "vertical_error_m": judged.vertical_error_m, "verdict": judged.status.value,
        "lowest": lowest,
        "home": None if home is None else {"lat": home.lat_deg, "lon": home.lon_deg,
                                           "amsl": home.alt_amsl_m},
        "items": _items(view, where),
        "path": [[p.lat_deg, p.lon_deg] for p in track],
        "legs": _legs(view, where), "profile": _profile(view, where),
        "zones": _zones(view.zones),
        "rally": [{"lat": r.lat, "lon": r.lon, "alt_m": r.alt_m, "relative": r.relative}
                  for r in mission.rally],
        "tiles": view.tiles,
    }
