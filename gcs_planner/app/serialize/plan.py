"""The ``--json`` schemas of plans (``plan``, ``fly``, ``demo``), of fleets and their
separation report, and of the paper's experiment (``bench table1``)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING

from gcs_planner.app.serialize.text import JsonObject, finite
from gcs_planner.planning.limits import LIMIT_UNITS, RequestKey

if TYPE_CHECKING:
    from gcs_planner.airspace.distance import ZoneDistance
    from gcs_planner.app.fleet import FleetPlan
    from gcs_planner.app.result import PlanResult
    from gcs_planner.fleet.schedule import PairReport
    from gcs_planner.planning.experiment import AlgorithmStats, Table1Settings
    from gcs_planner.planning.limits import LimitSource
    from gcs_planner.preflight import Preflight
    from gcs_planner.request import MissionRequest
    from gcs_planner.survey.plan import SurveyPlan

__all__ = ["plan_json", "survey_json", "survey_figures", "zones_json", "plane_json",
           "limits_json", "pair_json", "schedule_json", "fleet_json", "table1_json"]


def plan_json(result: PlanResult, preflight: Preflight | None = None) -> JsonObject:
    """A plan for scripts: ``request``, ``terrain``, ``feasible``, ``reason``, ``length_m``,
    ``min_clearance_m``, ``required_clearance_m``, ``clearance_m``, ``vertical_error_m``,
    ``cost`` (F1..F4, F), ``planning_s``, ``mission_items``, ``path`` ([lat, lon, alt AMSL]
    per node), ``legs`` (``LegReport.to_json``: the legs as written, judged), ``files``,
    ``warnings``; ``upload`` (``count``, ``home_row``, ``verified``, ``firmware``,
    ``retries``, ``backup_s``, ``upload_s``, ``verify_s``, ``backup``) and ``flight``
    (``reached``, ``positions``, ``landed``, ``min_agl_m``) or null; with ``preflight``, the
    checks judged before the flight. ``airframe`` (``"copter"``, ``"plane"``: the request's
    ``mission.vehicle``), ``takeoff_heading_deg`` (a plane's climb-out, degrees from
    north; null for a copter), ``plane`` (``plane_json``; null for a copter), ``zones``
    (``zones_json``) and ``limits`` (``limits_json``: each limit planned and judged with,
    its value, unit and source)."""
    out: JsonObject = {
        "request": result.request.name, "terrain": result.terrain_name,
        "feasible": result.feasible, "reason": result.reason,
        "length_m": result.length_m, "min_clearance_m": result.min_clearance_m,
        "required_clearance_m": result.required_clearance_m,
        "clearance_m": result.request.clearance_m,
        "vertical_error_m": result.request.vertical_error_m, "cost": dict(result.cost),
        "planning_s": result.timing_s["plan"], "mission_items": len(result.mission.items),
        "path": result.path.tolist(), "legs": result.judged.legs_json(),
        "files": [str(p) for p in result.files], "warnings": list(result.warnings),
        "upload": None, "flight": None,
        "airframe": result.request.airframe.value, "limits": limits_json(result.request),
        "takeoff_heading_deg": result.mission.takeoff_heading_deg,
        "plane": plane_json(result),
        "zones": zones_json(result.zones),
        "survey": survey_json(result),
    }
    if result.upload is not None:
        up = result.upload
        out["upload"] = {"count": up.mission_items, "home_row": up.home_row,
                         "verified": up.verified, "firmware": up.firmware.name,
                         "retries": up.retries, "backup_s": up.backup_s,
                         "upload_s": up.upload_s, "verify_s": up.verify_s,
                         "backup": None if result.backup is None else str(result.backup)}
    if result.flight is not None:
        out["flight"] = {"reached": list(result.flight.reached),
                         "positions": len(result.flight.positions),
                         "landed": result.flight.landed,
                         "min_agl_m": result.flight.min_agl_m}
    if preflight is not None:
        out["preflight"] = preflight.to_json()
    return out


def survey_json(result: PlanResult) -> JsonObject | None:
    """A survey's figures (``survey_figures``; null for a route)."""
    return None if result.survey is None else survey_figures(result.survey)


def survey_figures(survey: SurveyPlan) -> JsonObject:
    """A survey's height band, line spacing and angle, trigger distance, lines, photos, the
    GSD they achieve (min/median/max, cm/px), the uncovered area (0 when the coverage is
    proven), the least overlaps achieved, how far off its place each photo may be for that
    proof (``cross_track_m``, a plane's; 0 for a copter) and a plane's modelled height on
    the lines (``flown_agl_m``, [least, most]; null for a copter): ``plan --json``'s ``survey`` and
    the map page's survey panel."""
    c = survey.coverage
    return {"agl_m": survey.agl_m, "agl_tolerance_m": survey.spec.agl_tolerance_m,
            "spacing_m": survey.spacing_m, "trigger_distance_m": survey.trigger_m,
            "angle_deg": survey.angle_deg, "lines": len(survey.lines),
            "photos": survey.photo_count, "area_m2": c.polygon_m2,
            "uncovered_m2": c.uncovered_m2,
            "least_front_overlap_pct": finite(c.least_front_overlap_pct),
            "least_side_overlap_pct": finite(c.least_side_overlap_pct),
            "gsd_cm": {"min": c.gsd_min_cm, "median": c.gsd_median_cm, "max": c.gsd_max_cm},
            "cross_track_m": survey.cross_track_m,
            "flown_agl_m": None if survey.flown_agl_m is None else list(survey.flown_agl_m)}


def zones_json(zones: Sequence[ZoneDistance]) -> list[JsonObject]:
    """Every flown leg's distance to every zone (a plan's request's, a checked file's), in
    leg order: ``leg`` (a leg report's ``leg``), ``zone``, ``keep`` (``out``/``in``),
    ``horizontal_m`` (to the edge; negative inside a keep-out zone or outside the keep-in
    one), ``at_lat``/``at_lon`` (where on the leg), ``vertical_clear`` (over its ceiling or
    under its floor), ``margin_m``, ``ok``; [] without zones."""
    return [{"leg": d.leg, "zone": d.zone, "keep": d.keep.value,
             "horizontal_m": d.horizontal_m, "at_lat": d.lat, "at_lon": d.lon,
             "vertical_clear": d.vertical_clear, "margin_m": d.margin_m, "ok": d.ok}
            for d in zones]


def plane_json(result: PlanResult) -> JsonObject | None:
    """How a plane's flown path was proven (null for a copter): ``airspeed_m_s``,
    ``ground_speed_m_s`` (true airspeed at 3000 m), ``climb_deg``, ``min_turn_radius_m``,
    ``loiter_radius_m``, ``lag_s`` (climb lag), ``sway_m`` ([turn deg, metres] rows)."""
    from gcs_planner.vehicles.airframes import Airframe
    from gcs_planner.vehicles.flight_limits import SWAY_TABLE, plane_limits
    from gcs_planner.vehicles.lookup import profile_for

    if result.request.airframe is not Airframe.PLANE:
        return None
    options = result.request.mission
    flight = plane_limits(profile_for(options.firmware, options.vehicle_type)).flight
    return {"airspeed_m_s": flight.airspeed_m_s, "ground_speed_m_s": flight.ground_speed_m_s,
            "climb_deg": flight.climb_deg, "min_turn_radius_m": flight.min_turn_radius_m,
            "loiter_radius_m": flight.loiter_radius_m, "lag_s": flight.lag_s,
            "sway_m": [list(row) for row in SWAY_TABLE]}


def limits_json(request: MissionRequest) -> list[JsonObject]:
    """Each limit a request is planned and judged with (``speed_m_s``, then the ``Limits``
    that are set): ``limit``, ``value``, ``unit`` and ``source``, which is ``{"kind":
    "request", "key": ...}`` (the request key, given or its default) or ``{"kind":
    "parameters", "airframe": ..., "params": [{"name", "value", "unit"}], "text": ...}``
    (derived from the airframe's parameter defaults)."""
    limits = request.limits
    rows = [_limit_row("speed_m_s", request.mission.cruise_speed_m_s, "m/s",
                       request.speed_source)]
    for name, unit in LIMIT_UNITS.items():
        value = getattr(limits, name)
        if value is not None:
            rows.append(_limit_row(name, value, unit, limits.source(name)))
    return rows


def _limit_row(name: str, value: float, unit: str, source: LimitSource) -> JsonObject:
    if isinstance(source, RequestKey):
        where: JsonObject = {"kind": "request", "key": source.key}
    else:
        where = {"kind": "parameters", "airframe": source.airframe,
                 "params": [{"name": p.name, "value": p.value, "unit": p.unit}
                            for p in source.params], "text": source.text}
    return {"limit": name, "value": value, "unit": unit, "source": where}


def pair_json(pair: PairReport) -> JsonObject:
    """A scheduled pair's exact minima: ``a``, ``b``, ``horizontal_m`` at ``horizontal_s``
    and ``horizontal_at`` [lat, lon, alt], ``vertical_m`` then, and the least height
    difference while horizontally too close (``vertical_within_m`` at
    ``vertical_within_s``, null if never)."""
    return {"a": pair.a, "b": pair.b, "horizontal_m": pair.horizontal_m,
            "horizontal_s": pair.horizontal_s, "horizontal_at": list(pair.horizontal_at),
            "vertical_m": pair.vertical_m, "vertical_within_m": pair.vertical_within_m,
            "vertical_within_s": pair.vertical_within_s}


def schedule_json(plan: FleetPlan) -> JsonObject:
    """The separation report (``out/<fleet>-separation.json``): ``fleet``, ``feasible``,
    ``reason``, the minima (``separation_m``, ``vertical_separation_m``, ``time_margin_s``,
    ``max_delay_s``), ``strategy``, ``vehicles`` (``name``, ``delay_s``, ``duration_s``),
    ``pairs`` (``pair_json`` plus ``separated``), ``observed`` (each ``ObservedPair``'s
    fields) and ``timing_s``."""
    sep = plan.request.separation
    schedule = plan.schedule
    return {
        "fleet": plan.request.name, "feasible": plan.feasible, "reason": plan.reason,
        "separation_m": sep.horizontal_m, "vertical_separation_m": sep.vertical_m,
        "time_margin_s": sep.time_margin_s, "max_delay_s": sep.max_delay_s,
        "strategy": "departure holds",
        "vehicles": [{"name": n, "delay_s": plan.delay_s(n),
                      "duration_s": None if schedule is None else schedule.durations_s[i]}
                     for i, n in enumerate(plan.names)],
        "pairs": [] if schedule is None else [
            {**pair_json(p), "separated": p.separated(sep)} for p in schedule.pairs],
        "observed": [dataclasses.asdict(o) for o in plan.observed],
        "timing_s": dict(plan.timing_s),
    }


def fleet_json(plan: FleetPlan) -> JsonObject:
    """A fleet for scripts: ``schedule_json`` with each vehicle's ``error`` (null: none) and
    ``result`` (``plan_json``), and the ``files`` written."""
    out = schedule_json(plan)
    for entry, result in zip(out["vehicles"], plan.results, strict=True):
        entry["error"] = plan.errors.get(entry["name"])
        entry["result"] = plan_json(result)
    out["files"] = [str(p) for p in plan.files]
    return out



# --- experiments -----------------------------------------------------------------------

def table1_json(stats: Sequence[AlgorithmStats], settings: Table1Settings) -> JsonObject:
    """``bench table1 --json``: the ``settings``, the ``paper``'s mean and std per
    environment and algorithm, and ours (``environments``: ``AlgorithmStats.to_json``)."""
    from gcs_planner.planning.experiment import PAPER_TABLE1

    environments: dict[str, JsonObject] = {}
    for s in stats:
        environments.setdefault(s.environment, {})[s.algorithm.name] = s.to_json()
    return {
        "settings": {
            "runs": settings.runs, "iterations": settings.iterations, "agents": settings.agents,
            "planes": settings.planes, "check": settings.check, "units": settings.units,
            "seed": settings.seed, "mfo_variant": str(settings.mfo_variant),
        },
        "paper": {env: {a.name: {"mean": m, "std": sd} for a, (m, sd) in algs.items()}
                  for env, algs in PAPER_TABLE1.items()},
        "environments": environments,
    }
