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
from gcs_planner.mission.complex_items import ComplexItem, expand_complex, with_items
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


def _items_json(mission: Mission, complex_items: tuple[ComplexItem, ...]) -> list[Any]:
    """The items list: SimpleItems, with each of ``complex_items`` that still fits the
    mission written back as its ComplexItem (its ``Items`` from ours)."""
    simple = [_item_dict(item) for item in mission.items]
    out: list[Any] = []
    starts = {c.first: c for c in complex_items
              if c.count > 0 and c.first + c.count <= len(simple)}
    index = 0
    while index < len(simple):
        group = starts.get(index)
        if group is None:
            out.append(simple[index])
            index += 1
        else:
            out.append(with_items(group, simple[index:index + group.count]))
            index += group.count
    return out


def plan_to_dict(mission: Mission, complex_items: tuple[ComplexItem, ...] = ()
                 ) -> dict[str, Any]:
    """The .plan JSON object: fileType Plan, version 1, mission version 2; SimpleItems, and
    the ComplexItems a .plan we read held (``complex_items``), with their patterns."""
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
            "items": _items_json(mission, complex_items),
        },
        "geoFence": fence_to_dict(mission.fence),
        "rallyPoints": rally_to_dict(mission.rally),
    }


def format_plan(mission: Mission, complex_items: tuple[ComplexItem, ...] = ()) -> str:
    """The .plan text; NaN is null and ``allow_nan=False`` catches any leak."""
    return json.dumps(plan_to_dict(mission, complex_items), indent=2, allow_nan=False) + "\n"


def save_plan(mission: Mission, path: str | os.PathLike[str],
              complex_items: tuple[ComplexItem, ...] = ()) -> None:
    """Write ``mission`` as a .plan file atomically; InputError naming the file for what the
    format cannot hold (an AMSL rally point)."""
    try:
        text = format_plan(mission, complex_items)
    except InputError as err:
        raise InputError(err.message, path=str(path), field=err.field) from None
    write_text_atomic(path, text)


def _header(doc: PlanDoc, data: Any) -> dict[str, Any]:
    if not isinstance(data, dict):
        raise doc.fail("$", "expected a JSON object")
    if "fileType" not in data and data.get("type") in _GEOJSON_TYPES:
        raise InputError(GEOJSON_EXPORT_ONLY, path=doc.where)
    if "fileType" not in data and "items" in data and "plannedHomePosition" in data:
        return _legacy_mission(doc, data)  # a QGC .mission file, before .plan existed
    if doc.get(data, "fileType", "", str) != "Plan":
        raise doc.fail("fileType", f"expected 'Plan', got {data['fileType']!r:.40}")
    if doc.get(data, "version", "", int) != 1:
        raise doc.fail("version", f"expected 1, got {data['version']!r}")
    mission = doc.get(data, "mission", "", dict)
    if doc.get(mission, "version", "mission", int) != 2:
        raise doc.fail("mission.version", f"expected 2, got {mission['version']!r}")
    return mission


def _legacy_mission(doc: PlanDoc, data: dict[str, Any]) -> dict[str, Any]:
    """The mission object of a QGC ``.mission`` file (``MissionController``'s JSON V1/V2
    mission formats: the mission at the top; in V1 the home is a SimpleItem)."""
    version = doc.get(data, "version", "", int)
    if version not in (1, 2):
        raise doc.fail("version", f"expected a .mission file of version 1 or 2, got {version}")
    mission = dict(data)
    home = mission["plannedHomePosition"]
    if isinstance(home, dict):  # V1: {"coordinate": [lat, lon, alt], ...}
        mission["plannedHomePosition"] = doc.get(home, "coordinate",
                                                 "plannedHomePosition", list)
    mission.setdefault("firmwareType", int(Firmware.ARDUPILOT))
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


def _v3_item(doc: PlanDoc, raw: dict[str, Any], jpath: str) -> dict[str, Any]:
    """A SimpleItem in QGC's current form (params[7]) from the older ones
    (``MissionItem::_convertJsonV1ToV2`` and ``_convertJsonV2ToV3``): V1 has param1..param4
    keys and type "missionItem", V2 a 4-value params list and a coordinate."""
    item = dict(raw)
    if "params" not in item:
        item["params"] = [doc.get(raw, f"param{k}", jpath, (int, float)) for k in (1, 2, 3, 4)]
        if item.get("type") == "missionItem":
            item["type"] = "SimpleItem"
    if "coordinate" in item:
        coordinate = doc.get(raw, "coordinate", jpath, list)
        params = doc.get(item, "params", jpath, list)
        if len(coordinate) != 3 or len(params) != 4:
            raise doc.fail(f"{jpath}.coordinate", "expected 4 params and a coordinate of 3 "
                           f"values (latitude, longitude, altitude), got {len(params)} and "
                           f"{len(coordinate)}")
        item["params"] = [*params, *coordinate]
    return item


def _item(doc: PlanDoc, raw: Any, index: int, jump_ids: dict[int, int],
          jpath: str | None = None) -> MissionItem:
    jpath = jpath or f"mission.items[{index}]"
    if not isinstance(raw, dict):
        raise doc.fail(jpath, "expected an object")
    raw = _v3_item(doc, raw, jpath)
    kind = doc.get(raw, "type", jpath, str)
    if kind != "SimpleItem":
        raise doc.fail(f"{jpath}.type", f"{kind!r:.40} is not supported here (SimpleItem, "
                       "or a ComplexItem in the mission's items)")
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


def _jump_ids(doc: PlanDoc, items: list[tuple[Any, str]]) -> dict[int, int]:
    ids: dict[int, int] = {}
    for index, (raw, jpath) in enumerate(items):
        jump_id = raw.get("doJumpId", index + 1) if isinstance(raw, dict) else index + 1
        if isinstance(jump_id, bool) or not isinstance(jump_id, int):
            raise doc.fail(f"{jpath}.doJumpId", f"not an integer: {jump_id!r:.40}")
        ids.setdefault(jump_id, index)
    return ids


def _flatten(doc: PlanDoc, raw_items: list[Any], complex_out: list[ComplexItem] | None
             ) -> list[tuple[Any, str]]:
    """Every item the mission uploads with its JSON path: SimpleItems as they are, each
    ComplexItem as its expanded items (``complex_items``), recorded in ``complex_out``."""
    flat: list[tuple[Any, str]] = []
    for index, raw in enumerate(raw_items):
        jpath = f"mission.items[{index}]"
        if isinstance(raw, dict) and raw.get("type") == "ComplexItem":
            inner = expand_complex(raw, jpath, doc.where)
            if complex_out is not None:
                complex_out.append(ComplexItem(str(raw.get("complexItemType")), len(flat),
                                               len(inner), raw))
            flat.extend(inner)
        else:
            flat.append((raw, jpath))
    return flat


def dict_to_plan(data: Any, *, path: str = "<plan>",
                 complex_out: list[ComplexItem] | None = None) -> Mission:
    """A Mission from a parsed .plan object; raises InputError naming the JSON path.

    A .plan has no ``current`` flag (QGC sets it at upload), so items read back with 0;
    null params are NaN where the autopilot allows it, else 0. Survey and corridor-scan
    ComplexItems become the items QGC uploads (``complex_items``), each recorded in
    ``complex_out``; SimpleItems of QGC's older formats (V1, V2) are read too.
    """
    doc = PlanDoc(path)
    mission = _header(doc, data)
    firmware_type = doc.get(mission, "firmwareType", "mission", int)
    if firmware_type not in _FIRMWARE_TYPES:
        raise doc.fail("mission.firmwareType", f"{firmware_type} is not 3 (ArduPilot), "
                       "12 (PX4) or 0 (generic)")
    home = _home(doc, mission)
    flat = _flatten(doc, doc.get(mission, "items", "mission", list), complex_out)
    jump_ids = _jump_ids(doc, flat)
    items = tuple(_item(doc, raw, i, jump_ids, jpath) for i, (raw, jpath) in enumerate(flat))
    speeds = {}
    for key, name in (("cruiseSpeed", "cruise_speed_m_s"), ("hoverSpeed", "hover_speed_m_s")):
        speeds[name] = doc.number(doc.get(mission, key, "mission", (int, float), 15.0
                                          if key == "cruiseSpeed" else 5.0), f"mission.{key}")
    try:
        return Mission(items, home, _FIRMWARE_TYPES[firmware_type],
                       doc.get(mission, "vehicleType", "mission", int, 2), **speeds,
                       fence=read_fence(doc, data), rally=read_rally(doc, data))
    except ItemValueError as err:
        where = flat[err.index][1] if err.index is not None else "mission"
        raise doc.fail(f"{where}.{_ITEM_FIELD.get(err.field, err.field)}", str(err)) from None


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not JSON (use null)")


def parse_plan(text: str, *, path: str = "<plan>",
               complex_out: list[ComplexItem] | None = None) -> Mission:
    """A Mission from .plan text; invalid JSON and bad fields raise InputError."""
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as err:
        raise InputError(f"not valid JSON: {err.msg}", path=path, line=err.lineno) from None
    except RecursionError:
        raise InputError("not valid JSON: nested too deeply", path=path) from None
    except ValueError as err:
        raise InputError(f"not valid JSON: {err}", path=path) from None
    return dict_to_plan(data, path=path, complex_out=complex_out)


def load_plan(path: str | os.PathLike[str], *,
              complex_out: list[ComplexItem] | None = None) -> Mission:
    """Read a .plan file; see ``parse_plan``."""
    try:
        text = Path(path).read_bytes().decode("utf-8-sig")
    except OSError as err:
        raise InputError(f"cannot read: {err.strerror}", path=str(path)) from None
    except UnicodeDecodeError as err:
        raise InputError(f"not UTF-8 text (byte {err.start})", path=str(path)) from None
    return parse_plan(text, path=str(path), complex_out=complex_out)
