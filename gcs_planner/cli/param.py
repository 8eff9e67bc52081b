"""``param get/set/show/save/load``: read and change the vehicle's parameters."""

from __future__ import annotations

import argparse
import fnmatch
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich.table import Table

from gcs_planner import vehicle_ops
from gcs_planner.cli.link import _connect_args, _connected, connection
from gcs_planner.cli.ui import Ui, int_at_least, stage_progress
from gcs_planner.fileio import check_outputs
from gcs_planner.param_files import (
    SUFFIXES,
    file_format,
    parse_value,
    read_params,
    save_params,
    valid_name,
)

if TYPE_CHECKING:
    from gcs_planner.link import Timeouts, VehicleLink
    from gcs_planner.link.param_ops import LoadReport
    from gcs_planner.link.params import ParamValue

__all__ = ["register", "params_table", "refuse_change_if_armed"]

_WRITERS = {"parm": "MAVProxy", "param": "Mission Planner"}


def _param_name(text: str) -> str:
    """A parameter name, upper-cased as MAVProxy's ``param set`` does (vehicles' are)."""
    if not valid_name(text):
        raise argparse.ArgumentTypeError(
            f"not a parameter name (letters, digits and _, at most 16): {text!r}")
    return text.upper()


def _number(text: str) -> int | float:
    try:
        return parse_value(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def register(subparsers: Any) -> None:
    """Install ``param`` and its actions ``get``, ``set``, ``show``, ``save``, ``load``."""
    param = subparsers.add_parser("param", help="read, change, list, save or load the "
                                                "vehicle's parameters")
    actions = param.add_subparsers(dest="action", metavar="ACTION", required=True)
    get = actions.add_parser("get", help="read one parameter")
    get.add_argument("name", type=_param_name)
    change = actions.add_parser("set", help="change one parameter and verify the read-back")
    change.add_argument("name", type=_param_name)
    change.add_argument("value", type=_number, help="decimal, or 0x... hexadecimal")
    show = actions.add_parser("show", help="list the parameters, all or those matching")
    show.add_argument("pattern", nargs="?", default="*",
                      help="fnmatch pattern, any case (e.g. 'wpnav_*'; default all)")
    save = actions.add_parser("save", help="download every parameter to a .parm (MAVProxy) "
                                           "or .param (Mission Planner) file")
    save.add_argument("file", type=Path)
    load = actions.add_parser("load", help="set the parameters of a .parm or .param file "
                                           "that differ from the vehicle's, each verified")
    load.add_argument("file", type=Path)
    for sub, func in ((get, run_get), (change, run_set), (show, run_show), (save, run_save),
                      (load, run_load)):
        _connect_args(sub)
        sub.add_argument("--tries", type=int_at_least(1, 20), default=3, metavar="N",
                         help="send each request up to N times, a second apart (default 3)")
        sub.set_defaults(func=func)
    for sub in (change, load):
        sub.add_argument("--force", action="store_true",
                         help="change parameters even while the vehicle is armed")


def refuse_change_if_armed(link: VehicleLink, *, force: bool) -> None:
    """The pre-flight gate for ``param set`` and ``param load``: refused (exit 2, nothing
    sent) while the vehicle is armed or flying, as retuning a flying vehicle is rarely
    meant, or when our GCS id is taken; ``--force`` judges it as a mode change is judged
    (armed only warns)."""
    from gcs_planner.preflight import Action

    vehicle_ops.gated(link, Action.MODE if force else Action.PARAM_SET)


@contextmanager
def _vehicle(args: argparse.Namespace, ui: Ui, *, change: bool = False
             ) -> Iterator[tuple[VehicleLink, Timeouts]]:
    """The link (``cli.link.connection``: every connecting flag) and the parameter
    timeouts; with ``change``, after the pre-flight hook."""
    from gcs_planner.link.param_ops import param_timeouts

    conn = connection(args)
    with vehicle_ops.open_vehicle(conn, on_vehicle=_connected(ui)) as link:
        if change:
            refuse_change_if_armed(link, force=args.force)
        yield link, param_timeouts(conn.transfer_s, tries=args.tries)


def _result(ui: Ui, args: argparse.Namespace, lines: Sequence[str], data: dict[str, Any]
            ) -> int:
    if args.json:
        ui.print_json({"command": "param", "action": args.action, **data})
    else:
        for line in lines:
            ui.out.print(line, markup=False, soft_wrap=True)
    return 0


def _entry(p: ParamValue) -> dict[str, Any]:
    return {"name": p.name, "value": p.value, "type": p.type_name, "index": p.index}


def run_get(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.link.param_ops import get_param

    with _vehicle(args, ui) as (link, t):
        got = get_param(link, args.name, timeouts=t)
    return _result(ui, args, [f"{got.name} = {got.text} ({got.type_name})"], _entry(got))


def run_set(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.link.param_ops import set_param

    with _vehicle(args, ui, change=True) as (link, t):
        done = set_param(link, args.name, args.value, timeouts=t)
    new = done.new
    if isinstance(new.value, int) and new.value != args.value:  # C-cast beyond 2**24
        ui.warn(f"{new.name}: {args.value} travels as the float32 {new.text} "
                f"(ArduPilot's C-cast encoding of {new.type_name})")
    return _result(ui, args, [f"{new.name}: {done.old.text} -> {new.text} (verified)"],
                   {**_entry(new), "old": done.old.value, "requested": args.value,
                    "verified": True})


def params_table(shown: Sequence[ParamValue], total: int) -> Table:
    """The parameters ``shown`` (sorted by the caller) with the vehicle's ``total``."""
    table = Table(caption=f"{len(shown)} of {total} parameters")
    table.add_column("Name")
    table.add_column("Value", justify="right")
    table.add_column("Type")
    for p in shown:
        table.add_row(p.name, p.text, p.type_name)
    return table


def run_show(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.link.param_ops import fetch_params

    with stage_progress(ui) as progress, _vehicle(args, ui) as (link, t):
        values = fetch_params(link, timeouts=t, progress=progress)
    pattern = args.pattern.upper()
    shown = sorted((p for p in values if fnmatch.fnmatchcase(p.name.upper(), pattern)),
                   key=lambda p: p.name)
    if args.json:
        return _result(ui, args, [], {"pattern": args.pattern, "count": len(values),
                                      "params": [_entry(p) for p in shown]})
    ui.out.print(params_table(shown, len(values)))
    return 0


def run_save(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.link.param_ops import fetch_params

    fmt = file_format(args.file, field="file")
    check_outputs({"FILE": args.file}, suffixes={"FILE": tuple(SUFFIXES)})
    with stage_progress(ui) as progress, _vehicle(args, ui) as (link, t):
        values = fetch_params(link, timeouts=t, progress=progress)
    save_params(args.file, {p.name: p.value for p in values})
    return _result(ui, args, [f"saved {len(values)} parameters to {args.file} "
                              f"({_WRITERS[fmt]} {args.file.suffix})"],
                   {"file": str(args.file), "format": fmt, "count": len(values)})


def _load_lines(path: Path, done: LoadReport) -> list[str]:
    lines = [f"{r.name}: {r.old.text} -> {r.new.text} (verified)" for r in done.changed]
    summary = (f"loaded {path}: {len(done.changed)} changed, {len(done.unchanged)} "
               "unchanged")
    if done.skipped:
        summary += (f", {len(done.skipped)} skipped ({', '.join(done.skipped)}: never "
                    "loaded from a file)")
    return [*lines, summary]


def run_load(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.link.param_ops import load_params

    wanted = read_params(args.file)
    with stage_progress(ui) as progress, _vehicle(args, ui, change=True) as (link, t):
        done = load_params(link, wanted, path=str(args.file), timeouts=t, progress=progress)
    return _result(ui, args, _load_lines(args.file, done), {
        "file": str(args.file),
        "changed": [{"name": r.name, "old": r.old.value, "new": r.new.value}
                    for r in done.changed],
        "unchanged": len(done.unchanged), "skipped": list(done.skipped)})
