"""``plan`` and ``fly`` of a fleet request: every vehicle planned, separated, written, uploaded
and flown, with one progress view and a table per vehicle."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

from gcs_planner.cli.link import connection
from gcs_planner.cli.ui import STAGE_LABELS, Ui, event_info, progress_columns
from gcs_planner.errors import InputError, OperationError
from gcs_planner.progress import ProgressEvent, ProgressFn

if TYPE_CHECKING:  # rich and the app load when a command runs
    from rich.table import Table

    from gcs_planner.app import Connection, FleetPlan, FleetRequest, FleetService

__all__ = ["run_fleet_plan", "run_fleet_fly", "connections"]

_SINGLE_ONLY = {"out": "--out", "plan_json": "--plan-json", "geojson": "--geojson"}


def run_fleet_plan(args: argparse.Namespace, ui: Ui, fleet: FleetRequest) -> int:
    """Plan and write every vehicle's mission and the separation report; ``--upload`` also
    uploads to every vehicle at once."""
    for name, flag in _SINGLE_ONLY.items():
        if getattr(args, name, None) is not None:
            raise InputError(f"a fleet writes out/{fleet.name}-<vehicle>.* for each vehicle; "
                             f"{flag} names one file", field=flag)
    if args.upload not in (None, ""):
        raise InputError("for a fleet give --upload alone; each vehicle's connection comes "
                         "from the request or --connect NAME=CONN", field="--upload")
    links = connections(args, fleet) if args.upload is not None else None
    page = getattr(args, "html", None)  # checked before planning (cli.plan.run_plan)
    with _planned(args, ui, fleet) as (service, plan):
        if page is not None:
            from gcs_planner.app.map import write_fleet_page

            write_fleet_page(plan, page, tiles=getattr(args, "tiles", None))
        if links is not None:
            plan = service.upload(plan, links)
    _show(ui, plan, as_json=args.json)
    if page is not None and not args.json:
        ui.out.print(f"wrote {page}")
    return _exit(plan)


def run_fleet_fly(args: argparse.Namespace, ui: Ui, fleet: FleetRequest) -> int:
    """Plan, write, upload to all, then fly all (none unless every upload verified)."""
    links = connections(args, fleet)
    with _planned(args, ui, fleet) as (service, plan):
        plan = service.fly(plan, links, time_scale=args.time_scale, force=args.force)
    _show(ui, plan, as_json=args.json)
    return _exit(plan)


@contextmanager
def _planned(args: argparse.Namespace, ui: Ui, fleet: FleetRequest
             ) -> Iterator[tuple[FleetService, FleetPlan]]:
    """The planned, exported fleet inside its progress view and executor."""
    from gcs_planner.app import FleetService
    from gcs_planner.app.plan import open_executor

    with fleet_progress(ui, [v.name for v in fleet.vehicles]) as (progress, per_vehicle), \
            open_executor(args.workers, args.scheduler) as executor:
        service = FleetService(executor=executor, progress=progress,
                               vehicle_progress=per_vehicle)
        plan = service.plan(fleet)
        for result in plan.results:
            for warning in result.warnings:
                ui.warn(f"{_vehicle(plan, result.request.name)}: {warning}")
        if not plan.feasible:
            _show(ui, plan, as_json=args.json)
        yield service, service.export(plan)


def _vehicle(plan: FleetPlan, request_name: str) -> str:
    return request_name.removeprefix(plan.request.name + "-")


def _exit(plan: FleetPlan) -> int:
    if plan.errors:
        failed = ", ".join(plan.errors)
        raise OperationError(f"{failed} failed (see the table); the others' state is shown "
                             "above", stage="fleet")
    return 0


def connections(args: argparse.Namespace, fleet: FleetRequest) -> dict[str, Connection]:
    """Each vehicle's connection: ``--connect NAME=CONN`` over the request's ``connection``;
    ``--sign KEY`` signs every vehicle's link with that one key (one operator, one key given
    to each vehicle with ``signing setup``; every connecting command takes one ``--sign``)."""
    urls = {v.name: v.connection for v in fleet.vehicles if v.connection}
    for given in args.connect or ():
        name, sep, url = given.partition("=")
        if not sep or not url:
            raise InputError(f"for a fleet give --connect NAME=CONN, got {given!r}",
                             field="--connect")
        fleet.vehicle(name)
        urls[name] = url
    missing = [v.name for v in fleet.vehicles if v.name not in urls]
    if missing:
        raise InputError(f"no connection for {', '.join(missing)}: give the vehicle's "
                         "'connection' in the request or --connect NAME=CONN",
                         field="--connect")
    return {name: connection(args, url) for name, url in urls.items()}


@contextmanager
def fleet_progress(ui: Ui, names: list[str]
                   ) -> Iterator[tuple[ProgressFn, Callable[[str], ProgressFn | None]]]:
    """One view: a planning row, then one row per vehicle for its upload, hold and flight."""
    if ui.quiet:
        yield (lambda event: None), (lambda name: None)
        return
    from rich.progress import Progress

    width = max(len(n) for n in names) + 1
    with Progress(*progress_columns("{task.description}"), console=ui.err) as bar:
        planning = bar.add_task("Planning the fleet", total=None, info="")
        rows: dict[str, Any] = {}

        def plan_update(event: ProgressEvent) -> None:
            label = "Separating" if event.stage == "deconflict" else "Planning the fleet"
            bar.update(planning, description=label, completed=event.done,
                       total=event.total or None, info=event.info or "")

        def vehicle(name: str) -> ProgressFn:
            def update(event: ProgressEvent) -> None:
                if name not in rows:
                    rows[name] = bar.add_task(name, total=None, info="")
                stage = STAGE_LABELS.get(event.stage, event.stage)
                bar.update(rows[name], description=f"{name:<{width}} {stage:<10}",
                           completed=event.done, total=event.total or None,
                           info=event_info(event))
            return update

        yield plan_update, vehicle


def _show(ui: Ui, plan: FleetPlan, *, as_json: bool) -> None:
    if as_json:
        from gcs_planner.app.serialize import fleet_json

        ui.print_json(fleet_json(plan))
        return
    from rich.markup import escape

    ui.out.print(vehicles_table(plan))
    ui.out.print(pairs_table(plan))
    verdict = "[green]separated[/]" if plan.feasible else f"[red]NOT SEPARATED[/]: {plan.reason}"
    ui.out.print(f"fleet {plan.request.name}: {verdict} (planning {plan.timing_s['plan']:.1f} s,"
                 f" deconfliction {plan.timing_s['deconflict']:.2f} s)")
    for path in plan.files:
        ui.out.print(f"wrote {path}")
    for name, error in plan.errors.items():
        ui.out.print(f"[red]{name}[/]: {escape(error)}")


def vehicles_table(plan: FleetPlan) -> Table:
    """Per vehicle: its plan and hold; once sent, its upload; once flown, its flight."""
    from rich.table import Table

    sep = plan.request.separation
    table = Table(title=f"Fleet {plan.request.name}: {sep.horizontal_m:g} m apart or "
                  f"{sep.vertical_m:g} m above, timing +-{sep.time_margin_s:g} s + "
                  f"{sep.time_margin_pct:g} %",
                  padding=(0, 1, 0, 0))
    sent = plan.errors or any(r.upload is not None for r in plan.results)
    flown = any(r.flight is not None for r in plan.results)
    columns = ["vehicle", "plan", "km", "clr m", "hold s", "flight s"]
    columns += ["upload"] if sent else []
    columns += ["reached", "low AGL", "low sep m"] if flown else []
    for column in columns:
        table.add_column(column, justify="right", no_wrap=True)
    durations = {} if plan.schedule is None else dict(
        zip(plan.names, plan.schedule.durations_s, strict=True))
    for name, result in zip(plan.names, plan.results, strict=True):
        row = [name, "safe" if result.feasible else "[red]UNSAFE[/]",
               f"{result.length_m / 1000:.2f}", f"{result.min_clearance_m:.1f}",
               f"{plan.delay_s(name):g}" if plan.schedule else "",
               f"{durations[name]:.0f}" if name in durations else ""]
        error = plan.errors.get(name)
        if sent:
            row.append("[red]failed[/]" if error and result.upload is None else
                       "" if result.upload is None else
                       "verified" if result.upload.verified else "[red]NOT verified[/]")
        if flown:
            flight = result.flight
            if flight is None:
                row += ["[red]not flown[/]" if error else "", "", ""]
            else:
                row += [f"{len(flight.reached)}{', landed' if flight.landed else ''}",
                        "" if math.isnan(flight.min_agl_m) else f"{flight.min_agl_m:.1f}",
                        _lowest_observed(plan, name)]
        table.add_row(*row)
    return table


def _lowest_observed(plan: FleetPlan, name: str) -> str:
    pairs = [o for o in plan.observed if name in (o.a, o.b)]
    if not pairs:
        return ""
    low = min(pairs, key=lambda o: o.horizontal_m)
    other = low.b if low.a == name else low.a
    mark = "[red]" if low.conflict else ""
    return f"{mark}{low.horizontal_m:.0f} ({other}, {low.vertical_m:.0f} up){'[/]' if mark else ''}"


def pairs_table(plan: FleetPlan) -> Table:
    """Per pair: the exact least horizontal distance on the schedule, when and where, the
    height difference then, and the least one wherever horizontally closer than the minimum."""
    from rich.table import Table

    table = Table(title="Pairs on the schedule: exact minima, metres", padding=(0, 1, 0, 0))
    for column in ("pair", "closest", "at s", "near", "dh then", "dh inside", "ok"):
        table.add_column(column, justify="right", no_wrap=True)
    if plan.schedule is None:
        return table
    sep = plan.request.separation
    for p in plan.schedule.pairs:
        lat, lon, _ = p.horizontal_at
        within = "" if p.vertical_within_m is None else f"{p.vertical_within_m:.1f}"
        table.add_row(f"{p.a}-{p.b}", f"{p.horizontal_m:.1f}", f"{p.horizontal_s:.0f}",
                      f"{lat:.5f} {lon:.5f}", f"{p.vertical_m:.1f}", within,
                      "yes" if p.separated(sep) else "[red]NO[/]")
    table.caption = (f"dh inside: least height difference while closer than "
                     f"{sep.horizontal_m:g} m")
    return table
