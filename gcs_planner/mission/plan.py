"""QGroundControl ``.plan`` files (JSON, mission version 2): one writer, one reader (NOTES 3.2).

The geofence and rally points in them (``geoFence``, ``rallyPoints``) are ``plan_fence``'s.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

from gcs_planner.errors import InputError
from gcs_planner.fileio import write_text_atomic
from gcs_planner.mission.commands import DO_JUMP, canonical_frame, has_location
from gcs_planner.mission.geojson import EXPORT_ONLY as GEOJSON_EXPORT_ONLY
from gcs_planner.mission.items import (
    ItemValueError,
    MissionItem,
    lat_to_e7,
    lon_to_e7,
    sanitize_params,
    wire_float,
    wire_int32,
)
from gcs_planner.mission.model import Firmware, Home, Mission
from gcs_planner.mission.plan_fence import (
    PlanDoc,
    fence_to_dict,
    rally_to_dict,
    read_fence,
    read_rally,
)

__all__ = ["plan_to_dict", "dict_to_plan", "format_plan", "parse_plan", "save_plan",
           "load_plan"]

# MAV_FRAME -> QGC AltitudeMode (QGroundControlQmlGlobal.h): 1 Relative, 2 Absolute, 4 Terrain.
_ALT_MODE = {3: 1, 0: 2, 10: 4}
_FIRMWARE_TYPES = {int(f): f for f in Firmware}  # .plan firmwareType is MAV_AUTOPILOT
_GEOJSON_TYPES = ("FeatureCollection", "Feature")


def _json_num(value: float) -> float | None:
    return None if math.isnan(value) else value


def _item_dict(item: MissionItem) -> dict[str, Any]:
    params: list[Any] = [_json_num(p) for p in item.params]
    if item.command == DO_JUMP:
        params[0] = item.param1 + 1  # .plan jumps name the target's doJumpId
    if item.positional:
        params += [item.lat_deg, item.lon_deg, item.z]
    else:
        params += [item.x, item.y, item.z]
    out: dict[str, Any] = {"type": "SimpleItem", "doJumpId": item.seq + 1,
                           "command": item.command, "frame": item.frame,
                           "autoContinue": bool(item.autocontinue), "params": params}
    if item.positional and item.frame in _ALT_MODE:
        out.update(AltitudeMode=_ALT_MODE[item.frame], Altitude=item.z,
                   AMSLAltAboveTerrain=None)
    return out


def plan_to_dict(mission: Mission) -> dict[str, Any]:
    """The .plan JSON object: fileType Plan, version 1, mission version 2, SimpleItems only."""
    home = mission.home
    frames = {item.frame for item in mission.positional_items}
    plan_mode = _ALT_MODE.get(frames.pop(), 0) if len(frames) == 1 else 0  # 0 = Mixed
    return {
        "fileType": "Plan", "groundStation": "gcs-planner", "version": 1,
        "mission": {
            "version": 2, "firmwareType": int(mission.firmware),
            "vehicleType": mission.vehicle_type, "cruiseSpeed": mission.cruise_speed_m_s,
            "hoverSpeed": mission.hover_speed_m_s, "globalPlanAltitudeMode": plan_mode,
            "plannedHomePosition": ([home.lat_deg, home.lon_deg, home.alt_amsl_m] if home
                                    else [0.0, 0.0, 0.0]),
            "items": [_item_dict(item) for item in mission.items],
        },
        "geoFence": fence_to_dict(mission.fence),
        "rallyPoints": rally_to_dict(mission.rally),
    }


def format_plan(mission: Mission) -> str:
    """The .plan text; NaN is null and ``allow_nan=False`` catches any leak."""
    return json.dumps(plan_to_dict(mission), indent=2, allow_nan=False) + "\n"


def save_plan(mission: Mission, path: str | os.PathLike[str]) -> None:
    """Write ``mission`` as a .plan file atomically; InputError naming the file for what the
    format cannot hold (an AMSL rally point)."""
    try:
        text = format_plan(mission)
    except InputError as err:
        raise InputError(err.message, path=str(path), field=err.field) from None
    write_text_atomic(path, text)


def _header(doc: PlanDoc, data: Any) -> dict[str, Any]:
    if not isinstance(data, dict):
        raise doc.fail("$", "expected a JSON object")
    if "fileType" not in data and data.get("type") in _GEOJSON_TYPES:
        raise InputError(GEOJSON_EXPORT_ONLY, path=doc.where)
    if doc.get(data, "fileType", "", str) != "Plan":
        raise doc.fail("fileType", f"expected 'Plan', got {data['fileType']!r:.40}")
    if doc.get(data, "version", "", int) != 1:
        raise doc.fail("version", f"expected 1, got {data['version']!r}")
    mission = doc.get(data, "mission", "", dict)
    if doc.get(mission, "version", "mission", int) != 2:
        raise doc.fail("mission.version", f"expected 2, got {mission['version']!r}")
    return mission


def _home(doc: PlanDoc, mission: dict[str, Any]) -> Home:
    jpath = "mission.plannedHomePosition"
    raw = doc.get(mission, "plannedHomePosition", "mission", list)
    if len(raw) != 3:
        # No square brackets: rich, which prints the CLI's errors, reads "[lat, ...]" as markup.
        raise doc.fail(jpath, f"expected 3 values (latitude, longitude, altitude AMSL), got "
                       f"{len(raw)}")
    lat, lon, alt = (doc.number(v, f"{jpath}[{k}]", null_ok=k == 2) for k, v in enumerate(raw))
    checks = (lambda: lat_to_e7(lat), lambda: lon_to_e7(lon),
              lambda: wire_float("altitude", 0.0 if math.isnan(alt) else alt))
    values = []
    for k, check in enumerate(checks):
        try:
            values.append(check())
        except ItemValueError as err:
            raise doc.fail(f"{jpath}[{k}]", str(err)) from None
    lat_e7, lon_e7, alt = values
    return Home(int(lat_e7), int(lon_e7), alt)


_ITEM_FIELD = {"x": "params[4]", "y": "params[5]", "latitude": "params[4]",
               "longitude": "params[5]", "z": "params[6]", "param1": "params[0]",
               "param2": "params[1]", "param3": "params[2]", "param4": "params[3]",
               "autocontinue": "autoContinue"}


def _item(doc: PlanDoc, raw: Any, index: int, jump_ids: dict[int, int]) -> MissionItem:
    jpath = f"mission.items[{index}]"
    if not isinstance(raw, dict):
        raise doc.fail(jpath, "expected an object")
    kind = doc.get(raw, "type", jpath, str)
    if kind != "SimpleItem":
        raise doc.fail(f"{jpath}.type", f"{kind!r:.40} is not supported (SimpleItem only; "
                       "convert survey/corridor items to waypoints in QGC first)")
    command = doc.get(raw, "command", jpath, int)
    frame = canonical_frame(doc.get(raw, "frame", jpath, int))
    auto = int(doc.get(raw, "autoContinue", jpath, bool, True))
    params = doc.get(raw, "params", jpath, list)
    if len(params) != 7:
        raise doc.fail(f"{jpath}.params", f"expected 7 values, got {len(params)}")
    p = [doc.number(v, f"{jpath}.params[{k}]", null_ok=True) for k, v in enumerate(params)]
    if command == DO_JUMP:
        if p[0] not in jump_ids:
            raise doc.fail(f"{jpath}.params[0]", f"DO_JUMP target doJumpId {p[0]:g} not found")
        p[0] = float(jump_ids[int(p[0])])
    try:
        if has_location(command, frame):
            x, y, z = lat_to_e7(p[4]), lon_to_e7(p[5]), p[6]
        else:  # raw param5..7; null (NaN) cannot travel in MISSION_ITEM_INT's int32 x/y
            x, y = (0 if math.isnan(v) else wire_int32(name, v)
                    for name, v in (("x", p[4]), ("y", p[5])))
            z = 0.0 if math.isnan(p[6]) else p[6]
        return MissionItem(index, frame, command, 0, auto,
                           *sanitize_params(command, (p[0], p[1], p[2], p[3])), x, y, z)
    except ItemValueError as err:
        field = _ITEM_FIELD.get(err.field, err.field)
        raise doc.fail(f"{jpath}.{field}", str(err)) from None


def _jump_ids(doc: PlanDoc, items: list[Any]) -> dict[int, int]:
    ids: dict[int, int] = {}
    for index, raw in enumerate(items):
        jump_id = raw.get("doJumpId", index + 1) if isinstance(raw, dict) else index + 1
        if isinstance(jump_id, bool) or not isinstance(jump_id, int):
            raise doc.fail(f"mission.items[{index}].doJumpId", f"not an integer: {jump_id!r:.40}")
        ids.setdefault(jump_id, index)
    return ids


def dict_to_plan(data: Any, *, path: str = "<plan>") -> Mission:
    """A Mission from a parsed .plan object; raises InputError naming the JSON path.

    A .plan has no ``current`` flag (QGC sets it at upload), so items read back with 0;
    null params are NaN where the autopilot allows it, else 0.
    """
    doc = PlanDoc(path)
    mission = _header(doc, data)
    firmware_type = doc.get(mission, "firmwareType", "mission", int)
    if firmware_type not in _FIRMWARE_TYPES:
        raise doc.fail("mission.firmwareType", f"{firmware_type} is not 3 (ArduPilot), "
                       "12 (PX4) or 0 (generic)")
    home = _home(doc, mission)
    raw_items = doc.get(mission, "items", "mission", list)
    jump_ids = _jump_ids(doc, raw_items)
    items = tuple(_item(doc, raw, i, jump_ids) for i, raw in enumerate(raw_items))
    speeds = {}
    for key, name in (("cruiseSpeed", "cruise_speed_m_s"), ("hoverSpeed", "hover_speed_m_s")):
        speeds[name] = doc.number(doc.get(mission, key, "mission", (int, float), 15.0
                                          if key == "cruiseSpeed" else 5.0), f"mission.{key}")
    try:
        return Mission(items, home, _FIRMWARE_TYPES[firmware_type],
                       doc.get(mission, "vehicleType", "mission", int, 2), **speeds,
                       fence=read_fence(doc, data), rally=read_rally(doc, data))
    except ItemValueError as err:
        where = f"mission.items[{err.index}]" if err.index is not None else "mission"
        raise doc.fail(f"{where}.{_ITEM_FIELD.get(err.field, err.field)}", str(err)) from None


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not JSON (use null)")


def parse_plan(text: str, *, path: str = "<plan>") -> Mission:
    """A Mission from .plan text; invalid JSON and bad fields raise InputError."""
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as err:
        raise InputError(f"not valid JSON: {err.msg}", path=path, line=err.lineno) from None
    except RecursionError:
        raise InputError("not valid JSON: nested too deeply", path=path) from None
    except ValueError as err:
        raise InputError(f"not valid JSON: {err}", path=path) from None
    return dict_to_plan(data, path=path)


def load_plan(path: str | os.PathLike[str]) -> Mission:
    """Read a .plan file; see ``parse_plan``."""
    try:
        text = Path(path).read_bytes().decode("utf-8-sig")
    except OSError as err:
        raise InputError(f"cannot read: {err.strerror}", path=str(path)) from None
    except UnicodeDecodeError as err:
        raise InputError(f"not UTF-8 text (byte {err.start})", path=str(path)) from None
    return parse_plan(text, path=str(path))
