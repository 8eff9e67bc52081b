"""The planner service: request -> terrain -> plan -> mission -> checks -> files -> vehicle.

The CLI and library users call only this. Each step returns a new frozen ``PlanResult``;
nothing is written or uploaded for a plan that failed its checks. The final verdict is
computed on the mission as it will be written and sent (degE7 positions, altitudes rounded
up to the centimetre, every flown leg including the takeoff climb and an RTL's return),
with the exact clearance of each leg on the DEM.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from gcs_planner.errors import InputError, OperationError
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
from gcs_planner.mission.commands import NAV_RETURN_TO_LAUNCH, NAV_WAYPOINT
from gcs_planner.mission.track import TrackLeg, mission_clearance
from gcs_planner.planning.budget import WorkEstimate, check_budget, plan_estimate
from gcs_planner.planning.planner import plan_route
from gcs_planner.planning.report import SegmentReport, leg_reports, verdict
from gcs_planner.planning.route import MAX_DEFAULT_PLANES, RouteRequest
from gcs_planner.preflight import Action
from gcs_planner.progress import ProgressFn
from gcs_planner.request import MissionRequest
from gcs_planner.terrain.default_tile import DEFAULT_TILE_NAME, default_dem
from gcs_planner.terrain.dem import Terrain, datum_warning
from gcs_planner.terrain.io import load_dem
from gcs_planner.terrain.synthetic import PAPER_ENVIRONMENTS, paper_dem
from gcs_planner.vehicle_ops import Connection, gated, open_vehicle, upload

if TYPE_CHECKING:  # the link (pymavlink) is imported only when a vehicle is involved
    from gcs_planner.link import FlightLog, UploadReport, Vehicle, VehicleLink
    from gcs_planner.link.flight_state import OnAlarm
    from gcs_planner.link.gate import ExtraChecks
    from gcs_planner.preflight import Check, Preflight, VehicleState

__all__ = ["PlanResult", "PlannerService", "simulated_vehicle", "estimate", "route_request",
           "load_terrain", "output_files", "chosen_outputs", "default_out_folder"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class PlanResult:
    """Everything one request produced; later steps fill ``files``, ``upload``, ``flight``.

    ``path`` is (n, 3) lat deg, lon deg, alt AMSL m from start to goal, as the mission stores
    it; ``legs`` the mission's flown legs (numbered by wire seq) with their exact clearance on
    the DEM; ``feasible``/``reason`` the verdict on them; ``cost`` F1..F4 and F.
    """

    request: MissionRequest
    terrain_name: str
    path: FloatArray
    legs: tuple[SegmentReport, ...]
    feasible: bool
    reason: str
    cost: Mapping[str, float]
    mission: Mission
    history: FloatArray
    timing_s: Mapping[str, float]
    warnings: tuple[str, ...] = ()
    files: tuple[Path, ...] = ()
    upload: UploadReport | None = None
    backup: Path | None = None  # where the vehicle's previous mission was saved
    flight: FlightLog | None = None
    terrain: Terrain | None = field(default=None, repr=False, compare=False)

    def __getstate__(self) -> list[object]:
        """Pickled with ``cost`` and ``timing_s`` as dicts (a ``MappingProxyType`` does not
        pickle), so results come back from worker processes (``gcs_planner.batch``)."""
        return [dict(value) if isinstance(value, MappingProxyType) else value
                for value in (getattr(self, f.name) for f in dataclasses.fields(self))]

    def __setstate__(self, state: list[object]) -> None:
        for f, value in zip(dataclasses.fields(self), state, strict=True):
            if f.name in ("cost", "timing_s") and isinstance(value, dict):
                value = MappingProxyType(value)
            object.__setattr__(self, f.name, value)

    @property
    def min_clearance_m(self) -> float:
        """Lowest exact clearance over the en-route legs (not takeoff and landing; NaN if
        none has ground data)."""
        low = self.lowest_leg
        return float("nan") if low is None else low.min_clearance_m

    @property
    def lowest_leg(self) -> SegmentReport | None:
        """The en-route leg with the lowest known clearance, where the report says it lies."""
        known = [leg for leg in self.legs
                 if not leg.terminal and not np.isnan(leg.min_clearance_m)]
        return min(known, key=lambda leg: leg.min_clearance_m, default=None)

    @property
    def required_clearance_m(self) -> float:
        """Clearance plus the DEM's vertical error: what every en-route leg had to prove."""
        return self.request.required_clearance_m

    @property
    def length_m(self) -> float:
        """Length of every flown leg, metres (the takeoff climb included)."""
        return sum(leg.length_m for leg in self.legs)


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
        started = time.perf_counter()
        check_budget(estimate(request), fields=BUDGET_FIELDS, path=_source(request))
        terrain, name = load_terrain(request)
        plan = plan_route(route_request(request, terrain, name), rng=np.random.default_rng(
            request.planner.seed), progress=self.progress)
        path, feasible, reason = plan.geodetic, plan.feasible, plan.reason
        mission = _mission(path, terrain, request.mission)
        legs = mission_legs(mission, terrain, plan.segments)
        written_ok, written_reason = verdict(legs, request.limits)
        if feasible and not written_ok:
            feasible, reason = False, f"as written: {written_reason}"
        timing = {"plan": time.perf_counter() - started}
        datum = datum_warning(terrain)  # type: ignore[arg-type]
        warnings = (*([datum] if datum else []), *mission_warnings(mission))
        return PlanResult(request, name, path, legs, feasible, reason, plan.cost, mission,
                          plan.history, MappingProxyType(timing), warnings, terrain=terrain)

    def export(self, result: PlanResult, outputs: Mapping[str, Path | None] | None = None
               ) -> PlanResult:
        """Write the mission files (atomically); refuses an unsafe plan."""
        _require_safe(result, "export")
        files = tuple(output_files(result.request, outputs))
        default = default_out_folder(result.request)
        for path in files:
            require_folder(path, create=path.parent == default)
        with all_or_nothing(files) as temps:
            for temp in temps:
                save_mission(result.mission, temp, terrain=result.terrain)
        return dataclasses.replace(result, files=result.files + files)

    def upload(self, result: PlanResult, connection: Connection | str, *,
               timeout_s: float = 10.0, firmware: Firmware | None = None,
               takeover_item: int | None = None) -> PlanResult:
        """Upload and verify the mission; raises OperationError unless verified.

        ``connection`` is a ``Connection`` (baud, heartbeat and transfer timeouts, firmware
        override) or a mavutil string with ``timeout_s`` and ``firmware`` for the rest. A
        vehicle that is armed or flying is refused (InputError, nothing sent) unless
        ``takeover_item`` names the item it flies; so is one of another airframe.
        """
        notes: list[str] = []
        with self._uploaded(result, _connection(connection, timeout_s, firmware),
                            Action.UPLOAD, notes=notes,
                            takeover_item=takeover_item) as (_, _, result):
            pass
        return _warned(result, *notes)

    def fly(self, result: PlanResult, connection: Connection | str, *, timeout_s: float = 10.0,
            flight_timeout_s: float | None = None, firmware: Firmware | None = None,
            force: bool = False,
            before_flight: Callable[[VehicleLink, PlanResult], None] | None = None,
            takeover_item: int | None = None, ready_s: float = 60.0,
            start_item: int | None = None, on_alarm: OnAlarm = "loiter",
            alarm_margin_m: float = 10.0, stall_s: float = 30.0) -> PlanResult:
        """Upload, verify, start the mission as the vehicle's firmware needs and follow it
        until the last item is reached (and, for a LAND, the vehicle has disarmed).

        Before anything is sent the vehicle's state is judged (``preflight``: not armed or
        flying unless ``takeover_item`` names its item, the request's airframe, its home
        within ``home_tolerance_m`` of our DEM, a 3D fix, a healthy EKF, battery; GPS, EKF
        and home are waited for up to ``ready_s``), and so is the transit from where it is
        to the mission's first item (``mission.transit``), exactly like every other leg: an
        unsafe one is refused (InputError naming its lowest clearance and where) unless
        ``force``, which flies it after that warning. ``before_flight`` gets the open link
        and the result with the verified upload, and may hold the start (a fleet waits for
        every vehicle's upload, then for its departure time) or refuse it (raise).

        The flight is watched (``link.fly.fly_mission``): ground contact, a disarm in the
        air, no progress for ``stall_s`` or a height below the required clearance less
        ``alarm_margin_m`` end it with one line and ``on_alarm`` commanded; ``start_item``
        flies from that wire item on (``fly --from-item``).
        """
        from gcs_planner.link import for_vehicle
        from gcs_planner.link.fly import fly_mission

        notes: list[str] = []
        with self._uploaded(result, _connection(connection, timeout_s, firmware), Action.FLY,
                            notes=notes, takeover_item=takeover_item, ready_s=ready_s,
                            extra=lambda state: _transit(result, state, force,
                                                         start_item)) as (
                link, vehicle, result):
            if before_flight is not None:
                before_flight(link, result)
            limit = flight_timeout_s or _flight_time_s(result) * 2.0 + 60.0
            log = fly_mission(link, for_vehicle(result.mission, vehicle), timeout_s=limit,
                              progress=self.progress, terrain=result.terrain,
                              start_item=start_item, on_alarm=on_alarm,
                              required_clearance_m=None if result.request.paper else
                              result.required_clearance_m, alarm_margin_m=alarm_margin_m,
                              stall_s=stall_s)
        return _warned(dataclasses.replace(result, flight=log), *notes)

    @contextmanager
    def _uploaded(self, result: PlanResult, connection: Connection, action: Action, *,
                  notes: list[str] | None = None, takeover_item: int | None = None,
                  ready_s: float = 0.0, extra: ExtraChecks | None = None
                  ) -> Iterator[tuple[VehicleLink, Vehicle, PlanResult]]:
        """An open link to the vehicle that now holds the verified mission (safe plans only),
        through the one connection path (``vehicle_ops``); yields the link, the vehicle and
        the result with the upload, the backup and the vehicle's note. The pre-flight gate
        (``vehicle_ops.gated``, with ``extra`` checks) may refuse the vehicle before anything
        is sent; its result, warnings included, goes to ``on_preflight``.

        The plan's DEM is served to the vehicle's terrain requests while the link is open
        (the terrain the mission was checked on is then the vehicle's); what could not be
        served is appended to ``notes`` (from the server's thread, so read it after)."""
        from gcs_planner.link.gate import GateOptions
        from gcs_planner.preflight import airframe_class

        _require_safe(result, action.value)
        with open_vehicle(connection, terrain=result.terrain,
                          warn=None if notes is None else notes.append) as link:
            vehicle = link.require_vehicle()
            if vehicle.note:
                result = _warned(result, vehicle.note)
            gate = GateOptions(result.request.preflight,
                               airframe_class(result.request.mission.vehicle_type),
                               result.terrain if result.request.paper is None else None,
                               takeover_item, ready_s)
            # its warnings reach the operator through on_preflight, before anything is sent
            gated(link, action, gate, extra=extra, progress=self.progress,
                  on_preflight=self.on_preflight)
            done = upload(link, result.mission, connection.timeouts(), verify=True,
                          backup_path=self.backup_path, progress=self.progress,
                          backup_vehicle=self.backup_vehicle)
            yield link, vehicle, dataclasses.replace(result, upload=done.report,
                                                     backup=done.backup)


def _connection(connection: Connection | str, timeout_s: float,
                firmware: Firmware | None) -> Connection:
    if isinstance(connection, Connection):
        return connection
    return Connection(connection, heartbeat_s=timeout_s, transfer_s=timeout_s,
                      firmware=firmware)


def _warned(result: PlanResult, *warnings: str) -> PlanResult:
    if not warnings:
        return result
    return dataclasses.replace(result, warnings=(*result.warnings, *warnings))


def _transit(result: PlanResult, state: VehicleState, force: bool,
             start_item: int | None) -> tuple[Check, ...]:
    """The transit check: the way from where the vehicle is to the first item it flies,
    judged exactly (``mission.transit``); with ``force`` an unsafe one is a warning."""
    from gcs_planner.mission.profiles import to_vehicle_items
    from gcs_planner.mission.transit import judge_transit
    from gcs_planner.preflight import Check, Verdict

    need = f"the way to the route keeps {result.required_clearance_m:g} m (--force: fly it)"
    if result.terrain is None or result.request.paper is not None:
        return ()
    if state.lat_deg is None or state.lon_deg is None or state.alt_amsl_m is None:
        return (Check("transit", Verdict.FAIL, "no position: cannot judge the way from the "
                      "vehicle to the route", need),)
    home = (Home.from_deg(*state.home) if state.home is not None
            else Home.from_deg(state.lat_deg, state.lon_deg, state.alt_amsl_m))
    transit = judge_transit(to_vehicle_items(result.mission),
                            (state.lat_deg, state.lon_deg, state.alt_amsl_m), home,
                            result.terrain, in_air=state.flying,
                            required_m=result.required_clearance_m, start_item=start_item)
    if transit.safe:
        return (Check("transit", Verdict.OK, transit.text(), need),)
    if force:
        return (Check("transit", Verdict.WARN, f"--force: flying an unsafe {transit.text()}",
                      need),)
    return (Check("transit", Verdict.FAIL, transit.text(), need),)


def load_terrain(request: MissionRequest) -> tuple[Terrain, str]:
    """The request's DEM (file or folder), paper map, or the embedded default tile."""
    if request.paper is not None:
        env = PAPER_ENVIRONMENTS[request.paper]()
        return paper_dem(env), f"paper {request.paper} map"
    if request.dem is None:
        return default_dem(), DEFAULT_TILE_NAME
    if not request.dem.exists():
        raise InputError("DEM file or folder not found", path=str(request.dem),
                         field="terrain.dem")
    return load_dem(request.dem), request.dem.name



def output_files(request: MissionRequest, overrides: Mapping[str, Path | None] | None = None
                 ) -> list[Path]:
    """Files to write: the CLI's, else the request's ``[output]``, else all three in out/."""
    return list(chosen_outputs(request, overrides)[1].values())


def chosen_outputs(request: MissionRequest, overrides: Mapping[str, Path | None] | None = None
                   ) -> tuple[Literal["given", "request", "default"], dict[str, Path]]:
    """Where the outputs come from and each kind's file (``waypoints``, ``plan``,
    ``geojson``): ``overrides`` (the CLI's), else the request's ``[output]``, else all three
    in ``out/`` beside the request."""
    chosen = {k: Path(v) for k, v in (overrides or {}).items() if v is not None}
    if chosen:
        return "given", chosen
    chosen = {k: Path(v) for k, v in dataclasses.asdict(request.outputs).items()
              if v is not None}
    if chosen:
        return "request", chosen
    base = default_out_folder(request)
    return "default", {kind: base / f"{request.name}.{kind}"
                       for kind in ("waypoints", "plan", "geojson")}


def default_out_folder(request: MissionRequest) -> Path:
    """``out/`` beside the request file: the one output folder created when missing."""
    return (request.source.parent if request.source else Path(".")) / "out"


def route_request(request: MissionRequest, terrain: Terrain, name: str) -> RouteRequest:
    """The planner's request for ``request`` on its loaded ``terrain`` (DEM or paper map)
    called ``name`` (``load_terrain``)."""
    p = request.planner
    return RouteRequest(
        request.start, request.goal, terrain, request.limits, corridor_m=p.corridor_m,
        n_planes=p.planes, algorithm=p.algorithm, seeding=p.seeding, check=p.check,
        units=p.units, iterations=p.iterations, agents=p.agents,
        terrain_name=str(request.dem) if request.dem else name,
        paper=None if request.paper is None else PAPER_ENVIRONMENTS[request.paper](),
        source=_source(request))


def mission_legs(mission: Mission, terrain: Terrain,
                 route_legs: tuple[SegmentReport, ...]) -> tuple[SegmentReport, ...]:
    """Every leg the mission flies with its exact clearance, numbered by wire seq.

    Legs between two planned waypoints are ``route`` legs and take their turn and climb
    from the planner's report (``route_legs``, in order; those limits are judged on the
    planner's geometry); the takeoff climb, the landing, an RTL's return and a DO_JUMP's leg
    back are judged for clearance and ceilings too.
    """
    legs, clearance = mission_clearance(mission, terrain)
    if clearance is None:
        return ()
    seqs = np.array([(leg.start.wire_seq, leg.end.wire_seq) for leg in legs])
    alts = np.array([(leg.start.alt_amsl_m, leg.end.alt_amsl_m) for leg in legs])
    route = np.array([not leg.jump and leg.start.command == NAV_WAYPOINT
                      and leg.end.command == NAV_WAYPOINT for leg in legs])
    if int(route.sum()) != len(route_legs):
        raise RuntimeError(f"the mission has {int(route.sum())} waypoint legs for "
                           f"{len(route_legs)} planned legs")  # a builder bug, not input
    turns, climbs = np.zeros(clearance.n_legs), np.zeros(clearance.n_legs)
    turns[route] = [leg.turn_deg for leg in route_legs]
    climbs[route] = [leg.climb_deg for leg in route_legs]
    reports = leg_reports(clearance, seqs, alts, route, turns, climbs)
    return tuple(dataclasses.replace(report, kind=_leg_kind(leg, report.kind))
                 for leg, report in zip(legs, reports, strict=True))


def _leg_kind(leg: TrackLeg, kind: str) -> str:
    if leg.jump:
        return "jump"
    return "return" if leg.end.command == NAV_RETURN_TO_LAUNCH else kind


BUDGET_FIELDS = "planner.agents x planner.iterations x planner.planes"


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


def _require_safe(result: PlanResult, action: str) -> None:
    if not result.feasible:
        raise OperationError(f"the plan is unsafe ({result.reason}); nothing was "
                             f"{'written' if action == 'export' else 'sent'}", stage=action)


def _flight_time_s(result: PlanResult) -> float:
    """The modelled flight time (``fleet.timing``): climbs at the vertical rates take longer
    than the length over the cruise speed says."""
    from gcs_planner.fleet.timing import flight_profile, home_frame

    flat = result.length_m / result.request.mission.cruise_speed_m_s
    if result.terrain is None or result.mission.home is None:
        return flat
    profile = flight_profile(result.request.name, result.mission, result.terrain,
                             home_frame(result.mission))
    return max(flat, profile.duration_s)


@contextmanager
def simulated_vehicle(result: PlanResult, *, speedup: float = 50.0,
                      profile: str | None = None) -> Iterator[str]:
    """A simulated vehicle at the plan's start on a free loopback port; yields the GCS side."""
    from gcs_planner.link import free_udp_port
    from gcs_planner.link.sim import SimConfig, SimServer, SimVehicle, vehicle_profile

    port = free_udp_port()
    name = profile or result.request.mission.firmware
    config = SimConfig(profile=vehicle_profile(name), home=result.mission.home or Home(0, 0, 0),
                       speedup=speedup, terrain=result.terrain)
    with SimServer(SimVehicle(config), f"udpin:127.0.0.1:{port}"):
        yield f"udpout:127.0.0.1:{port}"
