"""The geofence and rally points of QGroundControl ``.plan`` files, and the typed JSON access
(``PlanDoc``) the whole reader shares; ``plan`` reads and writes the mission around them.

``geoFence`` (version 2: ``polygons`` ``{version 1, inclusion, polygon: [[lat, lon], ...]}``,
then ``circles`` ``{version 1, inclusion, circle: {center, radius}}``) is ``Mission.fence``
(zones ``fence N``, file order), and ``rallyPoints`` (version 2, ``points`` ``[[lat, lon, alt
above home], ...]``) is ``Mission.rally``: the JSON of QGC's GeoFenceController,
QGCFencePolygon/Circle and RallyPointController. A ``breachReturn`` is checked and dropped (a
Mission has no place for it).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from typing import Any

from gcs_planner.airspace.model import Circle, Keep, Zone
from gcs_planner.airspace.parse import simple_polygon  # parse_airspace's own check
from gcs_planner.errors import InputError
from gcs_planner.mission.fence import RallyPoint
from gcs_planner.mission.items import ItemValueError, wire_float

__all__ = ["PlanDoc", "fence_to_dict", "rally_to_dict", "read_fence", "read_rally",
           "dict_to_fence_rally"]

_FENCE_VERSION, _SHAPE_VERSION, _RALLY_VERSION = 2, 1, 2  # GeoFenceController, QGCFence*, Rally

logger = logging.getLogger(__name__)


def fence_to_dict(zones: Sequence[Zone]) -> dict[str, Any]:
    """The ``geoFence`` object of ``zones``: polygons, then circles, each in the zones' order.
    Names, floors and ceilings are not in the format (QGC's fence is horizontal)."""
    polygons: list[dict[str, Any]] = []
    circles: list[dict[str, Any]] = []
    for zone in zones:
        inclusion = zone.keep is Keep.IN
        if isinstance(zone.shape, Circle):
            c = zone.shape
            circles.append({"version": _SHAPE_VERSION, "inclusion": inclusion,
                            "circle": {"center": [c.lat, c.lon], "radius": c.radius_m}})
        else:
            polygons.append({"version": _SHAPE_VERSION, "inclusion": inclusion,
                             "polygon": [[lat, lon] for lat, lon in zone.shape.vertices]})
    return {"version": _FENCE_VERSION, "polygons": polygons, "circles": circles}


def rally_to_dict(points: Sequence[RallyPoint]) -> dict[str, Any]:
    """The ``rallyPoints`` object; InputError (no path) for an AMSL point: QGC uploads a
    .plan's rally altitudes above home (MAV_FRAME_GLOBAL_RELATIVE_ALT, RallyPointManager)."""
    rows = []
    for index, point in enumerate(points):
        if not point.relative:
            raise InputError(f"rally point {index + 1} is AMSL ({point.alt_m:g} m); a .plan "
                             "keeps rally altitudes above home", field=f"rallyPoints.points"
                             f"[{index}]")
        rows.append([point.lat, point.lon, point.alt_m])
    return {"version": _RALLY_VERSION, "points": rows}


class PlanDoc:
    """Typed access to a parsed JSON document; every failure names its JSON path."""

    def __init__(self, where: str) -> None:
        self.where = where

    def fail(self, jpath: str, message: str) -> InputError:
        return InputError(message, path=self.where, field=jpath)

    def get(self, obj: dict[str, Any], key: str, jpath: str, kind: type | tuple[type, ...],
            default: Any = ...) -> Any:
        if key not in obj:
            if default is ...:
                raise self.fail(f"{jpath}.{key}" if jpath else key, "missing")
            return default
        value = obj[key]
        kinds = kind if isinstance(kind, tuple) else (kind,)
        if isinstance(value, bool) and bool not in kinds:
            value = None  # JSON true/false is not a number
        if not isinstance(value, kinds):
            names = " or ".join(k.__name__ for k in kinds)
            raise self.fail(f"{jpath}.{key}" if jpath else key,
                            f"expected {names}, got {obj[key]!r:.40}")
        return value

    def number(self, value: Any, jpath: str, *, null_ok: bool = False) -> float:
        if value is None and null_ok:
            return math.nan
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(jpath, f"expected a number, got {value!r:.40}")
        try:
            return float(value)
        except OverflowError:  # a JSON integer beyond any double, e.g. 1 followed by 400 zeros
            raise self.fail(jpath, f"number too large ({len(str(abs(value)))} digits)") from None


def _position(doc: PlanDoc, value: Any, jpath: str, size: tuple[int, ...]) -> list[float]:
    """A QGC coordinate ``[lat, lon(, alt)]`` of ``size`` values, lat/lon in range."""
    if not isinstance(value, list) or len(value) not in size:
        got = f"{len(value)} values" if isinstance(value, list) else type(value).__name__
        raise doc.fail(jpath, f"expected {' or '.join(map(str, size))} values (latitude, "
                       f"longitude{'' if 2 in size else ', altitude'}), got {got}")
    out = [doc.number(v, f"{jpath}[{k}]") for k, v in enumerate(value)]
    for k, (limit, name) in enumerate(((90.0, "latitude"), (180.0, "longitude"))):
        if not abs(out[k]) <= limit:
            raise doc.fail(f"{jpath}[{k}]", f"{name} {out[k]} outside [-{limit:g}, {limit:g}]")
    return out


def _shape_head(doc: PlanDoc, raw: Any, jpath: str) -> Keep:
    """The ``version`` (1) and ``inclusion`` every QGC fence shape carries."""
    if not isinstance(raw, dict):
        raise doc.fail(jpath, "expected an object")
    version = doc.get(raw, "version", jpath, int)
    if version != _SHAPE_VERSION:
        raise doc.fail(f"{jpath}.version", f"expected {_SHAPE_VERSION}, got {version} (a "
                       "newer QGC form this reader does not know)")
    return Keep.IN if doc.get(raw, "inclusion", jpath, bool) else Keep.OUT


def _fence_polygon(doc: PlanDoc, raw: Any, jpath: str, name: str) -> Zone:
    keep = _shape_head(doc, raw, jpath)
    listed = doc.get(raw, "polygon", jpath, list)
    vertices = [_position(doc, v, f"{jpath}.polygon[{j}]", (2, 3)) for j, v in
                enumerate(listed)]
    # QGC draws any ring; ArduPilot and our distances need a simple one (parse_airspace).
    shape = simple_polygon([(v[0], v[1]) for v in vertices], f"{jpath}.polygon",
                           lambda j: f"{jpath}.polygon[{j}]", doc.where)
    return Zone(name, keep, shape)


def _fence_circle(doc: PlanDoc, raw: Any, jpath: str, name: str) -> Zone:
    keep = _shape_head(doc, raw, jpath)
    circle = doc.get(raw, "circle", jpath, dict)
    lat, lon, *_ = _position(doc, doc.get(circle, "center", f"{jpath}.circle", list),
                             f"{jpath}.circle.center", (2, 3))
    radius = doc.number(doc.get(circle, "radius", f"{jpath}.circle", (int, float)),
                        f"{jpath}.circle.radius")
    if not (math.isfinite(radius) and radius > 0):
        raise doc.fail(f"{jpath}.circle.radius",
                       f"must be a finite radius > 0 metres, got {radius}")
    return Zone(name, keep, Circle(lat, lon, radius))


def _section(doc: PlanDoc, data: dict[str, Any], key: str, listed: tuple[str, ...],
             version: int) -> dict[str, Any] | None:
    """``data[key]`` in ``version``; None if absent or version 1 with nothing in ``listed``
    (QGC ignores version 1; we refuse one that holds something, never dropping it unseen)."""
    section = data.get(key)
    if section is not None and not isinstance(section, dict):
        raise doc.fail(key, "expected an object")
    found = 1 if section is None else section.get("version", 1)
    if isinstance(found, bool) or found not in (1, version):
        raise doc.fail(f"{key}.version", f"expected {version}, got {found!r:.40}")
    if section is not None and found == 1 and any(section.get(k) for k in listed):
        raise doc.fail(f"{key}.version", "version 1 (QGC before 3.2) is not read; open and "
                       "save the plan in a current QGroundControl")
    return None if section is None or found == 1 else section


def read_fence(doc: PlanDoc, data: dict[str, Any]) -> tuple[Zone, ...]:
    """The ``geoFence`` zones of a parsed .plan object (none when absent)."""
    fence = _section(doc, data, "geoFence", ("polygon", "polygons", "circles"), _FENCE_VERSION)
    if fence is None:
        return ()
    polygons = doc.get(fence, "polygons", "geoFence", list)
    circles = doc.get(fence, "circles", "geoFence", list)
    zones = [_fence_polygon(doc, raw, f"geoFence.polygons[{i}]", f"fence {i + 1}")
             for i, raw in enumerate(polygons)]
    zones += [_fence_circle(doc, raw, f"geoFence.circles[{i}]",
                            f"fence {len(polygons) + i + 1}") for i, raw in enumerate(circles)]
    if fence.get("breachReturn") is not None:
        _position(doc, fence["breachReturn"], "geoFence.breachReturn", (3,))
        logger.warning("%s: geoFence.breachReturn is not kept (a mission holds no fence "
                       "return point)", doc.where)
    return tuple(zones)


def read_rally(doc: PlanDoc, data: dict[str, Any]) -> tuple[RallyPoint, ...]:
    """The ``rallyPoints`` of a parsed .plan object (none when absent)."""
    rally = _section(doc, data, "rallyPoints", ("points",), _RALLY_VERSION)
    if rally is None:
        return ()
    points = []
    for i, raw in enumerate(doc.get(rally, "points", "rallyPoints", list)):
        jpath = f"rallyPoints.points[{i}]"
        lat, lon, alt = _position(doc, raw, jpath, (3,))
        try:
            points.append(RallyPoint(lat, lon, wire_float("altitude", alt), relative=True))
        except ItemValueError as err:
            raise doc.fail(f"{jpath}[2]", str(err)) from None
    return tuple(points)


def dict_to_fence_rally(data: Any, *, path: str = "<plan>"
                        ) -> tuple[tuple[Zone, ...], tuple[RallyPoint, ...]]:
    """The geoFence zones and rally points of a parsed .plan object without reading its
    mission (a plan with survey items still gives its fence); InputError naming the key."""
    doc = PlanDoc(path)
    if not isinstance(data, dict):
        raise doc.fail("$", "expected a JSON object")
    if doc.get(data, "fileType", "", str) != "Plan":
        raise doc.fail("fileType", f"expected 'Plan', got {data['fileType']!r:.40}")
    return read_fence(doc, data), read_rally(doc, data)
