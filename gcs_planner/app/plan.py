"""The planner service: request -> terrain -> plan -> mission -> checks -> files -> vehicle.

Each step returns a new frozen ``PlanResult``; nothing is written or uploaded for a plan that
failed its checks. The final verdict is computed on the mission as it will be written and
sent (degE7 positions, altitudes rounded up to the centimetre, every flown leg including the
takeoff climb and an RTL's return), with the exact clearance of each leg on the DEM. Many
requests plan through any executor (``plan_requests``), each seeded by its own request.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from gcs_planner.airspace.distance import airspace_fault
from gcs_planner.app import fly as flying
from gcs_planner.app.outputs import default_out_folder, output_kinds
from gcs_planner.app.plane import lifted_for_swaths, plane_route
from gcs_planner.app.result import FloatArray, PlanResult, require_safe
from gcs_planner.app.vehicle import Connection
from gcs_planner.errors import InputError
from gcs_planner.executors import InlineExecutor, open_executor, run_ordered
from gcs_planner.fileio import all_or_nothing, require_folder
from gcs_planner.geo import ceil_cm
from gcs_planner.mission import (
    BuildOptions,
    Firmware,
    Home,
    Mission,
    build_mission,
    mission_warnings,
    save_mission,
)
from gcs_planner.mission.fence_files import save_fence
from gcs_planner.mission.legs import Verdict, judge, planned_legs
from gcs_planner.mission.track import mission_legs
from gcs_planner.mission.zones import mission_zone_distances
from gcs_planner.planning.budget import WorkEstimate, check_budget, plan_estimate
from gcs_planner.planning.planner import RoutePlan, ease_into_ends, plan_route, raise_nodes
from gcs_planner.planning.route import MAX_DEFAULT_PLANES, Endpoint, RouteRequest
from gcs_planner.progress import ProgressFn
from gcs_planner.request import MissionRequest
from gcs_planner.terrain.default_tile import DEFAULT_TILE_NAME, default_dem
from gcs_planner.terrain.dem import Bounds, Terrain, datum_warning, flat_distance_m, local_radii_m
from gcs_planner.terrain.io import (
    DemFiles,
    DemRules,
    dem_paths,
    load_dem,
    modified_ns,
    windowed_posts,
)
from gcs_planner.terrain.nodata import terrain_notes
from gcs_planner.terrain.synthetic import PAPER_ENVIRONMENTS, paper_dem
from gcs_planner.vehicles.airframes import Airframe

if TYPE_CHECKING:
    from gcs_planner.app.fence import FenceArmed
    from gcs_planner.link import VehicleLink
    from gcs_planner.link.flight import OnAlarm
    from gcs_planner.preflight import Preflight

__all__ = ["PlannerService", "request_terrain", "route_request", "plan_verdict", "estimate",
           "BUDGET_FIELDS", "check_budget", "plan_requests", "plan_detached",
           "attached_terrain", "plan_single", "demo_request_path",
           "open_executor"]

BUDGET_FIELDS = "planner.agents x planner.iterations x planner.planes"


class PlannerService:
    """The whole pipeline; ``progress`` receives every long step's events."""

    def __init__(self, *, progress: ProgressFn | None = None,
                 backup_path: Path | None = None, backup_vehicle: str | None = None,
                 on_preflight: Callable[[Preflight], None] | None = None) -> None:
        """``backup_path``: where a vehicle's mission is saved before ours replaces it
        (default a new file in the user's state folder, named by ``backup_vehicle`` too: a
        fleet's vehicles may share a system id); ``on_preflight`` sees every pre-flight
        check's result before anything is sent (and before a refusal)."""
        self.progress = progress
        self.backup_path = backup_path
        self.backup_vehicle = backup_vehicle
        self.on_preflight = on_preflight

    def plan(self, request: MissionRequest) -> PlanResult:
        """Plan ``request`` and build its mission. Infeasible plans are returned, not raised."""
        check_budget(estimate(request), fields=BUDGET_FIELDS, path=_source(request))
        if request.survey is not None:
            from gcs_planner.app.survey import plan_survey_request

            return plan_survey_request(request, self.progress)
        started = time.perf_counter()
        terrain, name = request_terrain(request)
        asked = route_request(request, terrain, name)
        ends = None
        if request.airframe is Airframe.PLANE:
            asked, ends = plane_route(request, asked, terrain)
        plan = plan_route(asked, rng=np.random.default_rng(request.planner.seed),
                          progress=self.progress)
        if ends is None:
            plan, route, mission = _copter(plan, terrain, request)
        else:  # raised where it swings wide over higher ground
            plan, route, mission, _ = lifted_for_swaths(plan, terrain, request, ends)
        # the zones travel with the mission as its geofence (.plan geoFence, GeoJSON)
        mission = dataclasses.replace(mission, fence=request.airspace.zones)
        written = judge(mission_legs(mission, terrain, route_legs=route.legs), request.limits)
        feasible, reason = plan_verdict(plan, route, written)
        zones = mission_zone_distances(mission, terrain, request.airspace)
        fault = airspace_fault(zones)
        if feasible and fault is not None:  # the exact verdict has the last word
            feasible, reason = False, f"as written: {fault}"
        timing = {"plan": time.perf_counter() - started}
        datum = datum_warning(terrain)  # type: ignore[arg-type]
        warnings = (*([datum] if datum else []), *terrain_notes(terrain),
                    *mission_warnings(mission))
        return PlanResult(request, name, plan.geodetic, written, feasible, reason, plan.cost,
                          mission, plan.history, MappingProxyType(timing), warnings,
                          terrain=terrain, zones=zones)

    def export(self, result: PlanResult, outputs: Mapping[str, Path | None] | None = None
               ) -> PlanResult:
        """Write the mission files (atomically); refuses an unsafe plan."""
        require_safe(result, "export")
        kinds = output_kinds(result.request, outputs)
        files = tuple(kinds.values())
        default = default_out_folder(result.request)
        for path in files:
            require_folder(path, create=path.parent == default)
        with all_or_nothing(files) as temps:
            for kind, temp in zip(kinds, temps, strict=True):
                if kind == "fence":
                    save_fence(result.mission.fence, temp)
                else:
                    save_mission(result.mission, temp, terrain=result.terrain,
                                 complex_items=result.complex_items)
        return dataclasses.replace(result, files=result.files + files)

    def upload(self, result: PlanResult, connection: Connection | str, *,
               timeout_s: float = 10.0, firmware: Firmware | None = None,
               takeover_item: int | None = None, sign: str | None = None) -> PlanResult:
        """Upload and verify the mission (``app.fly.upload_plan``); raises OperationError
        unless verified. ``connection`` is a ``Connection`` or a mavutil string with
        ``timeout_s``, ``firmware`` and ``sign`` (a key of ``key list``) for the rest."""
        return flying.upload_plan(result, _connection(connection, timeout_s, firmware, sign),
                                  takeover_item=takeover_item, **self._vehicle_options())

    def fly(self, result: PlanResult, connection: Connection | str, *, timeout_s: float = 10.0,
            flight_timeout_s: float | None = None, firmware: Firmware | None = None,
            force: bool = False,
            before_flight: Callable[[VehicleLink, PlanResult], None] | None = None,
            takeover_item: int | None = None, ready_s: float = 60.0,
            start_item: int | None = None, on_alarm: OnAlarm = "loiter",
            alarm_margin_m: float = 10.0, stall_s: float = 30.0, fence: bool = False,
            on_fence: Callable[[FenceArmed], None] | None = None,
            sign: str | None = None) -> PlanResult:
        """Upload, verify, start and follow the mission (``app.fly.fly_plan``, which says
        what is judged before anything is sent and what the flight watch does); ``fence``
        uploads the request's zones as the vehicle's fence and enables it before arming
        (``on_fence`` gets what it enforces); ``sign`` signs a link given as a string."""
        return flying.fly_plan(
            result, _connection(connection, timeout_s, firmware, sign),
            flight_timeout_s=flight_timeout_s, force=force, before_flight=before_flight,
            takeover_item=takeover_item, ready_s=ready_s, start_item=start_item,
            on_alarm=on_alarm, alarm_margin_m=alarm_margin_m, stall_s=stall_s, fence=fence,
            on_fence=on_fence, **self._vehicle_options())

    def _vehicle_options(self) -> flying.VehicleOptions:
        return {"progress": self.progress, "backup_path": self.backup_path,
                "backup_vehicle": self.backup_vehicle, "on_preflight": self.on_preflight}


def _connection(connection: Connection | str, timeout_s: float,
                firmware: Firmware | None, sign: str | None = None) -> Connection:
    """``connection`` as a Connection: one given goes through as it is (its ``sign`` with
    it, unless it has none and ``sign`` names a key); a mavutil string gets ``timeout_s``,
    ``firmware`` and ``sign`` (a key of ``key list`` that signs the link; None: unsigned)."""
    if isinstance(connection, Connection):
        if sign is not None and connection.sign is None:
            return dataclasses.replace(connection, sign=sign)
        return connection
    return Connection(connection, heartbeat_s=timeout_s, transfer_s=timeout_s,
                      firmware=firmware, sign=sign)


WINDOW_POSTS = 16_000_000
"""GeoTIFFs with more posts than this (SRTM1/Copernicus 1-degree tiles have 13 million) are
read only around the route (``route_window``); smaller ones whole, as before."""
WINDOW_MARGIN_M = {Airframe.COPTER: 300.0, Airframe.PLANE: 3000.0}
"""Read beyond the corridor: a copter's takeoff/landing verticals and the exact checks of
legs at the corridor's edge; a plane's climb-out, circles (swinging a loiter radius wide)
and landing approach (up to 1.8 km plus the circle it glides from)."""


def request_terrain(request: MissionRequest) -> tuple[Terrain, str]:
    """The request's DEM (file or folder), paper map, or the embedded default tile, and its
    name; a big GeoTIFF only in the window around the route (``route_window``)."""
    if request.paper is not None:
        env = PAPER_ENVIRONMENTS[request.paper]()
        return paper_dem(env), f"paper {request.paper} map"
    if request.dem is None:
        return default_dem(), DEFAULT_TILE_NAME
    for path in dem_paths(request.dem):  # one file or folder, or a mosaic's tiles
        if not path.exists():
            raise InputError("DEM file or folder not found", path=str(path),
                             field="terrain.dem")
    # the request's datum and NODATA rules; a big DEM only around the route
    return (load_dem(request.dem, request.dem_rules, window=route_window(request)),
            request.dem.name)


def route_window(request: MissionRequest) -> Bounds | None:
    """The lat/lon box of the DEM a plan of ``request`` reads, when its GeoTIFFs and VRTs
    (one file, a folder or a mosaic's tiles: ``io.windowed_posts``) hold more than
    ``WINDOW_POSTS`` posts: the start-goal box grown by half the widest corridor the
    planner uses (``planner.corridor_m``, else 0.3 x the length within 300-2000 m, as
    ``planning.route.resolve_settings``) plus ``WINDOW_MARGIN_M``. None (read it all) for
    other DEMs, a route not given in lat/lon, or zones without ``planner.corridor_m`` (their
    detour widens the corridor by as much as they need). Ground outside the window is
    off-DEM: a leg that reaches it is refused as unknown ground, never assumed clear."""
    s, g, dem = request.start, request.goal, request.dem
    if dem is None or not isinstance(s, Endpoint) or not isinstance(g, Endpoint):
        return None
    corridor = request.planner.corridor_m
    if (request.airspace.zones and corridor is None) or windowed_posts(dem) <= WINDOW_POSTS:
        return None
    if corridor is None:  # the default, rounded up (resolve_settings rounds to 10 m)
        length = flat_distance_m(s.lat, s.lon, g.lat, g.lon)
        corridor = float(np.clip(0.3 * length * 1.01 + 10.0, 300.0, 2000.0))
    grow = 0.5 * corridor + WINDOW_MARGIN_M.get(request.airframe, 3000.0)
    south, north = min(s.lat, g.lat), max(s.lat, g.lat)
    meridian, _ = local_radii_m(0.5 * (south + north))
    dlat = math.degrees(grow / meridian)
    _, parallel = local_radii_m(min(max(abs(south - dlat), abs(north + dlat)), 89.0))
    dlon = math.degrees(grow / parallel)
    return Bounds(south=south - dlat, west=min(s.lon, g.lon) - dlon, north=north + dlat,
                  east=max(s.lon, g.lon) + dlon)


def _copter(plan: RoutePlan, terrain: Terrain, request: MissionRequest
            ) -> tuple[RoutePlan, Verdict, Mission]:
    """The plan, its verdict and mission; a plan the optimizer left too steep somewhere (its
    climb limit is a penalty) is raised into the limit, or eased into its fixed start and
    goal, when that makes it safe (judged exactly again)."""
    route = judge(planned_legs(plan), request.limits)
    if route.fault is not None:
        raised = raise_nodes(plan, np.zeros(len(plan.geodetic)), terrain, fixed_ends=True)
        for repaired in (raised, ease_into_ends(raised, terrain)):
            again = judge(planned_legs(repaired), request.limits)
            if again.fault is None:
                plan, route = repaired, again
                break
    return plan, route, _mission(plan.geodetic, terrain, request.mission)


def route_request(request: MissionRequest, terrain: Terrain, name: str) -> RouteRequest:
    """The planner's request for ``request`` on its loaded ``terrain`` (DEM or paper map)
    called ``name`` (``request_terrain``)."""
    p = request.planner
    return RouteRequest(
        request.start, request.goal, terrain, request.limits, corridor_m=p.corridor_m,
        n_planes=p.planes, algorithm=p.algorithm, mfo_variant=p.mfo_variant,
        seeding=p.seeding, check=p.check,
        units=p.units, iterations=p.iterations, agents=p.agents,
        terrain_name=str(request.dem) if request.dem else name,
        paper=None if request.paper is None else PAPER_ENVIRONMENTS[request.paper](),
        source=_source(request), airspace=request.airspace if request.airspace.zones else None)


def plan_verdict(plan: RoutePlan, route: Verdict, written: Verdict) -> tuple[bool, str]:
    """(feasible, reason) of a plan: the verdict on the planned path (``route``, legs
    numbered by node), noting an optimizer stopped early, then the one on the mission as
    written (``written``, every flown leg by wire seq), which can only make it unsafe."""
    feasible, reason = route.feasible, route.reason
    if plan.stopped_early:
        reason += " (optimizer stopped early by the progress callback)"
    if feasible and not written.feasible:
        return False, f"as written: {written.reason}"
    return feasible, reason


def estimate(request: MissionRequest) -> WorkEstimate:
    """How long planning ``request`` should take (planes: the most a route gets by default)."""
    p = request.planner
    return plan_estimate(p.agents, p.iterations, p.planes or MAX_DEFAULT_PLANES)


def _source(request: MissionRequest) -> str | None:
    return None if request.source is None else str(request.source)


def _mission(path: FloatArray, terrain: Terrain, options: BuildOptions) -> Mission:
    ground = terrain.height_at(float(path[0, 0]), float(path[0, 1]))
    if not np.isfinite(ground):  # the planner checked the start; this would be a bug
        raise InputError("no ground height at the start (DEM void or outside)",
                         field="route.start")
    home = Home.from_deg(float(path[0, 0]), float(path[0, 1]), ceil_cm(ground))
    return build_mission(path, home, options, terrain=terrain)


def plan_requests(requests: Sequence[MissionRequest], executor: Executor | None = None, *,
                  progress: ProgressFn | None = None) -> list[PlanResult]:
    """``PlannerService().plan(request)`` for each request, through ``executor``.

    Parameters
    ----------
    requests : the requests, each seeded by its ``planner.seed`` (so a result does not
        depend on the worker that planned it).
    executor : where they are planned (``executors.open_executor``); None: here, one after
        the other (an ``InlineExecutor``).
    progress : ``ProgressEvent("routes", done, total)`` as plans finish.

    Returns
    -------
    The results in the order of ``requests``, equal to planning each here (paths, costs,
    legs, missions), with their terrain attached; results on one DEM share its ``Terrain``.

    Raises
    ------
    The first error a request raises (``InputError`` for a refused one), after cancelling
    the plans not started.
    """
    results = run_ordered(InlineExecutor() if executor is None else executor, plan_detached,
                          requests, progress=progress, stage="routes")
    return [dataclasses.replace(result, terrain=attached_terrain(request))
            for request, result in zip(requests, results, strict=True)]


def plan_detached(request: MissionRequest) -> PlanResult:
    """``PlannerService().plan(request)`` without its terrain (a DEM is megabytes): what a
    worker sends back."""
    return dataclasses.replace(PlannerService().plan(request), terrain=None)


def attached_terrain(request: MissionRequest) -> Terrain:
    """The request's terrain (``request_terrain``), loaded once per process for each DEM
    file or folder (as long as its modification time stays), paper map or the default."""
    dem = None if request.dem is None else request.dem.resolve()
    return _terrain(request.paper, dem, _modified_ns(dem), request.dem_rules)


@lru_cache(maxsize=4)
def _terrain(paper: str | None, dem: Path | DemFiles | None, modified: int | None,
             rules: DemRules) -> Terrain:
    return request_terrain(MissionRequest(name="terrain", dem=dem, paper=paper,
                                          dem_rules=rules))[0]


def _modified_ns(dem: Path | DemFiles | None) -> int | None:
    # None when gone since it was planned on: request_terrain says so
    return None if dem is None else modified_ns(dem)


def plan_single(service: PlannerService, request: MissionRequest,
                scheduler: str | None = None) -> PlanResult:
    """``service.plan(request)``, or with ``scheduler`` the same plan on that Dask cluster
    (seeded, so the same result); InputError when no scheduler answers there."""
    if scheduler is None:
        return service.plan(request)
    with open_executor(None, scheduler) as executor:
        return plan_requests([request], executor, progress=service.progress)[0]


def demo_request_path() -> Path:
    """``missions/demo.toml`` of this checkout (or of the working directory)."""
    for root in (Path(__file__).resolve().parents[2], Path.cwd()):
        candidate = root / "missions" / "demo.toml"
        if candidate.is_file():
            return candidate
    raise InputError("missions/demo.toml not found; run from the gcs-planner checkout",
                     path="missions/demo.toml")
