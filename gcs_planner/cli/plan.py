"""``plan``, ``fly`` and ``demo``: from a mission request to files and a verified, flown mission."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_planner.app.choices import (
    ALTITUDE_FRAMES,
    FINISHES,
    FIRMWARES,
    MAX_AGENTS,
    ON_ALARM,
    OPTIMIZERS,
    OUTPUT_KINDS,
)
from gcs_planner.app.terrain import DemOption
from gcs_planner.cli.args import (
    METRES,
    SECONDS,
    SPEEDUP,
    add_executor_options,
    int_at_least,
)
from gcs_planner.cli.fleet import run_fleet_fly, run_fleet_plan
from gcs_planner.cli.link import connection, connection_args, takeover_arg
from gcs_planner.cli.ui import Ui, items_text, stage_progress
from gcs_planner.cli.vehicle import map_args, wants_map
from gcs_planner.errors import InputError

if TYPE_CHECKING:  # the app (terrain readers, planner) is imported when a command runs
    from rich.table import Table

    from gcs_planner.app import FleetRequest, MissionRequest, PlannerService, PlanResult, Preflight
    from gcs_planner.app.fence import FenceArmed

__all__ = ["register", "summary_table", "legs_table", "fence_line"]


# CLI flag -> request key; the flags override the request file.
_OVERRIDES = {
    "dem": "terrain.dem", "seed": "planner.seed", "algorithm": "planner.algorithm",
    "iterations": "planner.iterations", "agents": "planner.agents", "planes": "planner.planes",
    "clearance": "constraints.clearance_m", "firmware": "mission.firmware",
    "frame": "mission.frame", "finish": "mission.finish",
    "vertical_error": "terrain.vertical_error_m",
}
# how errors name the files of ``plan``'s options, and of ``demo --out-dir``
CLI_OPTIONS = {"waypoints": "--out", "plan": "--plan-json", "geojson": "--geojson",
               "fence": "--fence"}
DEMO_OPTIONS = {kind: f"--out-dir ({kind})" for kind in OUTPUT_KINDS}


def _request_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--dem", action=DemOption,
                        help="DEM file, folder or .vrt, repeated for the tiles of one mosaic "
                             "(overrides [terrain] dem)")
    parser.add_argument("--seed", type=int_at_least(0))
    parser.add_argument("--algorithm", choices=OPTIMIZERS)
    parser.add_argument("--iterations", type=int_at_least(1))
    parser.add_argument("--agents", type=int_at_least(2, MAX_AGENTS))
    parser.add_argument("--planes", type=int_at_least(3))
    parser.add_argument("--clearance", type=METRES, metavar="M", help="minimum clearance, m")
    parser.add_argument("--vertical-error", type=METRES, metavar="M",
                        help="the DEM's vertical error, added to the clearance, m")
    parser.add_argument("--firmware", choices=FIRMWARES,
                        help="the mission's firmware; with a vehicle also the profile used "
                             "whatever its HEARTBEAT says")
    parser.add_argument("--frame", choices=ALTITUDE_FRAMES)
    parser.add_argument("--finish", choices=FINISHES)
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    add_executor_options(parser)  # where a fleet's vehicles are planned
    parser.add_argument("--timeout", type=SECONDS, default=10.0, metavar="S",
                        help="seconds to wait for the vehicle's heartbeat and the base of "
                             "each transfer's deadline (default 10)")
    connection_args(parser)


def _flight_options(fly: argparse.ArgumentParser) -> None:
    """Taking over, resuming, and what the flight watch does."""
    takeover_arg(fly)
    fly.add_argument("--from-item", type=int_at_least(1), metavar="N",
                     help="fly from mission item N on (MISSION_SET_CURRENT, verified); on "
                          "the ground after the takeoff")
    fly.add_argument("--ready-timeout", type=SECONDS, default=60.0, metavar="S",
                     help="wait up to S seconds for the vehicle's GPS fix, EKF and home "
                          "(default 60)")
    fly.add_argument("--on-alarm", choices=ON_ALARM, default="loiter",
                     help="what to command when the flight watch raises an alarm (ground "
                          "contact, disarm in the air, no progress, below clearance); "
                          "default loiter: it stops at once and waits for the operator")
    fly.add_argument("--alarm-margin", type=METRES, default=10.0, metavar="M",
                     help="alarm when the vehicle flies lower than the clearance less M "
                          "metres above our DEM (default 10)")
    fly.add_argument("--stall-timeout", type=SECONDS, default=30.0, metavar="S",
                     help="alarm after S seconds without progress along the mission "
                          "(default 30)")
    fly.add_argument("--fence", action="store_true",
                     help="before arming, upload the request's zones as the vehicle's fence "
                          "(verified by read-back) and set FENCE_ENABLE=1 (ArduPilot; its "
                          "FENCE_TYPE must include inclusion/exclusion zones)")
    fly.add_argument("--track", type=Path, metavar="TRACK.html",
                     help="after the flight, however it ends, write the flown track over the "
                          "plan's map, coloured by height above our DEM, with its summary")
    map_args(fly, "while it flies")


def register(subparsers: argparse._SubParsersAction) -> None:
    plan = subparsers.add_parser("plan", help="plan a mission request and write its files")
    plan.add_argument("request", type=Path, help="mission request (.toml)")
    plan.add_argument("--out", type=Path, metavar="FILE.waypoints")
    plan.add_argument("--plan-json", type=Path, metavar="FILE.plan")
    plan.add_argument("--geojson", type=Path, metavar="FILE.geojson")
    plan.add_argument("--fence", type=Path, metavar="FILE",
                      help="also write the request's zones as a fence file (.plan, .geojson, "
                           ".fence/.txt/.waypoints QGC WPL)")
    plan.add_argument("--upload", metavar="CONN", nargs="?", const="",
                      help="also upload and verify over MAVLink (a fleet: --upload alone, "
                           "each vehicle to its own connection)")
    plan.add_argument("--connect", action="append", metavar="NAME=CONN",
                      help="a fleet vehicle's connection, over the request's (repeatable)")
    plan.add_argument("--html", type=Path, metavar="PAGE.html",
                      help="also write the plan's offline map page (docs/map.md)")
    plan.add_argument("--tiles", metavar="URL",
                      help="with --html, also offer online map tiles from this {z}/{x}/{y} "
                           "URL (the page stays offline without it)")
    _request_options(plan)
    plan.set_defaults(func=run_plan)
    fly = subparsers.add_parser("fly", help="plan, upload, verify, arm, AUTO and follow the "
                                "flight until the mission ends")
    fly.add_argument("request", type=Path, help="mission request (.toml)")
    fly.add_argument("--connect", action="append", metavar="CONN",
                     help="the vehicle's connection; a fleet: NAME=CONN per vehicle "
                          "(repeatable) over the request's")
    fly.add_argument("--force", action="store_true",
                     help="fly even when the way from the vehicle to the mission's start is "
                          "unsafe (its lowest clearance and where are printed first)")
    _flight_options(fly)
    fly.add_argument("--time-scale", type=SPEEDUP, default=1.0, metavar="F",
                     help="a fleet's vehicles run F times faster than real time (a "
                          "simulator's --speedup): departure holds are F times shorter")
    _request_options(fly)
    fly.set_defaults(func=run_fly)
    demo = subparsers.add_parser("demo", help="plan missions/demo.toml, fly it on an "
                                 "in-process simulated vehicle, print the summary")
    demo.add_argument("--speedup", type=SPEEDUP, default=60.0,
                      help="simulated time runs this many times faster (default 60)")
    demo.add_argument("--out-dir", type=Path, metavar="DIR",
                      help="where the mission files go (default missions/out)")
    demo.add_argument("--json", action="store_true", help="print the result as JSON")
    demo.set_defaults(func=run_demo, timeout=10.0)


def _load(args: argparse.Namespace) -> MissionRequest | FleetRequest:
    from gcs_planner.app import load_any

    overrides = {key: getattr(args, flag) for flag, key in _OVERRIDES.items()}
    dem = overrides["terrain.dem"]
    if dem is not None:  # one path, or the tiles of a repeated --dem (``DemOption``)
        overrides["terrain.dem"] = ([str(p.resolve()) for p in dem] if isinstance(dem, tuple)
                                    else str(Path(dem).resolve()))
    return load_any(args.request, overrides)


def _plan(service: PlannerService, request: MissionRequest, ui: Ui, *, as_json: bool,
          outputs: dict[str, Path | None] | None = None, scheduler: str | None = None,
          options: dict[str, str] | None = None) -> PlanResult:
    """Plan and write the files; an unsafe plan is shown (why) before export refuses it.
    Every output is checked first (``app.outputs``): a bad one costs no planning."""
    from gcs_planner.app.outputs import check_plan_outputs, clearance_warnings
    from gcs_planner.app.plan import BUDGET_FIELDS, check_budget, estimate, plan_single

    check_plan_outputs(request, outputs, options=CLI_OPTIONS if options is None else options)
    for warning in (check_budget(estimate(request), fields=BUDGET_FIELDS),
                    *clearance_warnings(request)):
        if warning:
            ui.warn(warning)
    result = plan_single(service, request, scheduler)
    for warning in result.warnings:
        ui.warn(warning)
    if not result.feasible:
        _show(ui, result, as_json=as_json)
    return service.export(result, outputs)


def run_plan(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import FleetRequest, PlannerService

    request = _load(args)
    if args.tiles is not None and args.html is None:
        raise InputError("online tiles are for the map page: give --html PAGE.html too",
                         field="--tiles")
    if args.html is not None:  # checked before any planning (app.map)
        from gcs_planner.app.map import check_page_output

        check_page_output(args.html, field="--html", tiles=args.tiles)
    if isinstance(request, FleetRequest):
        return run_fleet_plan(args, ui, request)
    if args.upload == "":
        raise InputError("--upload needs the vehicle's connection (CONN)", field="--upload")
    if args.connect:
        raise InputError("--connect NAME=CONN is for fleet requests; give --upload CONN",
                         field="--connect")
    outputs = {"waypoints": args.out, "plan": args.plan_json, "geojson": args.geojson,
               "fence": args.fence}
    with stage_progress(ui) as progress:
        service = PlannerService(progress=progress)
        result = _plan(service, request, ui, as_json=args.json, outputs=outputs,
                       scheduler=args.scheduler)
        if args.html is not None:
            from gcs_planner.app.map import write_plan_page

            write_plan_page(result, args.html, tiles=args.tiles)
        if args.upload:
            said = len(result.warnings)
            result = service.upload(result, connection(args, args.upload))
            _warn_new(ui, result, said)
    _show(ui, result, as_json=args.json)
    if args.html is not None and not args.json:
        ui.out.print(f"wrote {args.html}")
    return 0


def run_fly(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import FleetRequest, PlannerService

    request = _load(args)
    fence = args.fence
    if args.track is not None:  # checked before any planning
        from gcs_planner.app.track_map import check_track_output

        check_track_output(args.track)
    if isinstance(request, FleetRequest):
        if fence:
            raise InputError("fly --fence takes a single vehicle's request", field="--fence")
        if args.track is not None or wants_map(args):
            raise InputError("fly --track and --map take a single vehicle's request",
                             field="--track" if args.track is not None else "--map")
        return run_fleet_fly(args, ui, request)
    if not args.connect or len(args.connect) != 1:
        raise InputError("give the vehicle's connection once: --connect CONN",
                         field="--connect")
    if fence and not request.airspace.zones:
        raise InputError("fly --fence: the request has no zones to fence; nothing was sent",
                         path=str(args.request), field="zones")
    from gcs_planner.cli.vehicle import preflight_shower

    seen: list[Preflight] = []
    armed: list[FenceArmed] = []
    with stage_progress(ui) as progress:
        service = PlannerService(progress=progress, on_preflight=preflight_shower(ui, seen))
        result = _plan(service, request, ui, as_json=args.json, scheduler=args.scheduler)
        said = len(result.warnings)
        options = {"force": args.force, "takeover_item": args.takeover,
                   "ready_s": args.ready_timeout, "start_item": args.from_item,
                   "on_alarm": args.on_alarm, "alarm_margin_m": args.alarm_margin,
                   "stall_s": args.stall_timeout}
        if args.track is not None or wants_map(args):
            result = _fly_followed(args, ui, service, result, fence=fence,
                                   on_fence=armed.append, **options)
        else:
            result = service.fly(result, connection(args, args.connect[0]), fence=fence,
                                 on_fence=armed.append, **options)
        _warn_new(ui, result, said)
    _show(ui, result, as_json=args.json, preflight=seen[-1] if seen else None,
          fence=armed[0] if armed else None)
    return 0


def _fly_followed(args: argparse.Namespace, ui: Ui, service: PlannerService,
                  result: PlanResult, **options: Any) -> PlanResult:
    """``fly --track``/``--map``: the flight with its telemetry tap, the live map served
    while it flies and the track written however it ends."""
    from gcs_planner.app.track_map import fly_followed
    from gcs_planner.cli.vehicle import flight_map

    with flight_map(args, ui, result) as state:
        return fly_followed(service, result, connection(args, args.connect[0]),
                            track=args.track, state=state, warn=ui.warn,
                            on_track=lambda path: ui.err.print(f"wrote {path}"), **options)


def _warn_new(ui: Ui, result: PlanResult, said: int) -> None:
    for warning in result.warnings[said:]:
        ui.warn(warning)


def run_demo(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import PlannerService, load_request, simulated_vehicle
    from gcs_planner.app.plan import demo_request_path

    request = load_request(demo_request_path())
    outputs = None
    if args.out_dir is not None:
        outputs = {kind: args.out_dir / f"{request.name}.{kind}"
                   for kind in ("waypoints", "plan", "geojson")}
    with stage_progress(ui) as progress:
        service = PlannerService(progress=progress)
        result = _plan(service, request, ui, as_json=args.json, outputs=outputs,
                       options=DEMO_OPTIONS)
        with simulated_vehicle(result, speedup=args.speedup) as connection:
            result = service.fly(result, connection, timeout_s=args.timeout)
    _show(ui, result, as_json=args.json)
    return 0


def _show(ui: Ui, result: PlanResult, *, as_json: bool,
          preflight: Preflight | None = None, fence: FenceArmed | None = None) -> None:
    if as_json:
        from gcs_planner.app.serialize import fence_armed_json, plan_json

        doc = plan_json(result, preflight)
        if fence is not None:
            doc["fence"] = fence_armed_json(fence)
        ui.print_json(doc)
        return
    ui.out.print(summary_table(result))
    ui.out.print(legs_table(result))
    for path in result.files:
        ui.out.print(f"wrote {path}")
    if result.backup is not None:
        ui.out.print(f"backup of the vehicle's previous mission saved to {result.backup}")
    if result.upload is not None:
        up = result.upload
        ui.out.print(f"uploaded {items_text(up.mission_items, up.home_row)} to "
                     f"{up.firmware.name}: {'verified' if up.verified else 'NOT verified'}")
    if fence is not None:
        ui.out.print(fence_line(fence))
    if result.flight is not None:
        flight = result.flight
        reached = flight.reached
        end = "; landed and disarmed" if flight.landed else ""
        low = ("" if flight.min_agl_m != flight.min_agl_m else
               f"; lowest AGL seen en route {flight.min_agl_m:.1f} m over our DEM")
        ui.out.print(f"flown to the end: {len(reached)} items reached, seq {reached[0]}.."
                     f"{reached[-1]}{end}{low}")


def fence_line(armed: FenceArmed) -> str:
    """``fly --fence``: what the vehicle enforces from now on."""
    check, report = armed.check, armed.report
    n = len(armed.zones)
    also = f"; it also enforces the {' and the '.join(check.also)}" if check.also else ""
    return (f"fence of {n} zone{'' if n == 1 else 's'} ({report.count} items) uploaded to "
            f"{report.firmware.name}: {'verified' if report.verified else 'NOT verified'}; "
            f"{check.enable_param} {armed.enabled:g} (was {armed.enabled_before:g}, read "
            f"back), {check.types_param} {check.types} left as it was{also}")


def summary_table(result: PlanResult) -> Table:
    """The one-screen summary of a plan and what happened to it."""
    from rich.table import Table

    legs = result.legs
    route = [s for s in legs if s.kind == "route"]
    table = Table(title=f"Mission {result.request.name}", show_header=False)
    table.add_column(style="bold")
    table.add_column()
    verdict = "[green]safe[/]" if result.feasible else f"[red]UNSAFE[/]: {result.reason}"
    low = result.lowest_leg
    required = result.required_clearance_m
    error = result.request.vertical_error_m
    rows = [
        ("terrain", result.terrain_name),
        ("route", f"{sum(s.length_m for s in route) / 1000:.2f} km in {len(route)} legs, "
                  f"{len(result.mission.items)} mission items"),
        ("clearance", f"min {result.min_clearance_m:.2f} m (exact, as written), "
                      f"required {required:g} m"),
    ]
    heading = result.mission.takeoff_heading_deg
    if heading is not None:
        rows.append(("takeoff", f"climb-out along {heading:.0f} deg: line the plane up on it"))
    if error:
        rows.append(("DEM error", f"{error:g} m, in the required clearance "
                                  f"({result.request.clearance_m:g} m + {error:g} m)"))
    if low is not None:
        rows.append(("lowest at", f"leg {low.index} (seq {low.from_seq}->{low.to_seq}) near "
                                  f"{low.min_lat:.5f}, {low.min_lon:.5f}"))
    rows += [
        ("max climb / turn", f"{max((s.climb_deg for s in route), default=0.0):.1f} / "
                             f"{max((s.turn_deg for s in route), default=0.0):.1f} deg"),
        *([("cost F", f"{result.cost['F']:.1f} (length {result.cost['F1']:.1f})")]
          if "F" in result.cost else []),
        *survey_rows(result),
        ("planning", f"{result.timing_s['plan']:.2f} s, {result.request.planner.algorithm}, "
                     f"seed {result.request.planner.seed}"),
        ("verdict", verdict),
    ]
    for name, value in rows:
        table.add_row(name, value)
    return table


def survey_rows(result: PlanResult) -> list[tuple[str, str]]:
    """A survey's summary lines: height, lines, photos, GSD, coverage (none for a route)."""
    survey = result.survey
    if survey is None:
        return []
    c = survey.coverage
    angle = "along the corridor" if survey.angle_deg is None else f"at {survey.angle_deg:g} deg"
    covered = ("[green]covered[/]" if c.uncovered_m2 <= 0.01
               else f"[red]{c.uncovered_m2:.1f} m2 uncovered[/]")
    return [
        ("survey", f"{len(survey.lines)} lines {angle}, {survey.spacing_m:.1f} m apart, "
                   f"{survey.agl_m:g} +- {survey.spec.agl_tolerance_m:g} m above the DEM"
                   + ("" if survey.flown_agl_m is None else
                      " (flown {:.1f}-{:.1f} m, modelled)".format(*survey.flown_agl_m))),
        ("photos", f"{survey.photo_count} every {survey.trigger_m:.1f} m, GSD "
                   f"{c.gsd_min_cm:.2f}/{c.gsd_median_cm:.2f}/{c.gsd_max_cm:.2f} cm "
                   "(min/median/max)"),
        ("coverage", f"{c.polygon_m2 / 1e4:.2f} ha {covered}, least overlap front "
                     f"{c.least_front_overlap_pct:.0f} %, side {c.least_side_overlap_pct:.0f} %"),
    ]


def legs_table(result: PlanResult) -> Table:
    """Per flown leg of the mission as written: wire seqs, kind, length, exact lowest
    clearance and where, highest AGL, climb and turn (metres and degrees)."""
    from rich.table import Table

    table = Table(title="Legs as written: exact clearance on the DEM (takeoff and landing "
                  "verticals need only stay above ground)", padding=(0, 1, 0, 0))
    for column in ("leg", "seq", "kind", "len m", "min clr m", "lowest at", "max AGL",
                   "climb", "turn"):
        table.add_column(column, justify="right", no_wrap=True)
    required = result.required_clearance_m
    for s in result.legs:
        clear = f"{s.min_clearance_m:.2f}"
        low = not s.keeps(required)
        route = s.kind == "route"
        table.add_row(str(s.index), f"{s.from_seq}-{s.to_seq}", s.kind, f"{s.length_m:.0f}",
                      f"[red]{clear}[/]" if low else clear,
                      f"{s.min_lat:.5f} {s.min_lon:.5f}", f"{s.max_agl_m:.0f}",
                      f"{s.climb_deg:.1f}" if route else "", f"{s.turn_deg:.1f}" if route else "")
    return table
