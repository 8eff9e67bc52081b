"""Mission requests: TOML files in ``missions/`` with a documented default for every key.

A request has six optional tables; unknown tables or keys are rejected by name::

    [route]        start = {lat, lon, alt_m = 50, alt_ref = "agl"|"amsl"}, goal = {...}
                   (paper scenarios: start/goal = {x, y, z} in the map's metres)
    [terrain]      dem = "file or folder" (relative to the request) | paper = "simple"|"complex"
                   (default: the embedded default tile terrain/default_N46W030.tif),
                   vertical_error_m = 0 (the DEM's vertical error, added to every clearance)
    [constraints]  clearance_m = 30 (paper: 5), ceiling_agl_m, ceiling_amsl_m (paper: 200),
                   max_turn_deg = 60, max_climb_deg = 45
    [planner]      algorithm = "cgsa"|"gsa"|"mfo", agents = 50, iterations = 400 (paper: 3000),
                   planes (auto; paper: 11), corridor_m (auto), seed = 0,
                   seeding = "terrain"|"uniform", check = "segments"|"waypoints" (paper only),
                   units = "deg"|"rad" (paper only)
    [mission]      frame = "amsl"|"relative"|"terrain", takeoff_alt_m = 30, speed_m_s = 10,
                   acceptance_radius_m = 2, finish = "land"|"rtl"|"loiter",
                   firmware = "ardupilot"|"px4"|"generic"
    [output]       waypoints, plan, geojson: files relative to the request
                   (default out/<request name>.waypoints, .plan, .geojson)

Overrides (CLI flags) use dotted keys, e.g. ``{"planner.seed": 3}``, and are checked like
the file's own keys.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from gcs_planner.errors import InputError
from gcs_planner.mission.items import ItemValueError, wire_float

__all__ = ["MissionRequest", "Point", "Constraints", "PlannerOptions", "MissionOptions",
           "Outputs", "load_request", "parse_request", "PAPER_MAPS"]

PAPER_MAPS = ("simple", "complex")
DEFAULT_CLEARANCE_M = 30.0  # every command's default: plan, check, plot
PAPER_CLEARANCE_M = 5.0  # the paper's h_min on its own maps
MAX_AGENTS = 500  # GSA's pair terms grow with agents squared
MAX_ITERATIONS = 100_000
MAX_PLANES = 201
MAX_VERTICAL_ERROR_M = 500.0  # SRTM's LE90 is ~16 m; beyond this a DEM says nothing
_CHOICES = {
    "alt_ref": ("agl", "amsl"), "algorithm": ("cgsa", "gsa", "mfo"),
    "seeding": ("terrain", "uniform"), "check": ("segments", "waypoints"),
    "units": ("deg", "rad"), "frame": ("amsl", "relative", "terrain"),
    "finish": ("land", "rtl", "loiter"), "firmware": ("ardupilot", "px4", "generic"),
    "paper": PAPER_MAPS,
}


@dataclass(frozen=True, slots=True)
class Point:
    """A start or goal: lat/lon degrees and altitude (AGL or AMSL), or paper-map metres."""

    lat: float | None = None
    lon: float | None = None
    alt_m: float = 50.0
    alt_ref: str = "agl"
    x: float | None = None
    y: float | None = None
    z: float | None = None

    @property
    def is_local(self) -> bool:
        return self.x is not None


@dataclass(frozen=True, slots=True)
class Constraints:
    clearance_m: float | None = None  # None: 30 m on a DEM, 5 m on a paper map
    ceiling_agl_m: float | None = None
    ceiling_amsl_m: float | None = None  # None: no ceiling on a DEM, 200 m on a paper map
    max_turn_deg: float = 60.0
    max_climb_deg: float = 45.0


@dataclass(frozen=True, slots=True)
class PlannerOptions:
    algorithm: str = "cgsa"
    agents: int = 50
    iterations: int | None = None  # None: 400 on a DEM, 3000 on a paper map
    planes: int | None = None  # None: scaled to the route (paper map: 11)
    corridor_m: float | None = None
    seed: int = 0
    seeding: str = "terrain"
    check: str = "segments"
    units: str = "deg"


@dataclass(frozen=True, slots=True)
class MissionOptions:
    frame: str = "amsl"
    takeoff_alt_m: float = 30.0
    speed_m_s: float = 10.0
    acceptance_radius_m: float = 2.0
    finish: str = "land"
    firmware: str = "ardupilot"


@dataclass(frozen=True, slots=True)
class Outputs:
    waypoints: Path | None = None
    plan: Path | None = None
    geojson: Path | None = None


@dataclass(frozen=True, slots=True)
class MissionRequest:
    """A whole request; ``source`` is the TOML file, relative paths are resolved against it."""

    name: str
    start: Point | None = None
    goal: Point | None = None
    dem: Path | None = None
    paper: str | None = None
    constraints: Constraints = field(default_factory=Constraints)
    planner: PlannerOptions = field(default_factory=PlannerOptions)
    mission: MissionOptions = field(default_factory=MissionOptions)
    outputs: Outputs = field(default_factory=Outputs)
    source: Path | None = None
    vertical_error_m: float = 0.0

    @property
    def clearance_m(self) -> float:
        c = self.constraints.clearance_m
        return c if c is not None else (PAPER_CLEARANCE_M if self.paper else DEFAULT_CLEARANCE_M)

    @property
    def required_clearance_m(self) -> float:
        """``clearance_m`` plus the DEM's vertical error: what every en-route leg must prove."""
        return self.clearance_m + self.vertical_error_m


_TABLES: dict[str, type] = {"constraints": Constraints, "planner": PlannerOptions,
                            "mission": MissionOptions, "output": Outputs}
_TOP_LEVEL = ("route", "terrain", *_TABLES)


def load_request(path: str | Path, overrides: Mapping[str, Any] | None = None) -> MissionRequest:
    """Read and check a TOML request; ``overrides`` (dotted keys) win over the file."""
    source = Path(path)
    try:
        text = source.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read the request: {err}", path=str(source)) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"not valid TOML: {err}", path=str(source)) from None
    except RecursionError:  # tomllib recurses per nested array or inline table
        raise InputError("not valid TOML: nested too deeply", path=str(source)) from None
    return parse_request(data, source=source, overrides=overrides)


def parse_request(data: Mapping[str, Any], *, source: Path | None = None,
                  overrides: Mapping[str, Any] | None = None) -> MissionRequest:
    """Check a decoded request table and build the request (see the module docstring)."""
    where = None if source is None else str(source)
    merged = _with_overrides(data, overrides or {}, where)
    _only(merged, _TOP_LEVEL, "", where)
    base = source.parent if source is not None else Path(".")
    route = _table(merged, "route", where)
    _only(route, ("start", "goal"), "route", where)
    terrain = _table(merged, "terrain", where)
    _only(terrain, ("dem", "paper", "vertical_error_m"), "terrain", where)
    if "dem" in terrain and "paper" in terrain:
        raise InputError("give either 'dem' or 'paper', not both", path=where, field="terrain")
    paper = _value(terrain, "paper", str, "terrain", where)
    dem = _value(terrain, "dem", str, "terrain", where)
    vertical_error = _value(terrain, "vertical_error_m", float, "terrain", where)
    if vertical_error is not None and not 0.0 <= vertical_error <= MAX_VERTICAL_ERROR_M:
        raise InputError(f"must be in [0, {MAX_VERTICAL_ERROR_M:g}] m, got {vertical_error:g}",
                         path=where, field="terrain.vertical_error_m")
    sections = {name: _section(merged, name, cls, where) for name, cls in _TABLES.items()}
    outputs = Outputs(**{k: None if v is None else base / v
                         for k, v in _as_dict(sections["output"]).items()})
    request = MissionRequest(
        name=source.stem if source is not None else "request",
        start=_point(route, "start", where), goal=_point(route, "goal", where),
        dem=None if dem is None else base / dem, paper=paper,
        constraints=sections["constraints"], planner=sections["planner"],
        mission=sections["mission"], outputs=outputs, source=source,
        vertical_error_m=vertical_error or 0.0)
    _check_semantics(request, where)
    return request


def _with_overrides(data: Mapping[str, Any], overrides: Mapping[str, Any],
                    where: str | None) -> dict[str, Any]:
    merged = {k: dict(v) if isinstance(v, dict) else v for k, v in data.items()}
    for dotted, value in overrides.items():
        if value is None:
            continue
        table, _, key = dotted.partition(".")
        if not key:
            raise InputError(f"override key must be 'table.key', got {dotted!r}", field=dotted)
        merged.setdefault(table, {})
        if not isinstance(merged[table], dict):
            raise InputError("must be a table", path=where, field=table)
        merged[table][key] = value
    return merged


def _only(table: Mapping[str, Any], allowed: tuple[str, ...], prefix: str,
          where: str | None) -> None:
    for key in table:
        if key not in allowed:
            name = f"{prefix}.{key}" if prefix else key
            raise InputError(f"unknown key; allowed here: {', '.join(allowed)}", path=where,
                             field=name)


def _table(data: Mapping[str, Any], name: str, where: str | None) -> dict[str, Any]:
    value = data.get(name, {})
    if not isinstance(value, dict):
        raise InputError("must be a table", path=where, field=name)
    return value


def _value(table: Mapping[str, Any], key: str, kind: type, prefix: str,
           where: str | None) -> Any:
    """``table[key]`` checked against ``kind`` (ints are accepted as floats), or None."""
    if key not in table:
        return None
    value = table[key]
    name = f"{prefix}.{key}"
    ok = (isinstance(value, kind) and not isinstance(value, bool)) or (
        kind is float and isinstance(value, int) and not isinstance(value, bool))
    if not ok:
        raise InputError(f"must be {_KIND_NAMES[kind]}, got {value!r}", path=where, field=name)
    if kind is float and not math.isfinite(value):
        raise InputError(f"must be finite, got {value!r}", path=where, field=name)
    if key in _CHOICES and value not in _CHOICES[key]:
        raise InputError(f"must be one of {', '.join(_CHOICES[key])}, got {value!r}",
                         path=where, field=name)
    return float(value) if kind is float else value


_KIND_NAMES = {float: "a number", int: "an integer", str: "a string"}


def _field_kind(annotation: str) -> type:
    for name, kind in (("int", int), ("float", float), ("Path", str), ("str", str)):
        if annotation.startswith(name):
            return kind
    raise TypeError(annotation)  # pragma: no cover - a programming error in this module


def _section(data: Mapping[str, Any], name: str, cls: type, where: str | None) -> Any:
    table = _table(data, name, where)
    names = tuple(f.name for f in fields(cls))
    _only(table, names, name, where)
    values = {f.name: _value(table, f.name, _field_kind(str(f.type)), name, where)
              for f in fields(cls) if f.name in table}
    return replace(cls(), **values)


def _point(route: Mapping[str, Any], key: str, where: str | None) -> Point | None:
    if key not in route:
        return None
    table = route[key]
    if not isinstance(table, dict):
        raise InputError("must be a table such as {lat = 46.05, lon = -29.9}", path=where,
                         field=f"route.{key}")
    names = tuple(f.name for f in fields(Point))
    _only(table, names, f"route.{key}", where)
    values = {f.name: _value(table, f.name, _field_kind(str(f.type)), f"route.{key}", where)
              for f in fields(Point) if f.name in table}
    point = replace(Point(), **values)
    geodetic = point.lat is not None or point.lon is not None
    local = any(v is not None for v in (point.x, point.y, point.z))
    if geodetic == local or (geodetic and None in (point.lat, point.lon)) or (
            local and None in (point.x, point.y, point.z)):
        raise InputError("give lat and lon (and optionally alt_m, alt_ref), or x, y and z on a "
                         "paper map", path=where, field=f"route.{key}")
    return point


def _check_semantics(request: MissionRequest, where: str | None) -> None:
    if request.paper is None and (request.start is None or request.goal is None):
        raise InputError("a route needs both start and goal (only paper maps have defaults)",
                         path=where, field="route")
    for key, point in (("start", request.start), ("goal", request.goal)):
        if point is not None and point.is_local != (request.paper is not None):
            wanted = "x, y, z" if request.paper else "lat, lon"
            raise InputError(f"on this terrain the point must be given as {wanted}",
                             path=where, field=f"route.{key}")
    p, m = request.planner, request.mission
    ranges = (("planner.agents", p.agents, 2, MAX_AGENTS), ("planner.iterations", p.iterations, 1,
              MAX_ITERATIONS), ("planner.planes", p.planes, 3, MAX_PLANES),
              ("planner.seed", p.seed, 0, None))
    for name, value, least, most in ranges:
        if value is not None and value < least:
            raise InputError(f"must be >= {least}, got {value}", path=where, field=name)
        if value is not None and most is not None and value > most:
            raise InputError(f"must be <= {most}, got {value}", path=where, field=name)
    for name, value in (("mission.speed_m_s", m.speed_m_s),
                        ("mission.takeoff_alt_m", m.takeoff_alt_m),
                        ("planner.corridor_m", p.corridor_m)):
        if value is not None and not value > 0:
            raise InputError(f"must be > 0, got {value}", path=where, field=name)
    _check_wire_numbers(request, where)
    c = request.constraints
    limits = (("constraints.clearance_m", c.clearance_m, 0.0, None, False),
              ("constraints.ceiling_agl_m", c.ceiling_agl_m, 0.0, None, True),
              ("constraints.max_turn_deg", c.max_turn_deg, 0.0, 180.0, True),
              ("constraints.max_climb_deg", c.max_climb_deg, 0.0, 89.0, True))
    for name, value, low, high, low_open in limits:
        if value is None:
            continue
        if value < low or (low_open and value == low) or (high is not None and value > high):
            allowed = f"in ({low:g}, {high:g}]" if high is not None else (
                f"> {low:g}" if low_open else f">= {low:g}")
            raise InputError(f"must be {allowed}, got {value:g}", path=where, field=name)
    if m.frame == "terrain" and m.firmware != "ardupilot":
        raise InputError("the terrain frame (10) is ArduPilot only", path=where,
                         field="mission.frame")


def _check_wire_numbers(request: MissionRequest, where: str | None) -> None:
    """Numbers that become mission item params or altitudes must fit the wire's float32
    (``mission.items.wire_float``, the readers' rule), checked here, before any planning."""
    m = request.mission
    numbers = [("mission.takeoff_alt_m", m.takeoff_alt_m), ("mission.speed_m_s", m.speed_m_s),
               ("mission.acceptance_radius_m", m.acceptance_radius_m)]
    for key, point in (("start", request.start), ("goal", request.goal)):
        if point is not None:
            numbers += [(f"route.{key}.{name}", getattr(point, name))
                        for name in ("alt_m", "z") if getattr(point, name) is not None]
    for name, value in numbers:
        try:
            wire_float(name.rpartition(".")[2], value)
        except ItemValueError as err:
            raise InputError(str(err), path=where, field=name) from None


def _as_dict(obj: Any) -> dict[str, Any]:
    return {f.name: getattr(obj, f.name) for f in fields(obj)}
