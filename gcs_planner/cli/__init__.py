"""The ``gcs-planner`` console script: parse, call the library, render. No planning logic here.

Each command group lives in its own module under ``gcs_planner.cli`` and exposes
``register(subparsers)``; the handlers it installs take ``(args, ui)`` and return an exit code.
Exit codes come from this one place: 0 success, 1 failed operation, 2 bad input, 130 Ctrl-C
(143 SIGTERM, handled as Ctrl-C: ``console.sigterm_as_interrupt``).
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence
from typing import NoReturn

from gcs_planner import __version__
from gcs_planner.cli import (
    backups,
    bench,
    fence,
    key,
    link,
    map,
    mission,
    param,
    plan,
    plot,
    signing,
    sim,
    terrain,
    vehicle,
)
from gcs_planner.cli.ui import Ui
from gcs_planner.console import interrupt_code, sigterm_as_interrupt
from gcs_planner.errors import GcsPlannerError, InputError, Interrupted

__all__ = ["main", "build_parser"]

# One line per command group; each module registers its own subcommands.
COMMAND_MODULES: tuple = (plan, bench, terrain, mission, link, vehicle, sim, plot, backups,
                          param, fence, map, key, signing)

DESCRIPTION = ("Plan safe 3D UAV paths over terrain with the chaotic gravitational search "
               "algorithm, and turn them into MAVLink missions.")

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2  # interrupted: console.interrupt_code()


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage dump), still exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser, with every command group registered."""
    parser = _Parser(prog="gcs-planner", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress bars")
    parser.add_argument("--debug", action="store_true", help="show tracebacks and debug logs")
    subparsers = parser.add_subparsers(
        dest="command", metavar="COMMAND", parser_class=_Parser, required=True
    )
    for module in COMMAND_MODULES:
        module.register(subparsers)
    _add_global_flags(parser, top=True)
    return parser


def _add_global_flags(parser: argparse.ArgumentParser, *, top: bool = False) -> None:
    """``--quiet`` and ``--debug`` work after any subcommand too (``plan x.toml -q``)."""
    if not top:
        # SUPPRESS: a subcommand sets the flag only when given, so the global value stands
        parser.add_argument("--quiet", "-q", action="store_true", default=argparse.SUPPRESS,
                            help="no progress bars")
        parser.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                            help="show tracebacks and debug logs")
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                _add_global_flags(sub)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (the console script exits with it)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.debug else logging.WARNING)
    ui = Ui(quiet=args.quiet)
    with sigterm_as_interrupt():
        return _run(args, ui)


def _run(args: argparse.Namespace, ui: Ui) -> int:
    try:
        return int(args.func(args, ui))
    except Interrupted as err:
        return _fail(ui, err, interrupt_code(), args.debug)
    except InputError as err:
        return _fail(ui, err, EXIT_BAD_INPUT, args.debug)
    except GcsPlannerError as err:  # OperationError: a failed operation, an unsafe check
        return _fail(ui, err, EXIT_FAILED, args.debug)
    except KeyboardInterrupt:
        return _interrupted(ui)
    except SystemError as err:  # Ctrl-C inside a compiled kernel surfaces as SystemError
        if not _caused_by_interrupt(err):
            raise
        return _interrupted(ui)


def _interrupted(ui: Ui) -> int:
    """Ctrl-C before any vehicle or file was touched (those raise ``Interrupted`` saying
    what they left): every write is atomic, so files are as they were."""
    ui.error("interrupted: no file was changed and nothing was sent")
    return interrupt_code()


def _caused_by_interrupt(err: BaseException) -> bool:
    seen: BaseException | None = err
    while seen is not None:
        if isinstance(seen, KeyboardInterrupt):
            return True
        seen = seen.__cause__ or seen.__context__
    return False


def _fail(ui: Ui, err: GcsPlannerError, code: int, debug: bool) -> int:
    if debug:
        ui.err.print_exception()
    ui.error(str(err))
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
