"""Mission requests: TOML files in ``missions/`` with a documented default for every key.

A request has seven optional tables; unknown tables or keys are rejected by name::

    [route]        start = {lat, lon, alt_m = 50, alt_ref = "agl"|"amsl"}, goal = {...}
                   (paper scenarios: start/goal = {x, y, z} in the map's metres)
    [terrain]      dem = "file or folder" (relative to the request), or a list of them (the
                   tiles of one mosaic, ``terrain.io.load_dem``) | paper = "simple"|"complex"
                   (default: the embedded default tile terrain/default_N46W030.tif),
                   vertical_error_m = 0 (the DEM's vertical error, added to every clearance),
                   vertical = "egm96"|"egm2008"|"ellipsoid"|"navd88"|"ahd"|...|"EPSG:nnnn"
                   (the heights' datum when the file states none; converted to EGM96,
                   ``terrain.vertical``), nodata = "refuse"|"fill", fill_margin_m = 10,
                   fallback = "second DEM" for NODATA posts (``terrain.nodata``)
    [constraints]  clearance_m = 30 (paper: 5), ceiling_agl_m, ceiling_amsl_m (paper: 200),
                   max_turn_deg = 60, max_climb_deg = 45
    [planner]      algorithm = "cgsa"|"gsa"|"mfo", mfo_variant = "paper"|"reference"
                   (``planning.mfo``), agents = 50, iterations = 400 (paper: 3000),
                   planes (auto; paper: 11), corridor_m (auto), seed = 0,
                   seeding = "terrain"|"uniform", check = "segments"|"waypoints",
                   units = "deg"|"rad" (texts of their enums: ``options.option_names``)
    [mission]      frame = "amsl"|"relative"|"terrain", takeoff_alt_m = 30, speed_m_s = 10,
                   acceptance_radius_m = 2, finish = "land"|"rtl"|"loiter",
                   firmware = "ardupilot"|"px4"|"generic", vehicle = "copter"|"plane"
                   (a plane: speed_m_s defaults to its AIRSPEED_CRUISE, its climb is
                   limited to what its TECS_CLMB_MAX holds at that speed, unless
                   max_climb_deg is stricter, and finish defaults to "loiter";
                   ``vehicles.flight_limits``)
    [output]       waypoints, plan, geojson: files relative to the request
                   (default out/<request name>.waypoints, .plan, .geojson)
    [survey]       polygon = [[lat, lon], ...] | corridor = [...] with width_m, agl_m | gsd_cm,
                   camera = {sensor_w_mm, sensor_h_mm, focal_mm, image_w_px, image_h_px},
                   front_overlap_pct = 75, side_overlap_pct = 65, angle_deg = "auto",
                   agl_tolerance_m = 5, turnaround_m = 20 (``survey.spec``); then [route]
                   start is the takeoff (default: under the survey's entry) and goal where
                   it ends (default: the start), both optional (``app.survey``)

Overrides (CLI flags) use dotted keys, e.g. ``{"planner.seed": 3}``, and are checked like
the file's own keys.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from types import UnionType
from typing import Any, get_args, get_type_hints

from gcs_planner.airspace.model import Airspace
from gcs_planner.airspace.parse import parse_airspace
from gcs_planner.errors import InputError
from gcs_planner.mavlink_ids import Firmware
from gcs_planner.mission.builder import BuildOptions, Finish
from gcs_planner.mission.items import ItemValueError, wire_float
from gcs_planner.planning.limits import (
    DEFAULT_CLEARANCE_M,
    LIMIT_RANGES,
    PAPER_LIMITS,
    LimitOrigin,
    Limits,
    LimitSource,
    RequestKey,
    VehicleParams,
)
from gcs_planner.planning.options import (
    DEFAULT_MFO_VARIANT,
    Check,
    MfoVariant,
    Optimizer,
    Seeding,
    Units,
)
from gcs_planner.planning.route import PAPER_PLANES, Endpoint, MapPoint
from gcs_planner.preflight import PreflightLimits
from gcs_planner.survey.spec import SurveySpec, parse_survey
from gcs_planner.terrain.io import DemFiles, DemRules
from gcs_planner.toml_keys import only_keys, typed_value
from gcs_planner.vehicles.airframes import Airframe, airframe_of
from gcs_planner.vehicles.flight_limits import plane_limits
from gcs_planner.vehicles.lookup import profile_for

__all__ = ["MissionRequest", "PlannerOptions", "Outputs", "load_request", "parse_request",
           "read_toml", "PAPER_MAPS", "DEFAULT_CLEARANCE_M"]

PAPER_MAPS = ("simple", "complex")
MAX_AGENTS = 500  # GSA's pair terms grow with agents squared
MAX_ITERATIONS = 100_000
MAX_PLANES = 201
DEM_ITERATIONS, PAPER_ITERATIONS = 400, 3000
# [constraints] holds the limits whose request key is in that table
_CONSTRAINT_KEYS = tuple(name for name, (key, *_) in LIMIT_RANGES.items()
                         if key.startswith("constraints."))
# [constraints] keys judged before acting on a vehicle, not on the path
_PREFLIGHT_KEYS = tuple(f.name for f in fields(PreflightLimits))
# [mission] key -> BuildOptions field (the wire calls the cruise speed what the file calls speed)
_MISSION_KEYS = {"frame": "frame", "takeoff_alt_m": "takeoff_alt_m",
                 "speed_m_s": "cruise_speed_m_s", "acceptance_radius_m": "acceptance_radius_m",
                 "finish": "finish", "firmware": "firmware"}
# [mission] vehicle -> the MAV_TYPE the mission is built for (QUADROTOR, FIXED_WING)
VEHICLES = {Airframe.COPTER: 2, Airframe.PLANE: 1}
_SPEED_KEY = RequestKey("mission.speed_m_s")


@dataclass(frozen=True, slots=True)
class PlannerOptions:
    algorithm: Optimizer = Optimizer.CGSA
    mfo_variant: MfoVariant = DEFAULT_MFO_VARIANT  # used when algorithm is mfo
    agents: int = 50
    iterations: int = DEM_ITERATIONS  # a paper map's default: PAPER_ITERATIONS
    planes: int | None = None  # None: scaled to the route (paper map: 11)
    corridor_m: float | None = None
    seed: int = 0
    seeding: Seeding = Seeding.TERRAIN
    check: Check = Check.SEGMENTS
    units: Units = Units.DEG


@dataclass(frozen=True, slots=True)
class Outputs:
    waypoints: Path | None = None
    plan: Path | None = None
    geojson: Path | None = None


@dataclass(frozen=True, slots=True)
class MissionRequest:
    """A whole request; ``source`` is the TOML file, relative paths are resolved against it.

    ``start``/``goal`` are ``Endpoint``s on a DEM, ``MapPoint``s (or None for the paper's S
    and T) on a paper map; ``limits`` holds ``[constraints]`` and ``terrain.vertical_error_m``
    with the terrain's defaults resolved (a plane's climb limit included); ``mission`` the
    builder's options; ``speed_source`` where ``mission.cruise_speed_m_s`` came from;
    ``airspace`` the zones of ``[airspace]`` and ``[[zones]]`` (``airspace.parse``).
    """

    name: str
    start: Endpoint | MapPoint | None = None
    goal: Endpoint | MapPoint | None = None
    dem: Path | DemFiles | None = None
    paper: str | None = None
    limits: Limits = Limits()
    planner: PlannerOptions = field(default_factory=PlannerOptions)
    mission: BuildOptions = field(default_factory=BuildOptions)
    outputs: Outputs = field(default_factory=Outputs)
    source: Path | None = None
    preflight: PreflightLimits = PreflightLimits()
    speed_source: LimitSource = _SPEED_KEY
    airspace: Airspace = field(default_factory=Airspace)
    dem_rules: DemRules = DemRules()
    survey: SurveySpec | None = None

    @property
    def airframe(self) -> Airframe:
        """What the mission is built for: ``[mission] vehicle``."""
        return airframe_of(self.mission.vehicle_type) or Airframe.COPTER

    @property
    def clearance_m(self) -> float:
        return self.limits.clearance_m

    @property
    def vertical_error_m(self) -> float:
        return self.limits.vertical_error_m

    @property
    def required_clearance_m(self) -> float:
        """``clearance_m`` plus the DEM's vertical error: what every en-route leg must prove."""
        return self.limits.required_m


_TOP_LEVEL = ("route", "terrain", "constraints", "planner", "mission", "output", "airspace",
              "zones", "survey")


def load_request(path: str | Path, overrides: Mapping[str, Any] | None = None) -> MissionRequest:
    """Read and check a TOML request; ``overrides`` (dotted keys) win over the file."""
    source = Path(path)
    return parse_request(read_toml(source), source=source, overrides=overrides)


def read_toml(source: Path) -> dict[str, Any]:
    """The decoded TOML file ``source``; InputError naming it when unreadable or invalid."""
    try:
        text = source.read_text(encoding="utf-8-sig")  # a BOM (Windows editors) is dropped
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read the request: {err}", path=str(source)) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"not valid TOML: {err}", path=str(source)) from None
    except RecursionError:  # tomllib recurses per nested array or inline table
        raise InputError("not valid TOML: nested too deeply", path=str(source)) from None
    return data


def parse_request(data: Mapping[str, Any], *, source: Path | None = None,
                  overrides: Mapping[str, Any] | None = None) -> MissionRequest:
    """Check a decoded request table and build the request (see the module docstring)."""
    where = None if source is None else str(source)
    merged = _with_overrides(data, overrides or {}, where)
    only_keys(merged, _TOP_LEVEL, "", where)
    base = source.parent if source is not None else Path(".")
    route = _table(merged, "route", where)
    only_keys(route, ("start", "goal"), "route", where)
    terrain = _table(merged, "terrain", where)
    only_keys(terrain, ("dem", "paper", "vertical_error_m", *_DEM_RULE_KEYS), "terrain", where)
    if "dem" in terrain and "paper" in terrain:
        raise InputError("give either 'dem' or 'paper', not both", path=where, field="terrain")
    paper = typed_value(terrain, "paper", str, "terrain", where)
    if paper is not None and paper not in PAPER_MAPS:
        raise InputError(f"must be one of {', '.join(PAPER_MAPS)}, got {paper!r}", path=where,
                         field="terrain.paper")
    dem = _dem_paths(terrain, base, where)
    dem_rules = _dem_rules(terrain, paper, base, where)
    constraints = _table(merged, "constraints", where)
    only_keys(constraints, (*_CONSTRAINT_KEYS, *_PREFLIGHT_KEYS), "constraints", where)
    preflight = _at(where, lambda: PreflightLimits(**_values(
        {k: v for k, v in constraints.items() if k in _PREFLIGHT_KEYS}, PreflightLimits,
        "constraints", where)))
    limits = _at(where, lambda: replace(
        PAPER_LIMITS if paper else Limits(),
        **_values({k: v for k, v in constraints.items() if k not in _PREFLIGHT_KEYS}, Limits,
                  "constraints", where, _CONSTRAINT_KEYS),
        **_values(terrain, Limits, "terrain", where, ("vertical_error_m",))))
    planner = replace(PlannerOptions(), **_values(_table(merged, "planner", where),
                                                  PlannerOptions, "planner", where))
    if paper:  # the paper's T and n unless given
        given = _table(merged, "planner", where)
        planner = replace(planner, iterations=given.get("iterations", PAPER_ITERATIONS),
                          planes=given.get("planes", PAPER_PLANES))
    output = _values(_table(merged, "output", where), Outputs, "output", where)
    mission_table = _table(merged, "mission", where)
    mission = _mission(mission_table, where)
    speed_source: LimitSource = _SPEED_KEY
    if airframe_of(mission.vehicle_type) is Airframe.PLANE:
        mission, limits, speed_source = _plane(mission, limits, mission_table, constraints, where)
    airspace = parse_airspace(merged, base=base, where=where)
    request = MissionRequest(
        name=source.stem if source is not None else "request",
        start=_point(route, "start", paper, where), goal=_point(route, "goal", paper, where),
        dem=dem, paper=paper, limits=limits, planner=planner,
        mission=mission, preflight=preflight, speed_source=speed_source, airspace=airspace,
        outputs=Outputs(**{k: base / v for k, v in output.items()}), source=source,
        dem_rules=dem_rules, survey=_survey(merged, where))
    _check_semantics(request, where)
    return request


def _dem_paths(terrain: Mapping[str, Any], base: Path, where: str | None
               ) -> Path | DemFiles | None:
    """``[terrain] dem``: one file or folder, or a non-empty list of them (a mosaic's tiles),
    relative to the request; one path however given, a tuple for several."""
    if "dem" not in terrain:
        return None
    value = terrain["dem"]
    if isinstance(value, str):
        return base / value
    if (not isinstance(value, list | tuple) or not value
            or not all(isinstance(v, str) for v in value)):
        raise InputError(f"must be a file or folder name, or a non-empty list of them, got "
                         f"{value!r}", path=where, field="terrain.dem")
    paths = DemFiles(dict.fromkeys(base / v for v in value))  # a tile named twice is one
    return paths[0] if len(paths) == 1 else paths


_DEM_RULE_KEYS = ("vertical", "nodata", "fill_margin_m", "fallback")
NODATA_RULES = ("refuse", "fill")


def _dem_rules(terrain: Mapping[str, Any], paper: str | None, base: Path,
               where: str | None) -> DemRules:
    """``[terrain]`` vertical, nodata, fill_margin_m and fallback, checked at the door."""
    from gcs_planner.terrain.vertical import parse_vertical

    given = [k for k in _DEM_RULE_KEYS if k in terrain]
    if paper is not None and given:
        raise InputError("applies to a DEM, not a paper map", path=where,
                         field=f"terrain.{given[0]}")
    vertical = typed_value(terrain, "vertical", str, "terrain", where)
    if vertical is not None:
        try:
            parse_vertical(vertical)
        except ValueError as err:
            raise InputError(str(err), path=where, field="terrain.vertical") from None
    rule = typed_value(terrain, "nodata", str, "terrain", where) or "refuse"
    if rule not in NODATA_RULES:
        raise InputError(f"must be one of {', '.join(NODATA_RULES)}, got {rule!r}", path=where,
                         field="terrain.nodata")
    margin = typed_value(terrain, "fill_margin_m", float, "terrain", where)
    if margin is not None and rule != "fill":
        raise InputError('only with nodata = "fill"', path=where, field="terrain.fill_margin_m")
    if margin is not None and margin < 0:
        raise InputError(f"must be >= 0, got {margin:g}", path=where,
                         field="terrain.fill_margin_m")
    fallback = typed_value(terrain, "fallback", str, "terrain", where)
    return DemRules(vertical=vertical, fill=rule == "fill", fill_margin_m=margin,
                    fallback=None if fallback is None else base / fallback)


def _at(where: str | None, build: Any) -> Any:
    """``build()``, its InputError (which names the request key) located in the file."""
    try:
        return build()
    except InputError as err:
        raise InputError(err.message, path=where, field=err.field) from None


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


def _table(data: Mapping[str, Any], name: str, where: str | None) -> dict[str, Any]:
    value = data.get(name, {})
    if not isinstance(value, dict):
        raise InputError("must be a table", path=where, field=name)
    return value




def _kind(annotation: Any) -> Any:
    """The type a field's TOML value must have: ``X | None`` -> X, a path -> str."""
    if isinstance(annotation, UnionType):
        annotation = next(a for a in get_args(annotation) if a is not type(None))
    return str if annotation is Path else annotation


def _values(table: Mapping[str, Any], cls: type, prefix: str, where: str | None,
            names: tuple[str, ...] | None = None) -> dict[str, Any]:
    """The checked values of ``table`` for fields ``names`` of ``cls`` (default all);
    any other key is refused."""
    hints = get_type_hints(cls)
    names = tuple(f.name for f in fields(cls)) if names is None else names
    if prefix != "terrain":  # [terrain] is checked as a whole by parse_request
        only_keys(table, names, prefix, where)
    return {name: typed_value(table, name, _kind(hints[name]), prefix, where)
            for name in names if name in table}


def _plane(mission: BuildOptions, limits: Limits, table: Mapping[str, Any],
           constraints: Mapping[str, Any], where: str | None
           ) -> tuple[BuildOptions, Limits, LimitSource]:
    """A plane's builder options and limits: its cruise airspeed unless ``speed_m_s`` is
    given, and its steepest climb unless ``max_climb_deg`` is given and stricter."""
    profile = profile_for(mission.firmware, mission.vehicle_type)
    if profile.firmware is not Firmware.ARDUPILOT:
        raise InputError(f"a plane is planned for ArduPlane only (its flown path was measured "
                         f"there); {profile.label} is not", path=where, field="mission.firmware")
    plane = plane_limits(profile)
    speed_source: LimitSource = _SPEED_KEY
    if "finish" not in table:
        mission = replace(mission, finish=Finish.LOITER)  # it circles over the goal
    if "speed_m_s" not in table:
        mission = replace(mission, cruise_speed_m_s=plane.airspeed.value)
        speed_source = VehicleParams(plane.climb_source.airframe, (plane.airspeed,))
    given = "max_climb_deg" in constraints
    if not (given and limits.max_climb_deg <= plane.climb_deg):
        limits = replace(limits, max_climb_deg=plane.climb_deg, origins=(
            *limits.origins, LimitOrigin("max_climb_deg", plane.climb_source)))
    return mission, limits, speed_source


def _vehicle(table: Mapping[str, Any], where: str | None) -> int:
    """``[mission] vehicle`` as the MAV_TYPE its mission is built for (default copter)."""
    name = typed_value(table, "vehicle", str, "mission", where)
    if name is None:
        return VEHICLES[Airframe.COPTER]
    for airframe, mav_type in VEHICLES.items():
        if name == airframe.value:
            return mav_type
    raise InputError(f"must be one of {', '.join(a.value for a in VEHICLES)}, got {name!r}",
                     path=where, field="mission.vehicle")


def _mission(table: Mapping[str, Any], where: str | None) -> BuildOptions:
    """``[mission]`` as builder options, checked by the builder's own rules."""
    only_keys(table, (*_MISSION_KEYS, "vehicle"), "mission", where)
    hints = get_type_hints(BuildOptions)
    values: dict[str, Any] = {key: typed_value(table, key, _kind(hints[f]), "mission", where)
                              for key, f in _MISSION_KEYS.items() if key in table}
    _check_wire_numbers({f"mission.{k}": v for k, v in values.items()
                         if isinstance(v, float)}, where)
    keys = {f: f"mission.{k}" for k, f in _MISSION_KEYS.items()}
    vehicle_type = _vehicle(table, where)
    try:
        return BuildOptions(**{_MISSION_KEYS[k]: v for k, v in values.items()},
                            vehicle_type=vehicle_type)
    except InputError as err:
        raise InputError(err.message, path=where, field=keys.get(err.field or "")) from None


_GEODETIC_KEYS = ("lat", "lon", "alt_m", "alt_ref", "heading_deg")


def _point(route: Mapping[str, Any], key: str, paper: str | None,
           where: str | None) -> Endpoint | MapPoint | None:
    """``route.<key>``: lat/lon (and alt) on a DEM, x/y/z metres on a paper map."""
    if key not in route:
        return None
    table, name = route[key], f"route.{key}"
    if not isinstance(table, dict):
        raise InputError("must be a table such as {lat = 46.05, lon = -29.9}", path=where,
                         field=name)
    only_keys(table, (*_GEODETIC_KEYS, *MapPoint._fields), name, where)
    local = any(k in table for k in MapPoint._fields)
    keys, other = (MapPoint._fields, _GEODETIC_KEYS) if local else (_GEODETIC_KEYS,
                                                                    MapPoint._fields)
    if any(k not in table for k in keys[:3 if local else 2]) or any(k in table for k in other):
        raise InputError("give lat and lon (and optionally alt_m, alt_ref, heading_deg), or x, "
                         "y and z on a paper map", path=where, field=name)
    if local != (paper is not None):
        wanted = "x, y, z" if paper else "lat, lon"
        raise InputError(f"on this terrain the point must be given as {wanted}", path=where,
                         field=name)
    hints = {k: float for k in keys} if local else get_type_hints(Endpoint)
    values = {k: typed_value(table, k, _kind(hints[k]), name, where) for k in keys if k in table}
    _check_wire_numbers({f"{name}.{k}": v for k, v in values.items() if k in ("alt_m", "z")},
                        where)
    try:
        return MapPoint(**values) if local else Endpoint(**values)
    except InputError as err:
        raise InputError(err.message, path=where, field=f"{name}.{err.field}") from None


def _survey(data: Mapping[str, Any], where: str | None) -> SurveySpec | None:
    if "survey" not in data:
        return None
    try:
        return parse_survey(data["survey"])
    except InputError as err:
        raise InputError(err.message, path=where, field=err.field) from None


def _check_semantics(request: MissionRequest, where: str | None) -> None:
    if request.survey is not None and request.paper is not None:
        raise InputError("a survey is planned over a DEM, not a paper map", path=where,
                         field="survey")
    if (request.paper is None and request.survey is None
            and (request.start is None or request.goal is None)):
        raise InputError("a route needs both start and goal (only paper maps have defaults)",
                         path=where, field="route")
    p = request.planner
    ranges = (("planner.agents", p.agents, 2, MAX_AGENTS), ("planner.iterations", p.iterations, 1,
              MAX_ITERATIONS), ("planner.planes", p.planes, 3, MAX_PLANES),
              ("planner.seed", p.seed, 0, None))
    for name, value, least, most in ranges:
        if value is not None and value < least:
            raise InputError(f"must be >= {least}, got {value}", path=where, field=name)
        if value is not None and most is not None and value > most:
            raise InputError(f"must be <= {most}, got {value}", path=where, field=name)
    if p.corridor_m is not None and not p.corridor_m > 0:
        raise InputError(f"must be > 0, got {p.corridor_m}", path=where,
                         field="planner.corridor_m")
    if isinstance(request.goal, Endpoint) and request.goal.heading_deg is not None:
        raise InputError("a goal has no heading (a plane's landing heading is chosen for its "
                         "terrain)", path=where, field="route.goal.heading_deg")
    _check_ends_in_airspace(request, where)
    if (isinstance(request.start, Endpoint) and request.start.heading_deg is not None
            and request.airframe is not Airframe.PLANE):
        raise InputError('the takeoff heading is a plane\'s ([mission] vehicle = "plane"); a '
                         "copter climbs where it stands", path=where,
                         field="route.start.heading_deg")


def _check_ends_in_airspace(request: MissionRequest, where: str | None) -> None:
    """A start or goal inside a keep-out zone, or outside the keep-in zone: refused naming
    the zone (horizontally: a vehicle there is in the zone's column whatever its height)."""
    if not request.airspace.zones:
        return
    from gcs_planner.airspace.distance import leg_zone_distances
    from gcs_planner.airspace.model import Keep

    for key in ("start", "goal"):
        point = getattr(request, key)
        if not isinstance(point, Endpoint):
            continue
        here = [(point.lat, point.lon, 0.0)]
        # only the horizontal distance is used: the floor and ceiling do not matter here
        for d in leg_zone_distances(here, here, request.airspace,
                                    ground=lambda lat, lon: 0.0):
            if d.horizontal_m < 0:
                side = "inside keep-out" if d.keep is Keep.OUT else "outside keep-in"
                raise InputError(f"the {key} is {side} zone {d.zone!r} ({-d.horizontal_m:.1f} m "
                                 "from its edge)", path=where, field=f"route.{key}")


def _check_wire_numbers(numbers: Mapping[str, float], where: str | None) -> None:
    """Numbers (by request key) that become mission item params or altitudes must fit the
    wire's float32 (``mission.items.wire_float``, the readers' rule), checked at the door."""
    for key, value in numbers.items():
        try:
            wire_float(key.rpartition(".")[2], value)
        except ItemValueError as err:
            raise InputError(str(err), path=where, field=key) from None
