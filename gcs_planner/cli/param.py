"""``param get/set/show/save/load``: read and change the vehicle's parameters."""

from __future__ import annotations

import argparse
import fnmatch
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_planner.cli.args import int_at_least
from gcs_planner.cli.link import connect_args, connected, connection
from gcs_planner.cli.ui import Ui, stage_progress

if TYPE_CHECKING:  # rich and the app load when a command runs
    from rich.table import Table

    from gcs_planner.app import LoadReport, ParamValue, Timeouts, VehicleLink

__all__ = ["register", "params_table"]

_WRITERS = {"parm": "MAVProxy", "param": "Mission Planner"}


def _param_name(text: str) -> str:
    """A parameter name, upper-cased as MAVProxy's ``param set`` does (vehicles' are)."""
    from gcs_planner.app.params import valid_name

    if not valid_name(text):
        raise argparse.ArgumentTypeError(
            f"not a parameter name (letters, digits and _, at most 16): {text!r}")
    return text.upper()


def _number(text: str) -> int | float:
    from gcs_planner.app.params import parse_value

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
        connect_args(sub)
        sub.add_argument("--tries", type=int_at_least(1, 20), default=3, metavar="N",
                         help="send each request up to N times, a second apart (default 3)")
        sub.set_defaults(func=func)
    for sub in (change, load):
        sub.add_argument("--force", action="store_true",
                         help="change parameters even while the vehicle is armed")


@contextmanager
def _vehicle(args: argparse.Namespace, ui: Ui, *, change: bool = False
             ) -> Iterator[tuple[VehicleLink, Timeouts]]:
    """The link (``cli.link.connection``: every connecting flag) and the parameter
    timeouts; with ``change``, after the pre-flight gate (``params.refuse_change_if_armed``:
    refused while armed or flying unless ``--force``)."""
    from gcs_planner.app.params import param_session

    with param_session(connection(args), tries=args.tries, on_vehicle=connected(ui),
                       change=change, force=getattr(args, "force", False)) as session:
        yield session


def _result(ui: Ui, args: argparse.Namespace, lines: Sequence[str], data: dict[str, Any]
            ) -> int:
    if args.json:
        from gcs_planner.app.serialize import param_json

        ui.print_json(param_json(args.action, data))
    else:
        for line in lines:
            ui.out.print(line, markup=False, soft_wrap=True)
    return 0


def run_get(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.params import get_param
    from gcs_planner.app.serialize import param_entry

    with _vehicle(args, ui) as (link, t):
        got = get_param(link, args.name, timeouts=t)
    return _result(ui, args, [f"{got.name} = {got.text} ({got.type_name})"], param_entry(got))


def run_set(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.params import set_param
    from gcs_planner.app.serialize import param_set_json

    with _vehicle(args, ui, change=True) as (link, t):
        done = set_param(link, args.name, args.value, timeouts=t)
    new = done.new
    if isinstance(new.value, int) and new.value != args.value:  # C-cast beyond 2**24
        ui.warn(f"{new.name}: {args.value} travels as the float32 {new.text} "
                f"(ArduPilot's C-cast encoding of {new.type_name})")
    return _result(ui, args, [f"{new.name}: {done.old.text} -> {new.text} (verified)"],
                   param_set_json(done, args.value))


def params_table(shown: Sequence[ParamValue], total: int) -> Table:
    """The parameters ``shown`` (sorted by the caller) with the vehicle's ``total``."""
    from rich.table import Table

    table = Table(caption=f"{len(shown)} of {total} parameters")
    table.add_column("Name")
    table.add_column("Value", justify="right")
    table.add_column("Type")
    for p in shown:
        table.add_row(p.name, p.text, p.type_name)
    return table


def run_show(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.params import fetch_params
    from gcs_planner.app.serialize import param_show_json

    with stage_progress(ui) as progress, _vehicle(args, ui) as (link, t):
        values = fetch_params(link, timeouts=t, progress=progress)
    pattern = args.pattern.upper()
    shown = sorted((p for p in values if fnmatch.fnmatchcase(p.name.upper(), pattern)),
                   key=lambda p: p.name)
    if args.json:
        return _result(ui, args, [], param_show_json(args.pattern, len(values), shown))
    ui.out.print(params_table(shown, len(values)))
    return 0


def run_save(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.outputs import check_outputs
    from gcs_planner.app.params import SUFFIXES, fetch_params, file_format, save_params
    from gcs_planner.app.serialize import param_save_json

    fmt = file_format(args.file, field="file")
    check_outputs({"FILE": args.file}, suffixes={"FILE": tuple(SUFFIXES)})
    with stage_progress(ui) as progress, _vehicle(args, ui) as (link, t):
        values = fetch_params(link, timeouts=t, progress=progress)
    save_params(args.file, {p.name: p.value for p in values})
    return _result(ui, args, [f"saved {len(values)} parameters to {args.file} "
                              f"({_WRITERS[fmt]} {args.file.suffix})"],
                   param_save_json(args.file, fmt, len(values)))


def _load_lines(path: Path, done: LoadReport) -> list[str]:
    lines = [f"{r.name}: {r.old.text} -> {r.new.text} (verified)" for r in done.changed]
    summary = (f"loaded {path}: {len(done.changed)} changed, {len(done.unchanged)} "
               "unchanged")
    if done.skipped:
        summary += (f", {len(done.skipped)} skipped ({', '.join(done.skipped)}: never "
                    "loaded from a file)")
    return [*lines, summary]


def run_load(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.params import load_params, read_params
    from gcs_planner.app.serialize import param_load_json

    wanted = read_params(args.file)
    with stage_progress(ui) as progress, _vehicle(args, ui, change=True) as (link, t):
        done = load_params(link, wanted, path=str(args.file), timeouts=t, progress=progress)
    return _result(ui, args, _load_lines(args.file, done), param_load_json(args.file, done))
