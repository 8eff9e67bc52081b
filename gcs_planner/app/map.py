"""The operator's offline map page (``gcs_planner.mapview``) of a mission file or of a plan:
what ``map`` and ``plan --html`` write, and the page as a string for notebooks.

A file's legs are judged as ``check`` judges them (``mission.track.mission_legs`` and the
one verdict), its zones are those ``check`` uses (``files.zones_to_check``); a plan's page
shows ``PlanResult.judged``, so its lowest clearance is ``plan --json``'s
``min_clearance_m``. Outputs are checked before any work, and written atomically.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from gcs_planner.errors import InputError

if TYPE_CHECKING:
    from gcs_planner.app.result import PlanResult
    from gcs_planner.mapview import MapView
    from gcs_planner.mission.legs import LegReport
    from gcs_planner.mission.model import Firmware

__all__ = ["PAGE_SUFFIXES", "check_page_output", "file_view", "plan_view", "page_html",
           "write_page", "write_plan_page"]

PAGE_SUFFIXES = (".html", ".htm")


def check_page_output(out: Path, *, field: str = "--out", tiles: str | None = None,
                      fleet: bool = False) -> None:
    """InputError naming ``field`` for a page that could not be written (suffix, folder),
    a bad ``tiles`` URL, or a fleet (its page is not built yet)."""
    from gcs_planner.fileio import check_outputs
    from gcs_planner.mapview import check_tiles

    if fleet:
        raise InputError("the map page takes a single vehicle's request (fleet pages are not "
                         "built yet)", field=field)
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
    fence), over the DEM it was planned on."""
    from gcs_planner.mapview import MapView

    zones = result.request.airspace.zones or result.mission.fence
    return MapView(result.request.name, result.mission, result.judged, result.terrain,
                   result.terrain_name, tuple(zones), tiles)


def page_html(view: MapView) -> str:
    """The page as one self-contained HTML string (for notebooks: ``IPython.display.HTML``
    shows it in an iframe)."""
    from gcs_planner.mapview import page_html as build

    return build(view)


def write_page(view: MapView, out: Path, *, field: str = "--out") -> Path:
    """Write ``view``'s page to ``out`` atomically; returns ``out``."""
    from gcs_planner.fileio import write_text_atomic

    check_page_output(out, field=field, tiles=view.tiles)
    write_text_atomic(out, page_html(view))
    return out


def write_plan_page(result: PlanResult, out: Path, *, tiles: str | None = None) -> Path:
    """``plan --html page.html``: the plan's page (check ``out`` with
    ``check_page_output`` before planning)."""
    return write_page(plan_view(result, tiles=tiles), out, field="--html")
