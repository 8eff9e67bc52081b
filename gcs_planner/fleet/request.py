"""Fleet requests: several vehicles over one terrain, with the separation they must keep.

A fleet request is a mission request whose ``[route]`` is replaced by ``[[vehicles]]``::

    [fleet]        separation_m = 100 (horizontal), vertical_separation_m = 30,
                   time_margin_s = 10, time_margin_pct = 1 (how early or late each vehicle
                   may run against its schedule: seconds plus a share of its flight time),
                   max_delay_s = 600 (the longest departure hold), delay_step_s = 1
    [[vehicles]]   name (letters, digits, - and _; unique), start = {lat, lon, ...},
                   goal = {...}, and optionally firmware, speed_m_s, seed, connection
    [terrain], [constraints], [planner], [mission], [airspace], [[zones]]   shared by
                   every vehicle, as in a single request (every vehicle keeps to the
                   zones); a vehicle's firmware, speed_m_s and seed replace the shared
                   ``mission.firmware``, ``mission.speed_m_s`` and ``planner.seed``

Each vehicle becomes a whole ``MissionRequest`` named ``<fleet>-<vehicle>`` (its files go to
``out/<fleet>-<vehicle>.*``), checked by the single request's rules; its errors name the
vehicle's key (``vehicles[1].start.lat``). CLI overrides apply to every vehicle.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from gcs_planner.errors import InputError
from gcs_planner.request import MissionRequest, parse_request, read_toml
from gcs_planner.toml_keys import only_keys, typed_value

__all__ = ["FleetVehicle", "Separation", "FleetRequest", "is_fleet", "load_fleet",
           "parse_fleet", "load_any", "MAX_VEHICLES"]

MAX_VEHICLES = 32  # pairs grow with the square; a larger fleet wants a real traffic system
_NAME = re.compile(r"[A-Za-z0-9_-]{1,32}")
_VEHICLE_KEYS = ("name", "start", "goal", "firmware", "speed_m_s", "seed", "connection")
# vehicle key -> the shared request key it replaces
_SHARED_KEYS = {"start": "route.start", "goal": "route.goal", "firmware": "mission.firmware",
                "speed_m_s": "mission.speed_m_s", "seed": "planner.seed"}
_TOP_LEVEL = ("fleet", "vehicles", "terrain", "constraints", "planner", "mission", "airspace",
              "zones")


@dataclass(frozen=True, slots=True)
class Separation:
    """What every pair must keep and how the schedule may be shifted to keep it.

    At every instant both airborne (or one airborne over the other standing on the ground), a
    pair is at least ``horizontal_m`` apart horizontally or ``vertical_m`` apart vertically,
    even when each runs up to ``time_margin_s`` plus ``time_margin_pct`` % of its flight time
    early or late (``margin_s``). Departures are held on the ground by multiples of
    ``delay_step_s`` up to ``max_delay_s``.

    The default margin, 10 s + 1 % (25 s into a 25 min flight), bounds what ArduCopter SITL
    flew against the timing model (``bench/trajectory_timing.py``: 2.8 s at worst over a
    25 min flight at 10 m/s) several times over. It holds only for a speed the airframe can
    reach: SITL's tops out near 12 m/s, and a 15 m/s mission ran 42 s late.
    """

    horizontal_m: float = 100.0
    vertical_m: float = 30.0
    time_margin_s: float = 10.0
    time_margin_pct: float = 1.0
    max_delay_s: float = 600.0
    delay_step_s: float = 1.0

    def __post_init__(self) -> None:
        for f in fields(self):
            key, (low, high, open_low) = _SEPARATION_KEYS[f.name], _SEPARATION_RANGES[f.name]
            value = getattr(self, f.name)
            if not (math.isfinite(value) and (value > low if open_low else value >= low)
                    and value <= high):
                bound = f"> {low:g}" if open_low else f">= {low:g}"
                raise InputError(f"must be {bound} and <= {high:g}, got {value:g}", field=key)

    def margin_s(self, duration_s: float) -> float:
        """How early or late a vehicle whose flight takes ``duration_s`` may run."""
        return self.time_margin_s + self.time_margin_pct / 100.0 * duration_s


# Separation field -> request key, and (least, most, least excluded)
_SEPARATION_KEYS = {"horizontal_m": "fleet.separation_m",
                    "vertical_m": "fleet.vertical_separation_m",
                    "time_margin_s": "fleet.time_margin_s",
                    "time_margin_pct": "fleet.time_margin_pct", "max_delay_s": "fleet.max_delay_s",
                    "delay_step_s": "fleet.delay_step_s"}
_SEPARATION_RANGES = {"horizontal_m": (0.0, 10_000.0, True), "vertical_m": (0.0, 1_000.0, True),
                      "time_margin_s": (0.0, 600.0, False), "time_margin_pct": (0.0, 50.0, False),
                      "max_delay_s": (0.0, 7200.0, False),
                      "delay_step_s": (0.0, 60.0, True)}


@dataclass(frozen=True, slots=True)
class FleetVehicle:
    """One vehicle: its name, its whole request, and where to reach it (mavutil string)."""

    name: str
    request: MissionRequest
    connection: str | None = None


@dataclass(frozen=True, slots=True)
class FleetRequest:
    """A fleet request (see the module docstring); ``source`` is its TOML file."""

    name: str
    vehicles: tuple[FleetVehicle, ...]
    separation: Separation = Separation()
    source: Path | None = None

    def vehicle(self, name: str) -> FleetVehicle:
        for vehicle in self.vehicles:
            if vehicle.name == name:
                return vehicle
        raise InputError(f"no vehicle {name!r} in the fleet (it has "
                         f"{', '.join(v.name for v in self.vehicles)})", field="vehicles")


def is_fleet(data: Mapping[str, Any]) -> bool:
    """True for a decoded request that holds ``[[vehicles]]``."""
    return "vehicles" in data


def load_any(path: str | Path, overrides: Mapping[str, Any] | None = None
             ) -> MissionRequest | FleetRequest:
    """The request in ``path``: a fleet when it holds ``[[vehicles]]``, else a single one."""
    source = Path(path)
    data = read_toml(source)
    if is_fleet(data):
        return parse_fleet(data, source=source, overrides=overrides)
    return parse_request(data, source=source, overrides=overrides)


def load_fleet(path: str | Path, overrides: Mapping[str, Any] | None = None) -> FleetRequest:
    """Read and check a fleet request; ``overrides`` (dotted keys) apply to every vehicle."""
    source = Path(path)
    data = read_toml(source)
    if not is_fleet(data):
        raise InputError("not a fleet request: it has no [[vehicles]]", path=str(source),
                         field="vehicles")
    return parse_fleet(data, source=source, overrides=overrides)


def parse_fleet(data: Mapping[str, Any], *, source: Path | None = None,
                overrides: Mapping[str, Any] | None = None) -> FleetRequest:
    """Check a decoded fleet request and build it (see the module docstring)."""
    where = None if source is None else str(source)
    only_keys(data, _TOP_LEVEL, "", where)
    name = source.stem if source is not None else "fleet"
    separation = _separation(data.get("fleet", {}), where)
    vehicles = data["vehicles"]
    if not isinstance(vehicles, list) or not vehicles:
        raise InputError("must be one or more [[vehicles]] tables", path=where,
                         field="vehicles")
    if len(vehicles) > MAX_VEHICLES:
        raise InputError(f"at most {MAX_VEHICLES} vehicles, got {len(vehicles)}", path=where,
                         field="vehicles")
    shared = {k: v for k, v in data.items() if k not in ("fleet", "vehicles")}
    built: list[FleetVehicle] = []
    for index, table in enumerate(vehicles):
        vehicle = _vehicle(table, index, name, shared, source, overrides)
        if any(v.name == vehicle.name for v in built):
            raise InputError(f"the name {vehicle.name!r} is used twice", path=where,
                             field=f"vehicles[{index}].name")
        built.append(vehicle)
    return FleetRequest(name, tuple(built), separation, source)


def _separation(table: Any, where: str | None) -> Separation:
    if not isinstance(table, dict):
        raise InputError("must be a table", path=where, field="fleet")
    keys = {key.partition(".")[2]: field for field, key in _SEPARATION_KEYS.items()}
    only_keys(table, tuple(keys), "fleet", where)
    values = {keys[k]: typed_value(table, k, float, "fleet", where) for k in table}
    try:
        return Separation(**values)
    except InputError as err:
        raise InputError(err.message, path=where, field=err.field) from None


def _vehicle(table: Any, index: int, fleet: str, shared: Mapping[str, Any],
             source: Path | None, overrides: Mapping[str, Any] | None) -> FleetVehicle:
    """``vehicles[index]`` as a whole request: the shared tables with its own keys in."""
    where, prefix = (None if source is None else str(source)), f"vehicles[{index}]"
    if not isinstance(table, dict):
        raise InputError("must be a table", path=where, field=prefix)
    only_keys(table, _VEHICLE_KEYS, prefix, where)
    name = typed_value(table, "name", str, prefix, where)
    if name is None or not _NAME.fullmatch(name):
        raise InputError("needs a name of 1-32 letters, digits, '-' or '_' (it names the "
                         "vehicle's files)", path=where, field=f"{prefix}.name")
    connection = typed_value(table, "connection", str, prefix, where)
    data = {k: dict(v) if isinstance(v, dict) else v for k, v in shared.items()}
    for key, shared_key in _SHARED_KEYS.items():
        if key in table:
            section, _, inner = shared_key.partition(".")
            data.setdefault(section, {})
            if not isinstance(data[section], dict):
                raise InputError("must be a table", path=where, field=section)
            data[section][inner] = table[key]
    try:
        request = parse_request(data, source=source, overrides=overrides)
    except InputError as err:
        raise InputError(err.message, path=err.path,
                         field=_vehicle_field(err.field, prefix, table), line=err.line) from None
    return FleetVehicle(name, replace(request, name=f"{fleet}-{name}"), connection)


def _vehicle_field(field: str | None, prefix: str, table: Mapping[str, Any]) -> str | None:
    """A single request's key as the fleet request spells it: the vehicle's own key where
    the vehicle gave it, else the shared key."""
    if field is None:
        return prefix
    for key, shared_key in _SHARED_KEYS.items():
        if key in table and (field == shared_key or field.startswith(shared_key + ".")):
            return prefix + "." + key + field[len(shared_key):]
    if field == "route":
        return prefix
    return field

