"""``fly --track track.html``: after the flight, the flown track over the plan's page,
coloured by clearance above our DEM, with the flight's summary (``mapview.track``).

The page is written however the flight ends: flown to the end it shows the flight's own
log (``PlanResult.flight``, whose ``min_agl_m`` is the summary's lowest AGL); ended by an
alarm, a lost link or Ctrl-C it shows what the telemetry tap heard (``FlightTap``, the same
``FlightRecord`` the watch keeps) with the error line as the outcome. The path is checked
before anything is sent and the page written atomically.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_planner.errors import GcsPlannerError

if TYPE_CHECKING:
    from gcs_planner.app.live_map import FlightTap
    from gcs_planner.app.plan import PlannerService
    from gcs_planner.app.result import PlanResult
    from gcs_planner.app.vehicle import Connection
    from gcs_planner.link import VehicleLink
    from gcs_planner.link.flight.state import FlightLog, Position
    from gcs_planner.mapview.live import LatestState
    from gcs_planner.mapview.track import FlightSummary

__all__ = ["check_track_output", "flight_summary", "track_page", "write_track_page",
           "fly_followed"]


def check_track_output(out: Path, *, field: str = "--track") -> None:
    """InputError naming ``field`` unless ``out`` is an .html/.htm file we can write."""
    from gcs_planner.app.map import PAGE_SUFFIXES
    from gcs_planner.fileio import check_outputs

    check_outputs({field: out}, suffixes={field: PAGE_SUFFIXES})


def _outcome(log: FlightLog | None, error: BaseException | None) -> tuple[str, bool]:
    if error is None and log is not None:
        end = "; landed and disarmed" if log.landed else ""
        return f"flown to the end: {len(log.reached)} items reached{end}", True
    if isinstance(error, KeyboardInterrupt):
        return "interrupted (Ctrl-C) while flying", False
    return (str(error) if error is not None else "the flight did not end"), False


def flight_summary(result: PlanResult, positions: Sequence[Position], *, reached: Sequence[int],
                   lowest_agl_m: float, landed: bool = False,
                   log: FlightLog | None = None, error: BaseException | None = None
                   ) -> FlightSummary:
    """The summary of ``result``'s flight: ``log`` when it was flown to the end, else the
    ``error`` that ended it, with what was heard (``positions``, ``reached``, the lowest
    AGL en route)."""
    from gcs_planner.mapview.track import summarize
    from gcs_planner.mission.track import flight_track

    outcome, ok = _outcome(log, error)
    path = [(p.lat_deg, p.lon_deg) for p in flight_track(result.mission, result.terrain)]
    return summarize(positions, outcome=outcome, ended_well=ok, reached=reached,
                     items=len(result.mission.items), lowest_agl_m=lowest_agl_m, path=path,
                     landed=landed)


def track_page(result: PlanResult, *, log: FlightLog | None = None,
               tap: FlightTap | None = None, error: BaseException | None = None) -> str:
    """The plan's page with the flown track (for notebooks too): from ``log`` (a flight
    flown to the end, ``result.flight`` by default), else from what ``tap`` heard of a
    flight that ``error`` ended."""
    from gcs_planner.app.map import plan_view
    from gcs_planner.mapview import page_html
    from gcs_planner.mapview.track import track_extra

    log = log if log is not None or error is not None else result.flight
    if error is None and log is not None:
        positions: Sequence[Position] = log.positions
        summary = flight_summary(result, positions, reached=log.reached,
                                 lowest_agl_m=log.min_agl_m, landed=log.landed, log=log)
    else:
        record = None if tap is None else tap.record
        positions = () if record is None else tuple(record.positions)
        summary = flight_summary(
            result, positions, reached=() if record is None else tuple(record.reached),
            lowest_agl_m=math.nan if record is None else record.lowest_agl(),
            error=error)
    extra = track_extra(positions, summary, required_m=result.required_clearance_m)
    return page_html(plan_view(result), extras=(extra,))


def write_track_page(result: PlanResult, out: Path, **flown: Any) -> Path:
    """Write ``track_page(result, **flown)`` to ``out`` atomically; returns ``out``."""
    from gcs_planner.fileio import write_text_atomic

    check_track_output(out)
    write_text_atomic(out, track_page(result, **flown))
    return out


def fly_followed(service: PlannerService, result: PlanResult, connection: Connection | str,
                 *, track: Path | None = None, state: LatestState | None = None,
                 on_track: Callable[[Path], None] | None = None,
                 warn: Callable[[str], None] | None = None,
                 before_flight: Callable[[VehicleLink, PlanResult], None] | None = None,
                 **options: Any) -> PlanResult:
    """``service.fly`` with the telemetry tap on its link from the verified upload on: the
    newest state goes to ``state`` (the live map), and ``track`` is written once the flight
    ends, also when it ends badly (then ``on_track`` hears of it before the error goes
    on; a page that cannot be written then is a ``warn``ing, not a second error)."""
    from gcs_planner.app.live_map import FlightTap
    from gcs_planner.link import for_vehicle

    if track is not None:
        check_track_output(track)
    tap = FlightTap(mission_items=lambda vehicle: for_vehicle(result.mission, vehicle),
                    terrain=result.terrain, state=state)

    def follow(link: VehicleLink, uploaded: PlanResult) -> None:
        tap.attach(link)
        if before_flight is not None:
            before_flight(link, uploaded)

    try:
        flown = service.fly(result, connection, before_flight=follow, **options)
    except (GcsPlannerError, KeyboardInterrupt) as err:
        tap.close()
        if track is not None and tap.attached:
            try:
                write_track_page(result, track, tap=tap, error=err)
            except (GcsPlannerError, OSError) as failed:
                if warn is not None:
                    warn(f"--track: the flown track was not written: {failed}")
            else:
                if on_track is not None:
                    on_track(track)
        raise
    finally:
        tap.close()
    if track is not None:
        write_track_page(flown, track)
        if on_track is not None:
            on_track(track)
    return flown
