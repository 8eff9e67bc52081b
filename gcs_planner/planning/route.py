"""A route request between two lat/lon points, its defaults, and the path problem it becomes.

Defaults scale with the route length L: about one plane per 250 m (6..41 planes) and a
corridor 30 % of L wide (300..2000 m), so a 6 km route gets 25 planes over 1.8 km rather than
the paper's 11 planes over 200 m. Every check on the request raises ``InputError`` naming the
point or field, before any optimization runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from gcs_planner.errors import InputError
from gcs_planner.geo import RouteFrame, route_to_geodetic
from gcs_planner.planning.corridor import Corridor, build_corridor
from gcs_planner.planning.cost import CostConfig
from gcs_planner.planning.problem import PathProblem
from gcs_planner.terrain.dem import Terrain

__all__ = ["Endpoint", "RouteRequest", "RouteSettings", "resolve_settings", "route_problem",
           "endpoint_amsl_m", "geodetic_waypoints", "PLANE_STEP_M"]

FloatArray = NDArray[np.float64]
AltRef = Literal["agl", "amsl"]
Algorithm = Literal["cgsa", "gsa", "mfo"]
Seeding = Literal["terrain", "uniform"]
PLANE_STEP_M = 250.0
MAX_DEFAULT_PLANES = 41  # planes a route gets by default at most (one per PLANE_STEP_M)
_MAX_SAMPLED_HEADING_DEG = 45.0  # segments up to this far off the axis are sampled finely enough


@dataclass(frozen=True, slots=True)
class Endpoint:
    """A start or goal: degrees, and a height above ground (``"agl"``) or sea level.

    Lat/lon are taken at 1e-7 degrees, as missions store them (degE7), so the point checked
    against the DEM is the point written and flown.
    """

    lat: float
    lon: float
    alt_m: float = 50.0
    alt_ref: AltRef = "agl"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lat) and -90.0 <= self.lat <= 90.0):
            raise InputError(f"latitude must lie in -90..90 degrees, got {self.lat}", field="lat")
        if not (math.isfinite(self.lon) and -180.0 <= self.lon <= 360.0):
            raise InputError(f"longitude must lie in -180..360 degrees, got {self.lon}",
                             field="lon")
        if self.alt_ref not in ("agl", "amsl"):
            raise InputError(f"alt_ref must be 'agl' or 'amsl', got {self.alt_ref!r}",
                             field="alt_ref")
        object.__setattr__(self, "lat", round(float(self.lat) * 1e7) / 1e7)
        object.__setattr__(self, "lon", round(float(self.lon) * 1e7) / 1e7)


@dataclass(frozen=True, slots=True, eq=False)
class RouteRequest:
    """Everything a route plan needs; every field but the endpoints and terrain is optional.

    Distances in metres, angles in degrees. ``None`` means "scaled to the route" (corridor,
    planes) or "no limit" (ceilings). ``margin_m`` is extra clearance the optimizer aims for,
    for legs to keep between the optimizer's segment samples; the plan is judged against
    ``required_clearance_m`` (``clearance_m`` plus the DEM's ``vertical_error_m``) exactly on
    the DEM itself.
    """

    start: Endpoint
    goal: Endpoint
    terrain: Terrain
    clearance_m: float = 30.0
    ceiling_amsl_m: float | None = None
    ceiling_agl_m: float | None = None
    max_turn_deg: float = 60.0
    max_climb_deg: float = 45.0
    corridor_m: float | None = None
    n_planes: int | None = None
    margin_m: float = 2.0
    algorithm: Algorithm = "cgsa"
    seeding: Seeding = "terrain"
    iterations: int = 400
    agents: int = 50
    terrain_name: str | None = None
    vertical_error_m: float = 0.0

    def __post_init__(self) -> None:
        _check(self.clearance_m >= 0 and self.margin_m >= 0, "clearance_m",
               f"clearance_m and margin_m must be >= 0, got {self.clearance_m}, {self.margin_m}")
        _check(self.vertical_error_m >= 0, "vertical_error_m",
               f"vertical_error_m must be >= 0, got {self.vertical_error_m}")
        if self.ceiling_agl_m is not None:
            least = self.required_clearance_m + self.margin_m
            _check(self.ceiling_agl_m > least, "ceiling_agl_m",
                   f"ceiling_agl_m must exceed the clearance plus DEM error and margin "
                   f"({least:g} m), got {self.ceiling_agl_m}")
        _check(0 < self.max_turn_deg <= 180, "max_turn_deg",
               f"max_turn_deg must be in (0, 180], got {self.max_turn_deg}")
        _check(0 < self.max_climb_deg < 90, "max_climb_deg",
               f"max_climb_deg must be in (0, 90), got {self.max_climb_deg}")
        _check(self.corridor_m is None or self.corridor_m > 0, "corridor_m",
               f"corridor_m must be > 0, got {self.corridor_m}")
        _check(self.n_planes is None or self.n_planes >= 3, "n_planes",
               f"n_planes must be >= 3, got {self.n_planes}")
        _check(self.algorithm in ("cgsa", "gsa", "mfo"), "algorithm",
               f"algorithm must be 'cgsa', 'gsa' or 'mfo', got {self.algorithm!r}")
        _check(self.seeding in ("terrain", "uniform"), "seeding",
               f"seeding must be 'terrain' or 'uniform', got {self.seeding!r}")
        _check(self.iterations >= 1 and self.agents >= 2, "iterations",
               f"need iterations >= 1 and agents >= 2, got {self.iterations}, {self.agents}")

    @property
    def required_clearance_m(self) -> float:
        """The clearance every leg must prove on the DEM: ``clearance_m + vertical_error_m``."""
        return self.clearance_m + self.vertical_error_m

    @property
    def where(self) -> str | None:
        """The terrain file or name for error messages."""
        return self.terrain_name or getattr(self.terrain, "source", None) or None


def _check(ok: bool, field: str, message: str) -> None:
    if not ok:
        raise InputError(message, field=field)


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
    step = length / (n - 1)
    # Samples every <= half the DEM spacing along segments within 45 deg of the route axis.
    along = 0.5 * dem_step * math.cos(math.radians(_MAX_SAMPLED_HEADING_DEG))
    samples = max(1, math.ceil(step / along) - 1)
    return RouteSettings(length, float(width), n, step, 0.5 * dem_step, dem_step, samples,
                         step / (samples + 1))


def endpoint_amsl_m(point: Endpoint, name: str, request: RouteRequest) -> float:
    """The endpoint's AMSL height, checked against the DEM and the clearance.

    Raises ``InputError`` naming the point if it is off the DEM, on a void, below ground or
    below the requested clearance.
    """
    ground = float(request.terrain.height(point.lat, point.lon))
    at = f"{name} ({point.lat:.7f}, {point.lon:.7f})"
    if math.isnan(ground):
        inside = bool(request.terrain.contains(point.lat, point.lon))
        raise InputError(f"{at} is {'on a DEM void' if inside else 'outside the DEM'}",
                         path=request.where, field=name)
    alt = ground + point.alt_m if point.alt_ref == "agl" else point.alt_m
    if alt < ground:
        raise InputError(f"{at} is {ground - alt:.1f} m below ground ({ground:.1f} m AMSL)",
                         path=request.where, field=name)
    if alt - ground < request.required_clearance_m:
        raise InputError(f"{at} is {alt - ground:.1f} m above ground, below the required "
                         f"clearance of {request.required_clearance_m:g} m", path=request.where,
                         field=name)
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
        raise InputError(f"route {what} at ({lat[i]:.7f}, {lon[i]:.7f}), {x[i]:.0f} m from "
                         f"the start", path=request.where, field="route")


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
    high = high_ground + (request.ceiling_agl_m or clearance + headroom)
    if request.ceiling_amsl_m is not None:  # whole cm below it: altitudes are rounded up
        high = np.minimum(high, math.floor(request.ceiling_amsl_m * 100.0) / 100.0)
    return low, high


def _impossible(request: RouteRequest, corridor: Corridor, x: FloatArray,
                low: FloatArray, high: FloatArray) -> None:
    """Raise ``InputError`` if some plane has no height between clearance and ceiling."""
    blocked = ~(low < high)
    if blocked.any():
        i = int(np.argmax(blocked))
        lat, lon, _ = route_to_geodetic(x[i + 1], 0.0, 0.0, corridor.frame)
        ceiling = request.ceiling_amsl_m
        raise InputError(
            f"clearance {request.required_clearance_m:g} m is impossible under the ceiling "
            f"{ceiling if ceiling is not None else float('nan'):g} m AMSL: the lowest ground "
            f"across the corridor near ({float(lat):.7f}, {float(lon):.7f}) needs "
            f"{low[i]:.1f} m", path=request.where, field="ceiling_amsl_m")


def route_problem(request: RouteRequest) -> tuple[PathProblem, Corridor, RouteSettings]:
    """The path problem of ``request`` in its route frame, with corridor and settings.

    Raises
    ------
    InputError
        For endpoints off the DEM, on voids, below ground or below the clearance; a route
        leaving the DEM or crossing a void; a clearance impossible under the ceiling.
    """
    s, t = request.start, request.goal
    try:
        frame = RouteFrame.from_endpoints(s.lat, s.lon, t.lat, t.lon)
    except ValueError as err:
        raise InputError(str(err), field="goal") from None
    z_s = endpoint_amsl_m(s, "start", request)
    z_t = endpoint_amsl_m(t, "goal", request)
    settings = resolve_settings(request, frame)
    _check_line(request, frame, 0.5 * settings.dem_spacing_m)
    if request.ceiling_amsl_m is not None and max(z_s, z_t) > request.ceiling_amsl_m:
        raise InputError(f"start/goal height {max(z_s, z_t):.1f} m is above the ceiling "
                         f"{request.ceiling_amsl_m:g} m AMSL", path=request.where,
                         field="ceiling_amsl_m")
    corridor = build_corridor(request.terrain, frame, width_m=settings.corridor_m,
                              spacing_m=settings.grid_spacing_m)
    clearance = request.required_clearance_m + request.margin_m
    x = np.linspace(0.0, frame.length_m, settings.n_planes)
    low, high = _plane_z_bounds(request, corridor, x, clearance)
    _impossible(request, corridor, x, low, high)
    config = CostConfig(max_turn_deg=request.max_turn_deg, max_climb_deg=request.max_climb_deg,
                        clearance_m=clearance, ceiling_m=float(request.ceiling_amsl_m or
                                                               high.max() + 1.0),
                        check="segments", segment_samples=settings.segment_samples,
                        ceiling_agl_m=request.ceiling_agl_m)
    half = 0.5 * settings.corridor_m
    problem = PathProblem(corridor.grid, (0.0, 0.0, z_s), (frame.length_m, 0.0, z_t),
                          settings.n_planes, (-half, half), (float(low.min()),
                                                             float(high.max())),
                          config, (low, high), columns=corridor.upper_columns)
    return problem, corridor, settings


def geodetic_waypoints(problem: PathProblem, x: FloatArray, frame: RouteFrame) -> FloatArray:
    """(n, 3) (lat deg, lon deg, alt AMSL m) of decision vector ``x``."""
    w = problem.waypoints(x)
    lat, lon, alt = route_to_geodetic(w[:, 0], w[:, 1], w[:, 2], frame)
    return np.column_stack([lat, lon, alt])

