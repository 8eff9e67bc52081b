"""The vehicle's parameters: read, change (verified), list, save to and load from MAVProxy
``.parm`` and Mission Planner ``.param`` files, through the one connection path."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

from gcs_planner.app.vehicle import Connection, VehicleFn, gated, open_vehicle
from gcs_planner.link.param_ops import (
    LoadReport,
    fetch_params,
    get_param,
    load_params,
    param_timeouts,
    set_param,
)
from gcs_planner.param_files import (
    SUFFIXES,
    file_format,
    parse_value,
    read_params,
    save_params,
    valid_name,
)
from gcs_planner.preflight import Action

if TYPE_CHECKING:
    from gcs_planner.link import Timeouts, VehicleLink

__all__ = ["param_session", "refuse_change_if_armed", "get_param", "set_param",
           "fetch_params", "load_params", "LoadReport", "SUFFIXES", "file_format",
           "parse_value", "read_params", "save_params", "valid_name"]


def refuse_change_if_armed(link: VehicleLink, *, force: bool) -> None:
    """The pre-flight gate for ``param set`` and ``param load``: refused (exit 2, nothing
    sent) while the vehicle is armed or flying, as retuning a flying vehicle is rarely
    meant, or when our GCS id is taken; ``force`` judges it as a mode change is judged
    (armed only warns)."""
    gated(link, Action.MODE if force else Action.PARAM_SET)


@contextmanager
def param_session(connection: Connection, *, tries: int, on_vehicle: VehicleFn | None = None,
                  change: bool = False, force: bool = False
                  ) -> Iterator[tuple[VehicleLink, Timeouts]]:
    """The open link and the parameter timeouts (each request sent up to ``tries`` times);
    with ``change``, after ``refuse_change_if_armed``."""
    with open_vehicle(connection, on_vehicle=on_vehicle) as link:
        if change:
            refuse_change_if_armed(link, force=force)
        yield link, param_timeouts(connection.transfer_s, tries=tries)
