"""The operator's offline map page (``gcs_planner.mapview``) of a mission file or of a plan:
what ``map`` and ``plan --html`` write, and the page as a string for notebooks.

A file's legs are judged as ``check`` judges them (``mission.track.mission_legs`` and the
one verdict), its zones are those ``check`` uses (``files.zones_to_check``); a plan's page
shows ``PlanResult.judged``, so its lowest clearance is ``plan --json``'s
``min_clearance_m``. A fleet's page (``fleet_view``) shows every vehicle's plan the same way,
each moved along the timed path the separation check flies it on, and the schedule's pair
minima (``plan --json``'s ``pairs``). Outputs are checked before any work, and written
atomically.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from gcs_planner.errors import InputError

if TYPE_CHECKING:
    from gcs_planner.app.fleet import FleetPlan
    from gcs_planner.app.result import PlanResult
    from gcs_planner.mapview import MapView
    from gcs_planner.mapview.data import FleetView
    from gcs_planner.mission.legs import LegReport
    from gcs_planner.mission.model import Firmware

__all__ = ["PAGE_SUFFIXES", "check_page_output", "file_view", "plan_view", "fleet_view",
           "page_html", "write_page", "write_plan_page", "write_fleet_page"]

PAGE_SUFFIXES = (".html", ".htm")


def check_page_output(out: Path, *, field: str = "--out", tiles: str | None = None) -> None:
    """InputError naming ``field`` for a page that could not be written (suffix, folder)
    or a bad ``tiles`` URL; a fleet's page is checked alike."""
    from gcs_planner.fileio import check_outputs
    from gcs_planner.mapview import check_tiles

    check_outputs({field: out}, suffixes={field: PAGE_SUFFIXES})
    check_tiles(tiles)


def file_view(path: Path, *, dem: Path | None = None, zones: Path | None = None,
              zone_margin_m: float | None = None, clearance_m: float = 30.0,
              vertical_error_m: float = 0.0, firmware: Firmware | None = None,
              tiles: str | None = None) -> MapView:
    """A .waypoints/.plan file's page: with ``dem`` every leg judged against ``clearance_m``
    (+ ``vertical_error_m``) as ``check`` does; without, the items and track alone.
    ``zones`` as ``check --zones`` (default: a .plan's own geoFence)."""
    from gcs_planner.app.files import zones_to_check
    from gcs_planner.app.terrain import load_terrain
    from gcs_planner.mapview import MapView
    from gcs_planner.mission.files import load_mission
    from gcs_planner.mission.legs import ClearanceLimit, judge

    mission = load_mission(path, firmware=firmware)
    airspace = zones_to_check(mission, zones, zone_margin_m)
    terrain = load_terrain(dem, field="--dem")
    legs: tuple[LegReport, ...] = ()
    if terrain is not None:
        from gcs_planner.mission.track import mission_legs

        legs = mission_legs(mission, terrain)
    judged = judge(legs, ClearanceLimit(clearance_m, vertical_error_m))
    return MapView(path.name, mission, judged, terrain, "" if dem is None else dem.name,
                   airspace.zones, tiles)


def plan_view(result: PlanResult, *, tiles: str | None = None) -> MapView:
    """A plan's page: its mission as judged, the request's zones (else the mission's
    fence), over the DEM it was planned on; a survey's area, lines, photos and footprints."""
    from gcs_planner.mapview import MapView

    zones = result.request.airspace.zones or result.mission.fence
    return MapView(result.request.name, result.mission, result.judged, result.terrain,
                   result.terrain_name, tuple(zones), tiles, result.survey)


def fleet_view(plan: FleetPlan, *, tiles: str | None = None) -> FleetView:
    """A fleet's page: each vehicle's ``plan_view`` and the timed path the separation check
    flies it on (``app.fleet.deconflict``'s profiles, each shifted by its hold), the
    schedule's pairs with both positions at their closest (InputError: not scheduled)."""
    import numpy as np

    from gcs_planner.fleet.timing import fleet_frame, flight_profile
    from gcs_planner.mapview.data import FleetPair, FleetVehicle, FleetView

    schedule = plan.schedule
    if schedule is None:
        raise InputError(f"the fleet has no schedule to show ({plan.reason})", field="--html")
    results = plan.results
    frame = fleet_frame([r.mission for r in results])
    vehicles, profiles = [], {}
    for vehicle, result in zip(plan.request.vehicles, results, strict=True):
        if result.terrain is None:
            raise InputError(f"{vehicle.name}: its plan has no terrain", field="--html")
        profile = flight_profile(vehicle.name, result.mission, result.terrain, frame)
        delay = plan.delay_s(vehicle.name)
        profiles[vehicle.name] = (profile, delay)
        timed = tuple((float(t) + delay, *frame.to_geodetic(p))
                      for t, p in zip(profile.air.t, profile.air.positions, strict=True))
        vehicles.append(FleetVehicle(vehicle.name, plan_view(result, tiles=tiles), delay,
                                     timed, profile.ends_airborne))

    def position(name: str, at_s: float) -> tuple[float, float, float]:
        """Where the check has ``name`` at ``at_s``: on its flight, else at its hold."""
        profile, delay = profiles[name]
        air, local = profile.air, at_s - delay
        if local > air.t[-1] and profile.ends_airborne and profile.hold_centre is not None:
            return frame.to_geodetic(profile.hold_centre)
        return frame.to_geodetic(air.at(np.array([min(max(local, air.t[0]),
                                                      air.t[-1])]))[0])

    sep = plan.request.separation
    pairs = tuple(FleetPair(p.a, p.b, p.horizontal_m, p.horizontal_s, p.vertical_m,
                            position(p.a, p.horizontal_s) if np.isfinite(p.horizontal_m)
                            else (np.nan,) * 3,
                            position(p.b, p.horizontal_s) if np.isfinite(p.horizontal_m)
                            else (np.nan,) * 3,
                            p.separated(sep), p.vertical_within_m) for p in schedule.pairs)
    first = results[0]
    zones = first.request.airspace.zones or first.mission.fence
    return FleetView(plan.request.name, tuple(vehicles), pairs, sep.horizontal_m,
                     sep.vertical_m, first.terrain, first.terrain_name, tuple(zones), tiles)


def page_html(view: MapView | FleetView) -> str:
    """The page as one self-contained HTML string (for notebooks: ``IPython.display.HTML``
    shows it in an iframe)."""
    from gcs_planner.mapview import page_html as build

    return build(view)


def write_fleet_page(plan: FleetPlan, out: Path, *, tiles: str | None = None) -> Path:
    """``plan --html page.html`` of a fleet: its page (check ``out`` first)."""
    return write_page(fleet_view(plan, tiles=tiles), out, field="--html")


def write_page(view: MapView | FleetView, out: Path, *, field: str = "--out") -> Path:
    """Write ``view``'s page to ``out`` atomically; returns ``out``."""
    from gcs_planner.fileio import write_text_atomic

    check_page_output(out, field=field, tiles=view.tiles)
    write_text_atomic(out, page_html(view))
    return out


def write_plan_page(result: PlanResult, out: Path, *, tiles: str | None = None) -> Path:
    """``plan --html page.html``: the plan's page (check ``out`` with
    ``check_page_output`` before planning)."""
    return write_page(plan_view(result, tiles=tiles), out, field="--html")
