"""The fleet pipeline: plan every vehicle (through any executor), schedule departures apart,
write every mission and the separation report, upload to all and fly them together.

A fleet is flown only when every vehicle's mission is verified: each vehicle gets its own
link and thread, uploads and verifies, waits until it has the position estimate arming
needs, then waits at a gate; when all have arrived the gate opens (the schedule's time 0)
and each departs after its hold, else none starts. One vehicle's failure is kept with
its name beside the others' state (``FleetPlan.errors``), never raised over it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable, Mapping
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from gcs_planner.app.fleet_gate import Gate, VehicleProgress, run_each
from gcs_planner.app.outputs import default_out_folder, output_files
from gcs_planner.app.plan import PlannerService, plan_requests
from gcs_planner.app.result import PlanResult
from gcs_planner.app.vehicle import Connection
from gcs_planner.errors import InputError, OperationError
from gcs_planner.fileio import all_or_nothing, require_folder
from gcs_planner.fleet.request import FleetRequest
from gcs_planner.fleet.schedule import Schedule, schedule_fleet
from gcs_planner.fleet.timing import LocalFrame, fleet_frame, flight_profile
from gcs_planner.mission import save_mission
from gcs_planner.progress import ProgressEvent, ProgressFn, report

if TYPE_CHECKING:
    from gcs_planner.link import VehicleLink

__all__ = ["FleetPlan", "ObservedPair", "FleetService", "report_path", "deconflict",
           "observed_pairs"]


@dataclass(frozen=True, slots=True)
class ObservedPair:
    """What a flown pair kept: the least horizontal distance between positions heard at the
    same time (``at_s`` after the gate opened) with the height difference then, and whether
    any moment broke both minima (``conflict``)."""

    a: str
    b: str
    horizontal_m: float
    vertical_m: float
    at_s: float
    conflict: bool


@dataclass(frozen=True, slots=True)
class FleetPlan:
    """Everything a fleet request produced, vehicles in request order.

    ``feasible``/``reason``: every vehicle's plan is safe and the schedule separates them.
    ``errors``: per vehicle, what failed while uploading or flying (the others carry on).
    """

    request: FleetRequest
    results: tuple[PlanResult, ...]
    schedule: Schedule | None
    feasible: bool
    reason: str
    timing_s: Mapping[str, float]
    files: tuple[Path, ...] = ()
    errors: Mapping[str, str] = field(default_factory=dict)
    observed: tuple[ObservedPair, ...] = ()

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.request.vehicles)

    def result(self, name: str) -> PlanResult:
        return self.results[self.names.index(name)]

    def delay_s(self, name: str) -> float:
        return 0.0 if self.schedule is None else self.schedule.delay_of(name)


def report_path(plan: FleetPlan) -> Path:
    """``out/<fleet>-separation.json`` beside the request."""
    base = (plan.request.source.parent if plan.request.source else Path(".")) / "out"
    return base / f"{plan.request.name}-separation.json"


class FleetService:
    """Plan, export, upload and fly fleets. ``executor`` plans the vehicles (None: here, one
    after the other); ``progress`` gets the planning events, ``vehicle_progress(name)`` a
    vehicle's own upload and flight events."""

    def __init__(self, *, executor: Executor | None = None, progress: ProgressFn | None = None,
                 vehicle_progress: VehicleProgress | None = None) -> None:
        self.executor = executor
        self.progress = progress
        self.vehicle_progress = vehicle_progress or (lambda name: None)

    def plan(self, fleet: FleetRequest) -> FleetPlan:
        """Plan every vehicle, then schedule departures apart (``schedule.schedule_fleet``)."""
        started = time.perf_counter()
        results = tuple(plan_requests([v.request for v in fleet.vehicles], self.executor,
                                      progress=self.progress))
        planned = time.perf_counter()
        unsafe = [(v.name, r.reason) for v, r in zip(fleet.vehicles, results, strict=True)
                  if not r.feasible]
        schedule = None
        if unsafe:
            reason = "; ".join(f"{name}: its plan is unsafe ({why})" for name, why in unsafe)
        else:
            report(self.progress, ProgressEvent("deconflict", 0, 1))
            schedule = deconflict(fleet, results)
            report(self.progress, ProgressEvent("deconflict", 1, 1))
            reason = schedule.reason
        timing = {"plan": planned - started, "deconflict": time.perf_counter() - planned}
        return FleetPlan(fleet, results, schedule, not unsafe and schedule is not None
                         and schedule.feasible, reason, MappingProxyType(timing))

    def export(self, plan: FleetPlan) -> FleetPlan:
        """Write every vehicle's mission files and the separation report, all or nothing;
        refuses a fleet that is not separated (the report is still written, saying why)."""
        separation = report_path(plan)
        if not plan.feasible:
            _write_report(plan, separation)
            raise OperationError(f"the fleet is not separated ({plan.reason}); no mission "
                                 f"was written (the report is in {separation})",
                                 stage="export")
        missions = [(r, p) for r in plan.results for p in output_files(r.request)]
        targets = [p for _, p in missions] + [separation]
        default = default_out_folder(plan.results[0].request)
        for path in targets:
            require_folder(path, create=path.parent == default)
        with all_or_nothing(targets) as temps:
            for (result, _), temp in zip(missions, temps, strict=False):
                save_mission(result.mission, temp, terrain=result.terrain)
            _dump(plan, temps[-1])
        return dataclasses.replace(plan, files=tuple(targets))

    def upload(self, plan: FleetPlan, connections: Mapping[str, Connection]) -> FleetPlan:
        """Upload and verify every vehicle's mission at once, one link each."""
        return self._each(plan, connections, lambda service, name, connection, gate:
                          service.upload(plan.result(name), connection))

    def fly(self, plan: FleetPlan, connections: Mapping[str, Connection], *,
            time_scale: float = 1.0, force: bool = False) -> FleetPlan:
        """Upload and verify all, then (only if every one verified) fly each after its hold.

        ``time_scale``: the vehicles' time runs this much faster than ours (a simulator's
        speedup), so holds are that much shorter on our clock.
        """
        from gcs_planner.link.flight import wait_ready_to_fly

        if not (math.isfinite(time_scale) and time_scale > 0):
            raise InputError(f"must be > 0, got {time_scale}", field="time_scale")

        def fly_one(service: PlannerService, name: str, connection: Connection,
                    gate: Gate) -> PlanResult:
            hold_s = plan.delay_s(name) / time_scale

            def depart(link: VehicleLink, uploaded: PlanResult) -> None:
                gate.verified[name] = uploaded  # shown as verified even if it never departs
                wait_ready_to_fly(link, progress=service.progress)
                gate.depart(name, hold_s)

            return service.fly(plan.result(name), connection, force=force,
                               before_flight=depart)

        flown = self._each(plan, connections, fly_one)
        return dataclasses.replace(flown, observed=observed_pairs(flown))

    def _each(self, plan: FleetPlan, connections: Mapping[str, Connection],
              work: Callable[[PlannerService, str, Connection, Gate], PlanResult]
              ) -> FleetPlan:
        """``work`` for every vehicle (``fleet_gate.run_each``); results and errors by
        vehicle."""
        if not plan.feasible:
            raise OperationError(f"the fleet is not separated ({plan.reason}); nothing was "
                                 "sent", stage="fleet")
        missing = [n for n in plan.names if n not in connections]
        if missing:
            raise InputError(f"no connection for {', '.join(missing)} (give the vehicle's "
                             "'connection' or --connect NAME=CONN)", field="connection")
        done, errors = run_each(plan.names, connections, work, self.vehicle_progress)
        results = tuple(done.get(n, plan.result(n)) for n in plan.names)
        return dataclasses.replace(plan, results=results, errors=MappingProxyType(errors))

def deconflict(fleet: FleetRequest, results: tuple[PlanResult, ...]) -> Schedule:
    """The departure schedule of planned, safe vehicles (``schedule.schedule_fleet``)."""
    missions = [r.mission for r in results]
    frame = fleet_frame(missions)
    profiles = [flight_profile(v.name, r.mission, _terrain(r), frame)
                for v, r in zip(fleet.vehicles, results, strict=True)]
    return schedule_fleet(profiles, fleet.separation, frame)


def _terrain(result: PlanResult) -> Any:
    if result.terrain is None:
        raise OperationError("the plan has no terrain to time its landing on", stage="fleet")
    return result.terrain


def observed_pairs(plan: FleetPlan) -> tuple[ObservedPair, ...]:
    """Per pair, the separation kept in the air: positions heard at the same instant (one
    vehicle's interpolated at the other's receive times, where both were flying)."""
    flights = {n: r.flight for n, r in zip(plan.names, plan.results, strict=True)
               if r.flight is not None and len(r.flight.positions) >= 2}
    if len(flights) < 2:
        return ()
    frame = fleet_frame([r.mission for r in plan.results])
    tracks = {n: _track(f.positions, frame) for n, f in flights.items()}
    start = min(t[0][0] for t in tracks.values())
    sep = plan.request.separation
    out = []
    names = list(tracks)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            pair = _observed(a, b, tracks[a], tracks[b], sep.horizontal_m, sep.vertical_m,
                             start)
            if pair is not None:
                out.append(pair)
    return tuple(out)


def _track(positions: Any, frame: LocalFrame) -> tuple[np.ndarray, np.ndarray]:
    t = np.array([p.received_s for p in positions])
    keep = np.isfinite(t) & np.concatenate(([True], np.diff(t) > 0))
    lla = np.array([(p.lat_deg, p.lon_deg, p.alt_amsl_m) for p in positions])[keep]
    return t[keep], frame.to_enu(lla)


def _observed(a: str, b: str, ta: tuple[np.ndarray, np.ndarray],
              tb: tuple[np.ndarray, np.ndarray], horizontal_m: float, vertical_m: float,
              start: float) -> ObservedPair | None:
    (times_a, pa), (times_b, pb) = ta, tb
    inside = (times_a >= times_b[0]) & (times_a <= times_b[-1])
    if not inside.any() or times_b.size < 2:
        return None
    t = times_a[inside]
    other = np.column_stack([np.interp(t, times_b, pb[:, k]) for k in range(3)])
    rel = other - pa[inside]
    h = np.hypot(rel[:, 0], rel[:, 1])
    v = np.abs(rel[:, 2])
    k = int(np.argmin(h))
    conflict = bool(np.any((h < horizontal_m) & (v < vertical_m)))
    return ObservedPair(a, b, float(h[k]), float(v[k]), float(t[k] - start), conflict)


def _dump(plan: FleetPlan, path: Path) -> None:
    from gcs_planner.app.serialize import schedule_json

    path.write_text(json.dumps(schedule_json(plan), indent=2) + "\n", encoding="utf-8")


def _write_report(plan: FleetPlan, path: Path) -> None:
    require_folder(path, create=path.parent == default_out_folder(plan.results[0].request))
    with all_or_nothing([path]) as (temp,):
        _dump(plan, temp)
