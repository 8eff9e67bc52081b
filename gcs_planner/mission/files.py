"""Pick the reader or writer for a mission file by its name (or, reading, by its content)."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

from gcs_planner.errors import InputError
from gcs_planner.mission.geojson import EXPORT_ONLY, save_geojson
from gcs_planner.mission.model import Firmware, Mission
from gcs_planner.mission.plan import load_plan, save_plan
from gcs_planner.mission.waypoints import load_waypoints, save_waypoints
from gcs_planner.terrain.dem import HeightSource

__all__ = ["READ_SUFFIXES", "WRITE_SUFFIXES", "load_mission", "save_mission"]

_WAYPOINTS = (".waypoints", ".txt", ".mission")
_GEOJSON = (".geojson",)  # export only: see mission.geojson
READ_SUFFIXES = (*_WAYPOINTS, ".plan")
WRITE_SUFFIXES = (*READ_SUFFIXES, *_GEOJSON)


def _is_plan(path: Path) -> bool:
    suffix = path.suffix.lower()
    if suffix == ".plan":
        return True
    if suffix in _WAYPOINTS:
        return False
    try:
        with path.open("rb") as handle:
            head = handle.read(64).lstrip(b"\xef\xbb\xbf \t\r\n")
    except OSError as err:
        raise InputError(f"cannot read: {err.strerror}", path=str(path)) from None
    return head.startswith(b"{")


def load_mission(path: str | os.PathLike[str], *, firmware: Firmware | None = None) -> Mission:
    """Read a .waypoints or .plan file (any other name is read as a .plan if it holds JSON).

    GeoJSON, by suffix or by content, is refused: it is export-only (``geojson.EXPORT_ONLY``).

    ``firmware`` sets the profile: a .waypoints file does not record one (default
    ArduPilot, whose convention the format follows); for a .plan it overrides firmwareType.
    """
    p = Path(path)
    if p.suffix.lower() in _GEOJSON:
        raise InputError(EXPORT_ONLY, path=str(p))
    if _is_plan(p):
        mission = load_plan(p)
        if firmware is not None and firmware != mission.firmware:
            mission = dataclasses.replace(mission, firmware=firmware)
        return mission
    return load_waypoints(p, firmware=Firmware.ARDUPILOT if firmware is None else firmware)


def save_mission(mission: Mission, path: str | os.PathLike[str], *,
                 terrain: HeightSource | None = None) -> None:
    """Write ``mission`` atomically in the format its suffix names (GeoJSON uses ``terrain``
    for AGL). Raises InputError for an unknown suffix.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".plan":
        save_plan(mission, p)
    elif suffix in _WAYPOINTS:
        save_waypoints(mission, p)
    elif suffix in _GEOJSON:
        save_geojson(mission, p, terrain)
    else:
        raise InputError(f"unknown mission format {suffix or '(none)'!r}; expected one of "
                         f"{', '.join(WRITE_SUFFIXES)}", path=str(p))
