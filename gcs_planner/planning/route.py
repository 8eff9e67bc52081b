"""A route request (two lat/lon points on a DEM, or a paper map), and the path problem it becomes.

On a DEM, defaults scale with the route length L: about one plane per 250 m (6..41 planes)
and a corridor 30 % of L wide (300..2000 m), so a 6 km route gets 25 planes over 1.8 km
rather than the paper's 11 planes over 200 m. A paper map keeps the paper's problem (its
planes along x, its box). Every check on the request raises ``InputError`` naming the
request key, before any optimization runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple, NoReturn

import numpy as np
from numpy.typing import NDArray

from gcs_planner.airspace.model import Airspace
from gcs_planner.errors import InputError
from gcs_planner.geo import RouteFrame, route_to_geodetic
from gcs_planner.planning.corridor import Corridor, build_corridor
from gcs_planner.planning.cost import CostConfig
from gcs_planner.planning.limits import Limits
from gcs_planner.planning.options import (
    DEFAULT_MFO_VARIANT,
    AltRef,
    Check,
    MfoVariant,
    Optimizer,
    Seeding,
    Units,
    parse_option,
)
from gcs_planner.planning.problem import PathProblem
from gcs_planner.planning.zones import (
    DETOUR_SLACK_M,
    detour_half_width_m,
    guide_track,
    route_zones,
    zone_term,
)
from gcs_planner.terrain.dem import Terrain
from gcs_planner.terrain.synthetic import PaperEnvironment, local_to_geodetic

__all__ = ["Endpoint", "MapPoint", "RouteRequest", "RouteSettings", "resolve_settings",
           "route_problem", "endpoint_amsl_m", "geodetic_waypoints", "PLANE_STEP_M",
           "PAPER_PLANES"]

FloatArray = NDArray[np.float64]
PLANE_STEP_M = 250.0
PLANNING_STEP_MIN_M = 30.0
SURVEY_STEP_M = 10.0
"""A DEM with posts closer than ``SURVEY_STEP_M`` (a survey or LiDAR grid) is planned as if
its posts were ``PLANNING_STEP_MIN_M`` apart (SRTM's): at its own 1 m a 5 km route would
need 30 M corridor posts. The corridor's ground profiles still bound the DEM exactly across
the corridor (``corridor``), and every leg is proven on the DEM's own posts and lifted where
it is low (``planner``); SRTM, Copernicus and the default tile keep their own spacing."""
MAX_DEFAULT_PLANES = 41  # planes a route gets by default at most (one per PLANE_STEP_M)
PAPER_PLANES = 11  # the paper's n (ALGORITHMS.md 4.5)
_MAX_SAMPLED_HEADING_DEG = 45.0  # segments up to this far off the axis are sampled finely enough


@dataclass(frozen=True, slots=True)
class Endpoint:
    """A start or goal: degrees, and a height above ground (``"agl"``) or sea level.
    ``heading_deg`` (a plane's start only): the takeoff heading, degrees from north (None:
    the planner picks the clearest climb-out nearest the goal).

    Lat/lon are taken at 1e-7 degrees, as missions store them (degE7), so the point checked
    against the DEM is the point written and flown.
    """

    lat: float
    lon: float
    alt_m: float = 50.0
    alt_ref: AltRef = AltRef.AGL
    heading_deg: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lat) and -90.0 <= self.lat <= 90.0):
            raise InputError(f"latitude must lie in -90..90 degrees, got {self.lat}", field="lat")
        if not (math.isfinite(self.lon) and -180.0 <= self.lon <= 360.0):
            raise InputError(f"longitude must lie in -180..360 degrees, got {self.lon}",
                             field="lon")
        object.__setattr__(self, "alt_ref", parse_option(AltRef, self.alt_ref, "alt_ref"))
        heading = self.heading_deg
        if heading is not None and not (math.isfinite(heading) and 0.0 <= heading < 360.0):
            raise InputError(f"must lie in 0..360 degrees from north, got {heading}",
                             field="heading_deg")
        object.__setattr__(self, "lat", round(float(self.lat) * 1e7) / 1e7)
        object.__setattr__(self, "lon", round(float(self.lon) * 1e7) / 1e7)


class MapPoint(NamedTuple):
    """A start or goal on a paper map: metres in the map's frame, ``z`` AMSL."""

    x: float
    y: float
    z: float


@dataclass(frozen=True, slots=True, eq=False)
class RouteRequest:
    """Everything a route plan needs, on a DEM or on one of the paper's maps.

    On a DEM the endpoints are ``Endpoint``s; on a paper map (``paper``; ``terrain`` is then
    the map placed as a DEM, ``synthetic.paper_dem``) they are ``MapPoint``s, None for the
    paper's S and T. Distances in metres, angles in degrees. ``None`` means "scaled to the
    route" (corridor, planes; a paper map has 11 planes). ``margin_m`` is extra clearance the
    optimizer aims for, for legs to keep between the optimizer's segment samples; the plan is
    judged against ``limits`` exactly on the DEM itself. Errors name the request key, with
    ``source`` (the request file) as their path and the DEM in the message. ``airspace``
    (None: none) holds the zones the path keeps to and their margin (``planning.zones``);
    a corridor scaled to the route is widened to pass the keep-out zones across it.
    """

    start: Endpoint | MapPoint | None
    goal: Endpoint | MapPoint | None
    terrain: Terrain
    limits: Limits = Limits()
    corridor_m: float | None = None
    n_planes: int | None = None
    margin_m: float = 2.0
    algorithm: Optimizer = Optimizer.CGSA
    mfo_variant: MfoVariant = DEFAULT_MFO_VARIANT  # used when algorithm is mfo
    seeding: Seeding = Seeding.TERRAIN
    check: Check = Check.SEGMENTS
    units: Units = Units.DEG
    iterations: int = 400
    agents: int = 50
    terrain_name: str | None = None
    paper: PaperEnvironment | None = None
    source: str | None = None
    airspace: Airspace | None = None

    def __post_init__(self) -> None:
        for name, kind in (("algorithm", Optimizer), ("mfo_variant", MfoVariant),
                           ("seeding", Seeding), ("check", Check), ("units", Units)):
            object.__setattr__(self, name, parse_option(kind, getattr(self, name), name))
        checks = ((self.margin_m >= 0, "margin_m", "must be >= 0", self.margin_m),
                  (self.corridor_m is None or self.corridor_m > 0, "planner.corridor_m",
                   "must be > 0", self.corridor_m),
                  (self.n_planes is None or self.n_planes >= 3, "planner.planes",
                   "must be >= 3", self.n_planes),
                  (self.iterations >= 1, "planner.iterations", "must be >= 1",
                   self.iterations),
                  (self.agents >= 2, "planner.agents", "must be >= 2", self.agents))
        for ok, field, rule, value in checks:
            if not ok:
                self.refuse(f"{rule}, got {value}", field)

    @property
    def where(self) -> str | None:
        """The terrain file or name for error messages."""
        return self.terrain_name or getattr(self.terrain, "source", None) or None

    def refuse(self, message: str, field: str) -> NoReturn:
        """Raise ``InputError`` naming ``field``, the request file and the DEM."""
        where, source = self.where, self.source
        if self.paper is None and source is not None and where not in (None, source):
            message += f" (DEM {where})"
        raise InputError(message, path=source or where, field=field)


@dataclass(frozen=True, slots=True)
class RouteSettings:
    """The values a plan actually used, defaults resolved (metres unless named)."""

    length_m: float
    corridor_m: float
    n_planes: int
    plane_step_m: float
    grid_spacing_m: float
    dem_spacing_m: float
    segment_samples: int
    sample_step_m: float


def resolve_settings(request: RouteRequest, frame: RouteFrame) -> RouteSettings:
    """Corridor, planes and sampling for ``request``, scaled to the route length."""
    length = frame.length_m
    width = request.corridor_m or float(np.clip(round(0.3 * length, -1), 300.0, 2000.0))
    n = request.n_planes or int(np.clip(math.ceil(length / PLANE_STEP_M) + 1, 6,
                                        MAX_DEFAULT_PLANES))
    dem_step = float(request.terrain.min_spacing_m)
    # the resolution the optimizer works at: a survey grid's (finer than SURVEY_STEP_M) is
    # planned as SRTM's, and proven on its own posts
    seen = PLANNING_STEP_MIN_M if dem_step < SURVEY_STEP_M else dem_step
    step = length / (n - 1)
    # Samples every <= half that spacing along segments within 45 deg of the route axis.
    along = 0.5 * seen * math.cos(math.radians(_MAX_SAMPLED_HEADING_DEG))
    samples = max(1, math.ceil(step / along) - 1)
    return RouteSettings(length, float(width), n, step, 0.5 * seen, dem_step, samples,
                         step / (samples + 1))


def endpoint_amsl_m(point: Endpoint, name: str, request: RouteRequest) -> float:
    """The endpoint's AMSL height, checked against the DEM and the clearance.

    Raises ``InputError`` naming the point (``route.<name>``) if it is off the DEM, on a
    void, below ground or below the required clearance.
    """
    ground = float(request.terrain.height(point.lat, point.lon))
    at, field = f"{name} ({point.lat:.7f}, {point.lon:.7f})", f"route.{name}"
    if math.isnan(ground):
        inside = bool(request.terrain.contains(point.lat, point.lon))
        request.refuse(f"{at} is {'on a DEM void' if inside else 'outside the DEM'}", field)
    alt = ground + point.alt_m if point.alt_ref is AltRef.AGL else point.alt_m
    if alt < ground:
        request.refuse(f"{at} is {ground - alt:.1f} m below ground ({ground:.1f} m AMSL)", field)
    required = request.limits.required_m
    if alt - ground < required:
        request.refuse(f"{at} is {alt - ground:.1f} m above ground, below the required "
                       f"clearance of {required:g} m", field)
    return alt


def _check_line(request: RouteRequest, frame: RouteFrame, step_m: float) -> None:
    """Raise ``InputError`` at the first point where the straight route leaves data."""
    x = np.linspace(0.0, frame.length_m, int(math.ceil(frame.length_m / step_m)) + 1)
    lat, lon, _ = route_to_geodetic(x, 0.0, 0.0, frame)
    bad = np.isnan(request.terrain.height(lat, lon))
    if bad.any():
        i = int(np.argmax(bad))
        what = "crosses a DEM void" if request.terrain.contains(lat[i], lon[i]) else \
            "leaves the DEM"
        request.refuse(f"route {what} at ({lat[i]:.7f}, {lon[i]:.7f}), {x[i]:.0f} m from "
                       f"the start", "route")


def _plane_z_bounds(request: RouteRequest, corridor: Corridor, x: FloatArray,
                    clearance: float) -> tuple[FloatArray, FloatArray]:
    """(n-2,) z bounds per interior plane from the known ground across it, metres AMSL."""
    g = corridor.grid
    ys = g.y0 + g.dy * np.arange(g.shape[0])
    cols = g.ground(x[1:-1, None], ys[None, :])
    col = np.clip(np.rint((x[1:-1] - g.x0) / g.dx).astype(np.intp), 0, g.shape[1] - 1)
    known = np.where(corridor.unknown.T[col], np.nan, cols)
    low = np.nanmin(np.where(np.isnan(known), np.inf, known), axis=1) + clearance
    high_ground = np.nanmax(np.where(np.isnan(known), -np.inf, known), axis=1)
    headroom = max(300.0, 0.1 * corridor.frame.length_m)
    high = high_ground + (request.limits.ceiling_agl_m or clearance + headroom)
    ceiling = request.limits.ceiling_amsl_m
    if ceiling is not None:  # whole cm below it: altitudes are rounded up
        high = np.minimum(high, math.floor(ceiling * 100.0) / 100.0)
    return low, high


def _impossible(request: RouteRequest, corridor: Corridor, x: FloatArray,
                low: FloatArray, high: FloatArray) -> None:
    """Raise ``InputError`` if some plane has no height between clearance and ceiling."""
    blocked = ~(low < high)
    if blocked.any():
        i = int(np.argmax(blocked))
        lat, lon, _ = route_to_geodetic(x[i + 1], 0.0, 0.0, corridor.frame)
        ceiling = request.limits.ceiling_amsl_m
        request.refuse(
            f"clearance {request.limits.required_m:g} m is impossible under the ceiling "
            f"{ceiling if ceiling is not None else float('nan'):g} m AMSL: the lowest ground "
            f"across the corridor near ({float(lat):.7f}, {float(lon):.7f}) needs "
            f"{low[i]:.1f} m", _CEILING_KEY)


_CEILING_KEY = "constraints.ceiling_amsl_m"


def _cost_config(request: RouteRequest, segment_samples: int = 9) -> CostConfig:
    """The cost's thresholds from the request's limits, margin and checks (one derivation)."""
    try:
        return CostConfig(request.limits, request.margin_m, units=request.units,
                          check=request.check, segment_samples=segment_samples)
    except InputError as err:
        request.refuse(err.message, err.field or "constraints")


def route_problem(request: RouteRequest) -> tuple[PathProblem, Corridor | None, RouteSettings]:
    """The path problem of ``request`` with its corridor (None on a paper map) and settings.

    Raises
    ------
    InputError
        For endpoints off the DEM (or the paper map), on voids, below ground or below the
        clearance; a route leaving the DEM or crossing a void; a clearance impossible under
        the ceiling.
    """
    if request.paper is not None:
        return _paper_problem(request, request.paper)
    s, t = request.start, request.goal
    if not (isinstance(s, Endpoint) and isinstance(t, Endpoint)):
        request.refuse("on a DEM the route needs a lat/lon start and goal", "route")
    try:
        frame = RouteFrame.from_endpoints(s.lat, s.lon, t.lat, t.lon)
    except ValueError as err:
        request.refuse(str(err), "route.goal")
    z_s = endpoint_amsl_m(s, "start", request)
    z_t = endpoint_amsl_m(t, "goal", request)
    settings = resolve_settings(request, frame)
    zones = () if request.airspace is None else route_zones(request.airspace, frame)
    margin = 0.0 if request.airspace is None else request.airspace.margin_m
    guide = None
    if zones:
        assert request.airspace is not None
        guide = guide_track(request.airspace, s, t, settings.sample_step_m)
    if zones and request.corridor_m is None:  # room to pass the zones across the line
        half = (detour_half_width_m(zones, frame.length_m, margin_m=margin) if guide is None
                else float(np.abs(guide[:, 1]).max()) + DETOUR_SLACK_M)
        settings = replace(settings, corridor_m=max(settings.corridor_m, 2.0 * half))
    _check_line(request, frame, 0.5 * settings.dem_spacing_m)
    ceiling = request.limits.ceiling_amsl_m
    if ceiling is not None and max(z_s, z_t) > ceiling:
        request.refuse(f"start/goal height {max(z_s, z_t):.1f} m is above the ceiling "
                       f"{ceiling:g} m AMSL", _CEILING_KEY)
    config = _cost_config(request, settings.segment_samples)
    corridor = build_corridor(request.terrain, frame, width_m=settings.corridor_m,
                              spacing_m=settings.grid_spacing_m)
    x = np.linspace(0.0, frame.length_m, settings.n_planes)
    low, high = _plane_z_bounds(request, corridor, x, config.clearance_m)
    _impossible(request, corridor, x, low, high)
    config = replace(config, h_max_m=float(ceiling or high.max() + 1.0))
    half = 0.5 * settings.corridor_m
    term = None if not zones else zone_term(zones, (-half, half), margin_m=margin,
                                             sample_step_m=settings.sample_step_m)
    guide_y = None
    if guide is not None and np.all(np.diff(guide[:, 0]) >= 0.0):  # a track along x
        guide_y = np.interp(x, guide[:, 0], guide[:, 1])
    problem = PathProblem(corridor.grid, (0.0, 0.0, z_s), (frame.length_m, 0.0, z_t),
                          settings.n_planes, (-half, half), (float(low.min()),
                                                             float(high.max())),
                          config, (low, high), columns=corridor.upper_columns, zones=term,
                          guide_y=guide_y)
    return problem, corridor, settings


def _paper_problem(request: RouteRequest, env: PaperEnvironment
                   ) -> tuple[PathProblem, None, RouteSettings]:
    """The paper's plane decomposition (section 2.1) on its own map, in the map's metres."""
    start = _map_point(request, request.start, env, "start")
    goal = _map_point(request, request.goal, env, "goal")
    config = _cost_config(request)
    n = request.n_planes or PAPER_PLANES
    problem = PathProblem(env.terrain, start, goal, n, env.y_bounds, env.z_bounds, config)
    length, step = goal[0] - start[0], env.terrain.dx
    settings = RouteSettings(length, env.y_bounds[1] - env.y_bounds[0], n, length / (n - 1),
                             step, step, config.segment_samples,
                             length / (n - 1) / (config.segment_samples + 1))
    return problem, None, settings


def _map_point(request: RouteRequest, point: object, env: PaperEnvironment,
               name: str) -> tuple[float, float, float]:
    """The start or goal on the paper map (its S or T by default), checked to lie on it."""
    if point is None:
        return env.start if name == "start" else env.goal
    if not isinstance(point, MapPoint):
        request.refuse("on a paper map the point must be given as x, y, z", f"route.{name}")
    grid = env.terrain
    if not (grid.x0 <= point.x <= grid.x1 and grid.y0 <= point.y <= grid.y1):
        request.refuse(f"({point.x:g}, {point.y:g}) is outside the {env.name} map "
                       f"(x {grid.x0:g}..{grid.x1:g}, y {grid.y0:g}..{grid.y1:g} m)",
                       f"route.{name}")
    return (float(point.x), float(point.y), float(point.z))


def geodetic_waypoints(problem: PathProblem, x: FloatArray,
                       frame: RouteFrame | None) -> FloatArray:
    """(n, 3) (lat deg, lon deg, alt AMSL m) of decision vector ``x``: in the route
    ``frame``, or on a paper map (None) where the map is placed (``synthetic.PAPER_ORIGIN``)."""
    w = problem.waypoints(x)
    if frame is None:
        return np.column_stack(local_to_geodetic(w[:, 0], w[:, 1], w[:, 2]))
    lat, lon, alt = route_to_geodetic(w[:, 0], w[:, 1], w[:, 2], frame)
    return np.column_stack([lat, lon, alt])
