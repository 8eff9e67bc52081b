"""Pick the reader or writer for a mission file by its name (or, reading, by its content)."""

from __future__ import annotations

import dataclasses
import logging
import os
from dataclasses import dataclass
from pathlib import Path

from gcs_planner.errors import InputError
from gcs_planner.mission.complex_items import ComplexItem
from gcs_planner.mission.geojson import EXPORT_ONLY, save_geojson
from gcs_planner.mission.model import Firmware, Mission
from gcs_planner.mission.plan import load_plan, save_plan
from gcs_planner.mission.waypoints import load_waypoints, save_waypoints
from gcs_planner.terrain.dem import HeightSource

__all__ = ["READ_SUFFIXES", "WRITE_SUFFIXES", "Loaded", "load_mission", "read_mission",
           "save_mission"]

logger = logging.getLogger(__name__)

_WAYPOINTS = (".waypoints", ".txt", ".mission")
_GEOJSON = (".geojson",)  # export only: see mission.geojson
READ_SUFFIXES = (*_WAYPOINTS, ".plan")
WRITE_SUFFIXES = (*READ_SUFFIXES, *_GEOJSON)


def _is_plan(path: Path) -> bool:
    suffix = path.suffix.lower()
    if suffix == ".plan":
        return True
    if suffix == ".waypoints":
        return False
    try:  # .txt and .mission: MAVProxy's QGC WPL text, or a QGC .mission (JSON)
        with path.open("rb") as handle:
            head = handle.read(64).lstrip(b"\xef\xbb\xbf \t\r\n")
    except OSError as err:
        raise InputError(f"cannot read: {err.strerror}", path=str(path)) from None
    return head.startswith(b"{")


@dataclass(frozen=True, slots=True)
class Loaded:
    """A mission file as read: the mission, what the reader forgave (``notes``: one line
    each, naming the file and its lines), and a .plan's ComplexItems (kept for the .plan
    round trip and ``--json``)."""

    mission: Mission
    notes: tuple[str, ...] = ()
    complex_items: tuple[ComplexItem, ...] = ()


def read_mission(path: str | os.PathLike[str], *, firmware: Firmware | None = None) -> Loaded:
    """Read a .waypoints or .plan file (any other name is read as a .plan if it holds JSON),
    with its notes and complex items (``Loaded``).

    GeoJSON, by suffix or by content, is refused: it is export-only (``geojson.EXPORT_ONLY``).

    ``firmware`` sets the profile: a .waypoints file does not record one (default
    ArduPilot, whose convention the format follows); for a .plan it overrides firmwareType.
    """
    p = Path(path)
    if p.suffix.lower() in _GEOJSON:
        raise InputError(EXPORT_ONLY, path=str(p))
    if _is_plan(p):
        found: list[ComplexItem] = []
        mission = load_plan(p, complex_out=found)
        if firmware is not None and firmware != mission.firmware:
            mission = dataclasses.replace(mission, firmware=firmware)
        return Loaded(mission, (), tuple(found))
    notes: list[str] = []
    mission = load_waypoints(p, firmware=Firmware.ARDUPILOT if firmware is None else firmware,
                             notes=notes)
    return Loaded(mission, tuple(notes))


def load_mission(path: str | os.PathLike[str], *, firmware: Firmware | None = None) -> Mission:
    """The mission of ``read_mission``; its notes go to the log as warnings (the CLI shows
    them), for callers that only want the items (upload, backups, the map)."""
    loaded = read_mission(path, firmware=firmware)
    for note in loaded.notes:
        logger.warning("%s", note)
    return loaded.mission


def save_mission(mission: Mission, path: str | os.PathLike[str], *,
                 terrain: HeightSource | None = None,
                 complex_items: tuple[ComplexItem, ...] = ()) -> None:
    """Write ``mission`` atomically in the format its suffix names (GeoJSON uses ``terrain``
    for AGL; a .plan keeps ``complex_items`` as ComplexItems, other formats hold their
    items only). Raises InputError for an unknown suffix.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".plan":
        save_plan(mission, p, complex_items)
    elif suffix in _WAYPOINTS:
        save_waypoints(mission, p)
    elif suffix in _GEOJSON:
        save_geojson(mission, p, terrain)
    else:
        raise InputError(f"unknown mission format {suffix or '(none)'!r}; expected one of "
                         f"{', '.join(WRITE_SUFFIXES)}", path=str(p))
