"""The ``--json`` schemas of mission files: ``show``, ``check``, ``convert``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

from gcs_planner.app.serialize.plan import zones_json
from gcs_planner.app.serialize.text import JsonObject

if TYPE_CHECKING:
    from gcs_planner.app.files import CheckResult, Converted, MissionView

__all__ = ["show_json", "check_json", "convert_json"]


def _num(value: float) -> float | None:
    return None if math.isnan(value) else value


def show_json(path: Path, view: MissionView) -> JsonObject:
    """``show``: ``file``, ``firmware``, ``home`` (``lat_deg``, ``lon_deg``, ``alt_amsl_m``
    or null), ``items`` numbered by wire ``seq`` (``command``, ``command_name``, ``frame``,
    ``params``, ``lat_deg``/``lon_deg`` (null unless positional), ``z``, ``alt_amsl_m``,
    ``agl_m``, ``leg_min_clearance_m``: null if unknown), the firmware's ``warnings`` and
    ``zones`` (``zones_json``; [] without zones or a DEM)."""
    from gcs_planner.mission.commands import command_name
    from gcs_planner.mission.wire import mission_warnings

    home = view.mission.home
    items = [{
        "seq": v.wire_seq, "command": v.item.command,
        "command_name": command_name(v.item.command), "frame": v.item.frame,
        "params": [_num(p) for p in v.item.params],
        "lat_deg": v.item.lat_deg if v.item.positional else None,
        "lon_deg": v.item.lon_deg if v.item.positional else None,
        "z": v.item.z, "alt_amsl_m": _num(v.alt_amsl_m), "agl_m": _num(v.agl_m),
        "leg_min_clearance_m": None if v.leg_min_clearance_m is None
        else _num(v.leg_min_clearance_m)} for v in view.items]
    return {"file": str(path), "firmware": view.mission.firmware.name,
            "home": None if home is None else {"lat_deg": home.lat_deg, "lon_deg": home.lon_deg,
                                               "alt_amsl_m": home.alt_amsl_m},
            "items": items, "warnings": list(mission_warnings(view.mission)),
            "zones": zones_json(view.zones)}


def check_json(path: Path, result: CheckResult) -> JsonObject:
    """``check``: ``file`` and the verdict (``Verdict.to_json``): ``verdict``
    (``safe``/``unsafe``/``no legs``), ``feasible``, ``reason``, ``required_clearance_m``
    (``clearance_m`` plus ``vertical_error_m``), ``min_clearance_m``, ``lowest_leg``,
    ``legs`` (``LegReport.to_json``: ``leg``, ``from_seq``/``to_seq`` wire, ``kind``,
    ``min_clearance_m`` at ``at_lat``/``at_lon``/``at_fraction``, ``max_agl_m``,
    ``length_m``, ``terminal`` (takeoff/landing), ``jump`` (a DO_JUMP's leg back),
    ``status``, ...; null where unknown) and the ``offending_legs``; with zones (``check
    --zones``, or a .plan's geoFence) ``zones`` (``zones_json``), a leg closer than the
    margin making the verdict unsafe with that ``reason``."""
    doc = {"file": str(path), **result.judged.to_json()}
    if result.zones:
        doc["zones"] = zones_json(result.zones)
        fault = result.zone_fault
        if fault is not None:
            doc.update(verdict="unsafe", feasible=False, reason=fault)
    return doc


def convert_json(source: Path, done: Converted) -> JsonObject:
    """``convert``: ``input``, ``output``, ``items`` (count) and ``firmware``."""
    return {"input": str(source), "output": str(done.output),
            "items": len(done.mission.items), "firmware": done.mission.firmware.name}
