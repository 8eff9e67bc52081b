"""The library's one planning entry: plan a route over a DEM or one of the paper's maps.

``plan_route`` builds the path problem (``route.py``), seeds the population around
terrain-following paths (``seeding.py``), runs CGSA (or GSA/MFO), polishes the best path
(``refine.py``), and lifts legs the exact check finds too low. It returns its geometry: the
path as a mission will store it (degE7 lat/lon, altitudes rounded up to the centimetre),
each leg's turn and climb and its exact clearance on the DEM (``report.py``). The verdict on
it is one layer up (``mission.legs.judge(planned_legs(plan), limits)``), so that a planned
path and a written mission are judged by the same rules.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from gcs_planner.geo import RouteFrame, quantize_geodetic
from gcs_planner.planning.algorithms import algorithm
from gcs_planner.planning.engine import Sampler, minimize, uniform_sampler
from gcs_planner.planning.limits import Limits
from gcs_planner.planning.options import Seeding
from gcs_planner.planning.problem import PathProblem
from gcs_planner.planning.refine import compass_search
from gcs_planner.planning.report import segment_geometry
from gcs_planner.planning.result import Budget, StopReason
from gcs_planner.planning.route import (
    RouteRequest,
    RouteSettings,
    geodetic_waypoints,
    route_problem,
)
from gcs_planner.planning.seeding import seed_paths, seeded_sampler
from gcs_planner.progress import ProgressEvent, ProgressFn, report
from gcs_planner.terrain.clearance import PathClearance
from gcs_planner.terrain.dem import Terrain

__all__ = ["RoutePlan", "plan_route", "route_sampler", "raise_nodes", "ease_into_ends"]

FloatArray = NDArray[np.float64]
_UNIFORM_SHARE = 0.2
_LIFT_ROUNDS = 4
_LIFT_STEP_M = 0.5
_MIN_SHARE = 0.05
_CLIMB_SHARE = 0.98  # raised legs stay just inside the climb limit, against round-off


def _frozen(a: FloatArray) -> FloatArray:
    out = np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True, eq=False)
class RoutePlan:
    """A planned route: its geometry, not a verdict. Arrays are read-only copies.

    Attributes
    ----------
    frame : the route frame (None on a paper map, whose own metres are the frame).
    settings : the route's settings.  limits : the limits it was planned for.
    route_xyz : (n, 3) waypoints in the route frame, metres (z AMSL).
    geodetic : (n, 3) waypoints as (lat deg, lon deg, alt AMSL m), quantized as a mission
        stores them (``geo.quantize_geodetic``); the clearance is of exactly these.
    cost : F1..F4 and F on the optimizer's problem.
    turn_deg, climb_deg : (n - 1,) each leg's larger turn at its ends and its climb, degrees,
        on the optimizer's geometry.  clearance : the exact clearance of each geodetic leg.
    history : (T,) optimizer best-so-far cost per iteration.
    n_evals : cost evaluations (optimizer and polish).  stop_reason : why the optimizer stopped.
    timing_s : seconds per stage (``problem``, ``seed``, ``optimize``, ``refine``, ``report``,
        ``total``).
    """

    frame: RouteFrame | None
    settings: RouteSettings
    limits: Limits
    route_xyz: FloatArray
    geodetic: FloatArray
    x: FloatArray
    cost: Mapping[str, float]
    turn_deg: FloatArray
    climb_deg: FloatArray
    clearance: PathClearance
    history: FloatArray
    n_evals: int
    stop_reason: StopReason
    timing_s: Mapping[str, float]

    def __post_init__(self) -> None:
        for name in ("route_xyz", "geodetic", "x", "turn_deg", "climb_deg", "history"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        object.__setattr__(self, "cost", MappingProxyType(dict(self.cost)))
        object.__setattr__(self, "timing_s", MappingProxyType(dict(self.timing_s)))

    @property
    def elapsed_s(self) -> float:
        return self.timing_s["total"]

    @property
    def min_clearance_m(self) -> float:
        """Lowest exact clearance over the en-route legs, metres (NaN: none known)."""
        return self.clearance.min_clearance

    @property
    def required_clearance_m(self) -> float:
        """What every leg had to prove: the clearance plus the DEM's vertical error."""
        return self.limits.required_m

    @property
    def stopped_early(self) -> bool:
        """The progress callback stopped the optimizer before its budget ran out."""
        return self.stop_reason == "callback"

    # Transitional, for bench/terrain_routes.py and tests/unit/terrain/test_sharp_ridge.py:
    # the verdict belongs to mission.legs (``judge(planned_legs(plan), plan.limits)``); once
    # they judge there, these two properties and their upward import go.


def route_sampler(problem: PathProblem, seeding: Seeding) -> tuple[Sampler, FloatArray]:
    """The initial-population sampler and the seed paths (m, D) (none for uniform)."""
    if seeding is Seeding.UNIFORM:
        return uniform_sampler, np.empty((0, problem.dimension))
    seeds = seed_paths(problem)
    spread = 0.05 * (problem.upper - problem.lower)
    return seeded_sampler(seeds, spread, uniform_fraction=_UNIFORM_SHARE), seeds


def _polish(problem: PathProblem, x: FloatArray, cost: float) -> tuple[FloatArray, int]:
    """Compass-search polish of the optimizer's best; probes start at 2 % of the box."""
    step = 0.02 * (problem.upper - problem.lower)
    found = compass_search(problem, x, step, min_step=0.05)
    return (found.x if found.cost <= cost else x), found.n_evals


def plan_route(request: RouteRequest, *, rng: np.random.Generator,
               progress: ProgressFn | None = None) -> RoutePlan:
    """Plan ``request``; reproducible from ``rng``.

    Parameters
    ----------
    request : endpoints, terrain, limits and options.
    rng : the run's random generator.
    progress : optional callback; ``"optimize"`` events as the optimizer runs, then
        ``"refine"`` and ``"report"``. Returning True stops the optimizer early
        (``RoutePlan.stopped_early``).

    Returns
    -------
    RoutePlan
        The best path found, whether or not it keeps the limits: judge it with
        ``mission.legs.judge(planned_legs(plan), request.limits)``.

    Raises
    ------
    InputError
        For bad input (endpoints off the DEM or below ground/clearance, a route leaving the
        DEM or crossing voids, a clearance impossible under the ceiling).
    """
    clock = [time.perf_counter()]
    timing: dict[str, float] = {}

    def lap(name: str) -> None:
        now = time.perf_counter()
        timing[name] = now - clock[-1]
        clock.append(now)

    problem, corridor, settings = route_problem(request)
    lap("problem")
    sampler, _ = route_sampler(problem, request.seeding)
    lap("seed")
    run = minimize(problem, algorithm(request.algorithm, request.mfo_variant),
                   Budget(request.iterations, request.agents), rng=rng, progress=progress,
                   sampler=sampler)
    lap("optimize")
    x, polish_evals = _polish(problem, run.x, run.cost)
    report(progress, ProgressEvent("refine", 1, 1, float(problem.cost(x[None])[0])))
    lap("refine")
    frame = None if corridor is None else corridor.frame
    x, route_xyz, geodetic, (turns, climbs, clear) = _lift(problem, x, frame, request)
    report(progress, ProgressEvent("report", 1, 1))
    lap("report")
    timing["total"] = clock[-1] - clock[0]
    return RoutePlan(frame, settings, request.limits, route_xyz, geodetic, x,
                     problem.evaluate(x).as_dict(), turns, climbs, clear, run.history,
                     run.n_evals + polish_evals, run.stop_reason, timing)


def _lift(problem: PathProblem, x: FloatArray, frame: RouteFrame | None, request: RouteRequest,
          ) -> tuple[FloatArray, FloatArray, FloatArray,
                     tuple[FloatArray, FloatArray, PathClearance]]:
    """Raise nodes of legs the exact check finds too low, until every leg clears.

    The optimizer sees the ground at samples along each segment; a crest between two
    samples can still cut the clearance. Where the exact clearance of the quantized path (as
    it will be written) dips below the requirement, the leg's nodes go up by the deficit plus
    a safety step; a leg hanging from the fixed start or goal lifts its free node by
    deficit / fraction. A few rounds; what remains shows in the returned clearance.
    """
    x = x.copy()
    for _ in range(_LIFT_ROUNDS + 1):
        route_xyz = problem.waypoints(x)
        geodetic = quantize_geodetic(geodetic_waypoints(problem, x, frame))
        geometry = segment_geometry(route_xyz, geodetic, request.terrain)
        clear = geometry[2]
        deficit = request.limits.required_m + _LIFT_STEP_M - clear.min_clearance_m
        low = np.nan_to_num(deficit, nan=0.0) > _LIFT_STEP_M
        if not low.any():
            break
        f = np.nan_to_num(clear.min_fraction, nan=0.5)
        legs = np.flatnonzero(low)
        d, f = deficit[legs], f[legs]
        from_start, to_goal = legs == 0, legs + 1 == problem.n_planes - 1
        up = np.zeros(problem.n_planes)
        np.maximum.at(up, legs, np.where(to_goal, d / np.maximum(1.0 - f, _MIN_SHARE), d))
        np.maximum.at(up, legs + 1, np.where(from_start, d / np.maximum(f, _MIN_SHARE), d))
        x[1::2] = np.minimum(x[1::2] + up[1:-1], problem.upper[1::2])
    return x, route_xyz, geodetic, geometry



def raise_nodes(plan: RoutePlan, up_m: FloatArray, terrain: Terrain, *,
                fixed_ends: bool = False) -> RoutePlan:
    """``plan`` with node i raised by ``up_m[i]`` metres (n,), and its neighbours as far as
    keeps every leg within the climb limit (raised, never lowered: a plane climbs first, in
    circles over its start; with ``fixed_ends`` the start and goal keep their heights, the
    request's), its geometry and exact
    clearance recomputed: for a caller whose flown path proves lower than the planned one
    (a plane's swath), so that what it judges stays one RoutePlan (``x`` and ``cost`` stay
    the optimizer's)."""
    route_xyz = np.array(plan.route_xyz)
    z = route_xyz[:, 2] + np.asarray(up_m, dtype=np.float64)
    rise = _rises(plan)
    ends = (z[0], z[-1])
    for _ in range(len(z)):  # a raise spreads one node per pass at most
        before = z.copy()
        z[:-1] = np.maximum(z[:-1], z[1:] - rise)  # a climb into node i+1
        z[1:] = np.maximum(z[1:], z[:-1] - rise)  # a descent from node i
        if fixed_ends:
            z[0], z[-1] = ends
        if np.array_equal(z, before):
            break
    return _with_heights(plan, z, terrain)


def ease_into_ends(plan: RoutePlan, terrain: Terrain) -> RoutePlan:
    """``plan`` with the nodes next to its fixed start and goal lowered as far as keeps the
    legs from and to them within the climb limit (a descent into the goal, a climb out of
    the start too steep; the nodes further in follow). Lowering may cost clearance: the
    caller judges the result exactly."""
    route_xyz = np.array(plan.route_xyz)
    z = route_xyz[:, 2].copy()
    rise = _rises(plan)
    for i in range(1, len(z) - 1):  # out of the start, forwards
        z[i] = min(z[i], z[i - 1] + rise[i - 1])
    for i in range(len(z) - 2, 0, -1):  # into the goal, backwards
        z[i] = min(z[i], z[i + 1] + rise[i])
    return _with_heights(plan, z, terrain)


def _rises(plan: RoutePlan) -> FloatArray:
    """The most each leg may climb or sink, metres (just inside the limit)."""
    return np.hypot(*np.diff(plan.route_xyz[:, :2], axis=0).T) * math.tan(
        math.radians(plan.limits.max_climb_deg) * _CLIMB_SHARE)


def _with_heights(plan: RoutePlan, z: FloatArray, terrain: Terrain) -> RoutePlan:
    route_xyz = np.array(plan.route_xyz)
    up = z - route_xyz[:, 2]
    route_xyz[:, 2] = z
    geodetic = np.array(plan.geodetic)
    geodetic[:, 2] += up
    geodetic = quantize_geodetic(geodetic)
    turns, climbs, clear = segment_geometry(route_xyz, geodetic, terrain)
    return dataclasses.replace(plan, route_xyz=route_xyz, geodetic=geodetic, turn_deg=turns,
                               climb_deg=climbs, clearance=clear)
