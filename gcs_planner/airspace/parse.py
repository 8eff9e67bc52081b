"""A request's ``[airspace]`` table and ``[[zones]]`` (and the GeoJSON file it may name) as
an ``Airspace``, every refusal one InputError naming the zone and key.

Keys (``docs/missions.md`` when wired into ``request``)::

    [airspace]  margin_m = 25 (>= 0), geojson = "file" (relative to the request)
    [[zones]]   name (required, unique), keep = "out"|"in" (one keep-in zone at most),
                circle = {lat, lon, radius_m} | polygon = [[lat, lon], ...] (exactly one),
                floor_m, ceiling_m, alt_ref = "amsl"|"agl"

Zones are named in errors as ``zones[<name>]`` once their name is read, ``zones[<index>]``
(from 0) before. A GeoJSON file is a FeatureCollection of Polygon, MultiPolygon (a zone
each part) and Point features (a circle of ``properties.radius_m``), positions [lon, lat];
its errors name the file and ``features[<index>]``.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import shapely

from gcs_planner.airspace.model import Airspace, AltRef, Circle, Keep, Polygon, Zone
from gcs_planner.errors import InputError
from gcs_planner.toml_keys import only_keys, typed_value

__all__ = ["parse_airspace", "geojson_zones", "simple_polygon", "DEFAULT_MARGIN_M"]

DEFAULT_MARGIN_M = Airspace().margin_m
_AIRSPACE_KEYS = ("margin_m", "geojson")
_ZONE_KEYS = ("name", "keep", "circle", "polygon", "floor_m", "ceiling_m", "alt_ref")
_CIRCLE_KEYS = ("lat", "lon", "radius_m")
_VERTICAL_KEYS = ("keep", "floor_m", "ceiling_m", "alt_ref")  # shared by TOML and GeoJSON
_GEOMETRIES = ("Polygon", "MultiPolygon", "Point")
_POINT = re.compile(r"\[\s*([-+.0-9eE]+)\s+([-+.0-9eE]+)")  # GEOS: "Self-intersection[x y]"
_ON_EDGE_DEG = 1e-9  # ~0.1 mm: an edge through the point GEOS reports


def parse_airspace(tables: Mapping[str, Any], *, base: Path | None,
                   where: str | None) -> Airspace:
    """The airspace of a decoded request (only its ``airspace`` and ``zones`` are read):
    ``[[zones]]`` in order, then the zones of ``[airspace] geojson`` (relative to ``base``,
    the request's folder; the working folder if None). ``where`` names the request in
    errors."""
    table = tables.get("airspace", {})
    if not isinstance(table, dict):
        raise InputError("must be a table", path=where, field="airspace")
    only_keys(table, _AIRSPACE_KEYS, "airspace", where)
    margin = typed_value(table, "margin_m", float, "airspace", where)
    if margin is not None and margin < 0:
        raise InputError(f"must be >= 0, got {margin}", path=where, field="airspace.margin_m")
    listed = tables.get("zones", [])
    if not isinstance(listed, list):
        raise InputError("must be [[zones]] tables", path=where, field="zones")
    seen = _Seen()
    zones = [_toml_zone(entry, index, where, seen) for index, entry in enumerate(listed)]
    geojson = typed_value(table, "geojson", str, "airspace", where)
    if geojson is not None:
        zones += _geojson_zones((base or Path(".")) / geojson, seen)
    return Airspace(tuple(zones), DEFAULT_MARGIN_M if margin is None else margin)


class _Seen:
    """The names and the keep-in zone given so far, across both sources."""

    def __init__(self) -> None:
        self.names: dict[str, str] = {}
        self.keep_in: str | None = None

    def name(self, name: str, label: str, where: str | None, field: str) -> None:
        if name in self.names:
            raise InputError(f"the name {name!r} is used twice (also {self.names[name]})",
                             path=where, field=field)
        self.names[name] = label

    def keep(self, zone: Zone, label: str, where: str | None, field: str) -> None:
        if zone.keep is not Keep.IN:
            return
        if self.keep_in is not None:
            raise InputError(f"at most one keep-in zone; {self.keep_in} is one already",
                             path=where, field=field)
        self.keep_in = label


def _toml_zone(table: Any, index: int, where: str | None, seen: _Seen) -> Zone:
    """``zones[index]``."""
    if not isinstance(table, dict):
        raise InputError("must be a table", path=where, field=f"zones[{index}]")
    given = table.get("name")
    named = isinstance(given, str) and given.strip() != ""
    label = f"zones[{given}]" if named else f"zones[{index}]"
    only_keys(table, _ZONE_KEYS, label, where)
    name = typed_value(table, "name", str, f"zones[{index}]", where)
    if not named:
        raise InputError("needs a name (a non-empty string)", path=where,
                         field=f"zones[{index}].name")
    seen.name(name, label, where, f"zones[{index}].name")
    if ("circle" in table) == ("polygon" in table):
        raise InputError("give exactly one of circle = {lat, lon, radius_m} or polygon = "
                         "[[lat, lon], ...]", path=where, field=label)
    shape: Circle | Polygon
    if "circle" in table:
        shape = _toml_circle(table["circle"], f"{label}.circle", where)
    else:
        shape = _toml_polygon(table["polygon"], f"{label}.polygon", where)
    zone = _zone(name, shape, table, label, where)
    seen.keep(zone, label, where, f"{label}.keep")
    return zone


def _toml_circle(table: Any, field: str, where: str | None) -> Circle:
    if not isinstance(table, dict):
        raise InputError("must be a table such as {lat = 46.1, lon = -29.9, radius_m = 600}",
                         path=where, field=field)
    only_keys(table, _CIRCLE_KEYS, field, where)
    for key in _CIRCLE_KEYS:
        if key not in table:
            raise InputError("missing (a circle needs lat, lon and radius_m)", path=where,
                             field=f"{field}.{key}")
    lat = typed_value(table, "lat", float, field, where)
    lon = typed_value(table, "lon", float, field, where)
    _check_lat(lat, f"{field}.lat", where)
    _check_lon(lon, f"{field}.lon", where)
    return _circle(lat, lon, typed_value(table, "radius_m", float, field, where),
                   f"{field}.radius_m", where)


def _toml_polygon(value: Any, field: str, where: str | None) -> Polygon:
    if not isinstance(value, list):
        raise InputError("must be an array of [lat, lon] vertices", path=where, field=field)
    vertices = []
    for j, vertex in enumerate(value):
        lat, lon = _pair(vertex, "[lat, lon]", f"{field}[{j}]", where)
        vertices.append((lat, lon))
    return simple_polygon(vertices, field, lambda j: f"{field}[{j}]", where)


def _pair(value: Any, form: str, field: str, where: str | None,
          extra: int = 0) -> tuple[float, float]:
    """The first two numbers of ``value``, an array of 2 (to ``2 + extra``) numbers."""
    if not isinstance(value, list | tuple) or not 2 <= len(value) <= 2 + extra:
        raise InputError(f"must be {form}, got {value!r:.60}", path=where, field=field)
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        raise InputError(f"must be {form} numbers, got {value!r:.60}", path=where, field=field)
    if not all(math.isfinite(v) for v in value):
        raise InputError(f"must be finite, got {value!r:.60}", path=where, field=field)
    return float(value[0]), float(value[1])


def _check_lat(lat: float, field: str, where: str | None) -> None:
    if not -90 <= lat <= 90:
        raise InputError(f"latitude must be in [-90, 90], got {lat}", path=where, field=field)


def _check_lon(lon: float, field: str, where: str | None) -> None:
    if not -180 <= lon <= 180:
        raise InputError(f"longitude must be in [-180, 180], got {lon}", path=where,
                         field=field)


def _circle(lat: float, lon: float, radius: float | None, field: str,
            where: str | None) -> Circle:
    if radius is None:
        raise InputError("missing (a circle needs radius_m, metres)", path=where, field=field)
    if not radius > 0:
        raise InputError(f"must be > 0, got {radius}", path=where, field=field)
    return Circle(lat, lon, radius)


def simple_polygon(vertices: list[tuple[float, float]], field: str,
                   vertex: Callable[[int], str], where: str | None) -> Polygon:
    """A simple polygon of (lat, lon) ``vertices`` (a closing repeat of the first dropped);
    ``vertex(j)`` names vertex j in errors. Checked in lon/lat: a local equirectangular
    frame is an affine map of it, so it has the same crossings."""
    for j, (lat, lon) in enumerate(vertices):
        _check_lat(lat, vertex(j), where)
        _check_lon(lon, vertex(j), where)
    if len(vertices) > 1 and vertices[0] == vertices[-1]:
        vertices = vertices[:-1]
    if len(vertices) < 3:
        raise InputError(f"a polygon needs at least 3 vertices, got {len(vertices)} (not "
                         "counting a repeated first vertex)", path=where, field=field)
    n = len(vertices)
    for j in range(n):
        if vertices[j] == vertices[(j + 1) % n]:
            raise InputError(f"repeats vertex {j} (an edge of no length)", path=where,
                             field=vertex((j + 1) % n))
    ring = shapely.Polygon([(lon, lat) for lat, lon in vertices])
    if not ring.is_valid:
        flat = ring.convex_hull.area == 0
        raise InputError("encloses no area (its vertices are on one line)" if flat else
                         _crossing(vertices, shapely.is_valid_reason(ring)), path=where,
                         field=field)
    return Polygon(tuple(vertices))


def _crossing(vertices: list[tuple[float, float]], reason: str) -> str:
    """Where a polygon crosses itself, from GEOS's ``reason``: the point and the edges
    (``j-k``, vertex numbers) through it."""
    found = _POINT.search(reason)
    if found is None:
        return f"is not a simple polygon: {reason}"
    lon, lat = float(found[1]), float(found[2])
    n = len(vertices)
    edges = [shapely.LineString([vertices[j][::-1], vertices[(j + 1) % n][::-1]])
             for j in range(n)]
    near = shapely.distance(edges, shapely.Point(lon, lat)) <= _ON_EDGE_DEG
    names = [f"{j}-{(j + 1) % n}" for j in range(n) if near[j]]
    which = (f"edges {', '.join(names[:-1])} and {names[-1]} meet" if len(names) > 1
             else "its edges meet")
    return (f"the polygon crosses itself: {which} at lat {lat:.6f}, lon {lon:.6f} "
            "(edges must not touch or cross)")


def _zone(name: str, shape: Circle | Polygon, table: Mapping[str, Any], prefix: str,
          where: str | None) -> Zone:
    """The zone ``name`` of ``shape`` with ``table``'s keep and vertical keys."""
    keep = typed_value(table, "keep", Keep, prefix, where)
    floor = typed_value(table, "floor_m", float, prefix, where)
    ceiling = typed_value(table, "ceiling_m", float, prefix, where)
    alt_ref = typed_value(table, "alt_ref", AltRef, prefix, where)
    if floor is not None and ceiling is not None and not floor < ceiling:
        raise InputError(f"must be below ceiling_m ({ceiling}), got {floor}", path=where,
                         field=f"{prefix}.floor_m")
    return Zone(name, keep or Keep.OUT, shape, floor, ceiling, alt_ref or AltRef.AMSL)


def _geojson_zones(path: Path, seen: _Seen) -> list[Zone]:
    """The zones of the GeoJSON file ``path``, in its order."""
    where = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read the zones file ([airspace] geojson): {err}",
                         path=where) from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(f"not valid JSON: {err.msg}", path=where, line=err.lineno) from None
    except RecursionError:
        raise InputError("not valid JSON: nested too deeply", path=where) from None
    return list(geojson_zones(doc, where, seen))


def geojson_zones(doc: Any, where: str, seen: _Seen | None = None) -> tuple[Zone, ...]:
    """The zones of a decoded GeoJSON FeatureCollection ``doc`` (from the file ``where``),
    in its order: every feature of a zones file, and of a mission's export (``mission.
    geojson``) those whose ``properties.kind`` is ``"zone"`` (its track, items and rally
    points are skipped)."""
    seen = _Seen() if seen is None else seen
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
        raise InputError("must be a GeoJSON FeatureCollection", path=where, field="type")
    features = doc.get("features")
    if not isinstance(features, list):
        raise InputError("must be an array of features", path=where, field="features")
    zones: list[Zone] = []
    for index, feature in enumerate(features):
        props = feature.get("properties") if isinstance(feature, dict) else None
        if isinstance(props, dict) and props.get("kind", "zone") != "zone":
            continue
        zones += _feature(feature, index, Path(where), seen)
    return tuple(zones)


def _feature(feature: Any, index: int, path: Path, seen: _Seen) -> list[Zone]:
    """``features[index]``: one zone, or one a part of a MultiPolygon."""
    where, prefix = str(path), f"features[{index}]"
    if not isinstance(feature, dict) or feature.get("type") != "Feature":
        raise InputError("must be a GeoJSON Feature", path=where, field=prefix)
    props = feature.get("properties") or {}
    geometry = feature.get("geometry")
    if not isinstance(props, dict):
        raise InputError("must be an object", path=where, field=f"{prefix}.properties")
    if not isinstance(geometry, dict):
        raise InputError("needs a geometry (Polygon, MultiPolygon or Point)", path=where,
                         field=f"{prefix}.geometry")
    at = f"{prefix}.properties"
    kind, coords = geometry.get("type"), geometry.get("coordinates")
    if kind not in _GEOMETRIES:
        raise InputError(f"unknown geometry type {kind!r:.40}; a zone is a "
                         f"{', '.join(_GEOMETRIES)} (with radius_m)", path=where,
                         field=f"{prefix}.geometry.type")
    if kind != "Point" and "radius_m" in props:
        raise InputError(f"only a Point zone takes radius_m (this is a {kind})", path=where,
                         field=f"{at}.radius_m")
    name = typed_value(props, "name", str, at, where)
    if name is not None and not name.strip():
        raise InputError("must be a non-empty string", path=where, field=f"{at}.name")
    base = name or f"{path.stem}-{index}"
    field = f"{prefix}.geometry.coordinates"
    shapes: list[Circle | Polygon]
    if kind == "Point":
        lat, lon = _position(coords, field, where)
        shapes = [_circle(lat, lon, typed_value(props, "radius_m", float, at, where),
                          f"{at}.radius_m", where)]
    elif kind == "Polygon":
        shapes = [_geojson_polygon(coords, field, where)]
    else:
        if not isinstance(coords, list) or not coords:
            raise InputError("must be an array of one or more polygons", path=where,
                             field=field)
        shapes = [_geojson_polygon(part, f"{field}[{j}]", where)
                  for j, part in enumerate(coords)]
    zones = []
    for j, shape in enumerate(shapes):
        zone_name = base if len(shapes) == 1 else f"{base}-{j}"
        label = f"{where} {prefix}" if len(shapes) == 1 else f"{where} {field}[{j}]"
        seen.name(zone_name, label, where, f"{at}.name")
        zone = _zone(zone_name, shape, props, at, where)
        seen.keep(zone, label, where, f"{at}.keep")
        zones.append(zone)
    return zones


def _position(value: Any, field: str, where: str | None) -> tuple[float, float]:
    """A GeoJSON position [lon, lat] (an altitude after them is ignored) as (lat, lon)."""
    lon, lat = _pair(value, "[lon, lat]", field, where, extra=1)
    _check_lat(lat, field, where)
    _check_lon(lon, field, where)
    return lat, lon


def _geojson_polygon(rings: Any, field: str, where: str | None) -> Polygon:
    """A GeoJSON Polygon's coordinates: one ring of [lon, lat] positions, no holes."""
    if not isinstance(rings, list) or not rings or not isinstance(rings[0], list):
        raise InputError("must be an array of rings of [lon, lat] positions", path=where,
                         field=field)
    if len(rings) > 1:
        raise InputError(f"a zone has no holes; this polygon has {len(rings) - 1}", path=where,
                         field=f"{field}[1]")
    ring = f"{field}[0]"
    vertices = [_position(p, f"{ring}[{j}]", where) for j, p in enumerate(rings[0])]
    return simple_polygon(vertices, ring, lambda j: f"{ring}[{j}]", where)
