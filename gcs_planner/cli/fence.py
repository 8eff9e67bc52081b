"""``fence`` and ``rally`` ``upload``/``download``/``clear``: the vehicle's geofence and rally
points (MAV_MISSION_TYPE_FENCE and _RALLY), verified by read-back like missions."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_planner.cli.args import int_at_least
from gcs_planner.cli.link import connect_args, connected, connection, takeover_arg
from gcs_planner.cli.ui import Ui, stage_progress

if TYPE_CHECKING:
    from gcs_planner.app import GateOptions, Preflight

__all__ = ["register"]

_FILES = {"fence": "request .toml with [[zones]], or a .geojson zones file (.plan, QGC WPL "
                   "and MAVProxy fence files when gcs_planner.mission.fence_files is there)",
          "rally": ".plan, QGC WPL or MAVProxy rally file (gcs_planner.mission.fence_files)"}
_TYPES = {"fence": 1, "rally": 2}


def register(subparsers: Any) -> None:
    """Install ``fence`` and ``rally``, each with ``upload``, ``download`` and ``clear``."""
    for kind, text in (("fence", "the vehicle's geofence"), ("rally", "its rally points")):
        group = subparsers.add_parser(kind, help=f"upload, download or clear {text}")
        actions = group.add_subparsers(dest="action", metavar="ACTION", required=True,
                                       parser_class=type(group))
        up = actions.add_parser("upload", help=f"replace {text} (verified by read-back)")
        up.add_argument("file", type=Path, help=_FILES[kind])
        connect_args(up)
        up.add_argument("--verify", action=argparse.BooleanOptionalAction, default=True,
                        help="read the list back and compare item by item (default on)")
        up.add_argument("--retries", type=int_at_least(0, 20), default=3, metavar="N",
                        help="attempts after a failed transfer (default 3)")
        takeover_arg(up)
        up.set_defaults(func=run_upload, kind=kind)
        down = actions.add_parser("download", help=f"read {text}")
        connect_args(down)
        down.add_argument("--out", type=Path, metavar="FILE",
                          help="write it to FILE (fence: .plan, .geojson, .txt, .waypoints, "
                               ".fence; rally: .plan, .txt, .waypoints, .rally); default: "
                               "print it")
        down.set_defaults(func=run_download, kind=kind)
        clear = actions.add_parser("clear", help=f"delete {text}")
        connect_args(clear)
        takeover_arg(clear)
        clear.set_defaults(func=run_clear, kind=kind)


def _gate(args: argparse.Namespace) -> GateOptions:
    from gcs_planner.app import GateOptions

    return GateOptions(takeover_item=args.takeover)


def _count(kind: str, n: int) -> str:
    noun = ("zone" if kind == "fence" else "rally point") + ("" if n == 1 else "s")
    return f"{n} {noun}"


def run_upload(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import fence
    from gcs_planner.cli.vehicle import preflight_shower

    seen: list[Preflight] = []
    upload = fence.upload_fence_file if args.kind == "fence" else fence.upload_rally_file
    with stage_progress(ui) as progress:
        things, report = upload(args.file, connection(args), verify=args.verify,
                                retries=args.retries, progress=progress,
                                on_vehicle=connected(ui), gate=_gate(args),
                                on_preflight=preflight_shower(ui, seen))
    if args.json:
        from gcs_planner.app.serialize import list_upload_json

        ui.print_json(list_upload_json(args.kind, args.file, report))
        return 0
    state = "verified" if report.verified else "accepted, not verified"
    retries = f", {report.retries} retries" if report.retries else ""
    ui.out.print(f"uploaded {args.kind if args.kind == 'fence' else 'rally list'} of "
                 f"{_count(args.kind, len(things))} ({report.count} items) to "
                 f"{report.firmware.name}: {state} in {report.elapsed_s:.2f} s{retries}")
    return 0


def run_download(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import fence
    from gcs_planner.app.serialize import list_download_json

    read = fence.download_fence if args.kind == "fence" else fence.download_rally
    with ui.progress("Download", 0) as progress:
        got = read(connection(args), args.out, progress=progress, on_vehicle=connected(ui))
    doc = list_download_json(args.kind, got)
    if args.json:
        ui.print_json(doc)
        return 0
    listed = doc["zones"] if args.kind == "fence" else doc["points"]
    n, items = len(listed), doc["items"]
    where = f" to {got.path}" if got.path is not None else ""
    ui.out.print(f"downloaded {_count(args.kind, n)} ({items} items){where}")
    if got.path is None:
        for entry in listed:
            ui.out.print(_entry_line(entry))
    return 0


def _entry_line(entry: dict[str, Any]) -> str:
    if "circle" in entry:
        c = entry["circle"]
        return (f"  {entry['name']}: keep {entry['keep']}, circle {c['lat']:.7f}, "
                f"{c['lon']:.7f} r {c['radius_m']:g} m")
    if "polygon" in entry:
        first = entry["polygon"][0]
        return (f"  {entry['name']}: keep {entry['keep']}, polygon of "
                f"{len(entry['polygon'])} vertices from {first[0]:.7f}, {first[1]:.7f}")
    ref = "above home" if entry["relative"] else "AMSL"
    return f"  {entry['lat']:.7f}, {entry['lon']:.7f}, {entry['alt_m']:g} m {ref}"


def run_clear(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import fence
    from gcs_planner.cli.vehicle import preflight_shower

    fence.clear_list_on(connection(args), _TYPES[args.kind], on_vehicle=connected(ui),
                        gate=_gate(args), on_preflight=preflight_shower(ui, []))
    if args.json:
        from gcs_planner.app.serialize import list_clear_json

        ui.print_json(list_clear_json(args.kind))
    else:
        ui.out.print(f"vehicle {'fence' if args.kind == 'fence' else 'rally list'} cleared")
    return 0
