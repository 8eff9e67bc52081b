"""A whole mission: vehicle-neutral items, the planned home and the target firmware."""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs_planner.airspace.model import Zone
from gcs_planner.mavlink_ids import Firmware  # MAV_AUTOPILOT, shared with vehicles/
from gcs_planner.mission.commands import DO_JUMP
from gcs_planner.mission.fence import RallyPoint
from gcs_planner.mission.items import ItemValueError, MissionItem, e7_to_deg, lat_to_e7, lon_to_e7

__all__ = ["Firmware", "Home", "Mission"]


@dataclass(frozen=True, slots=True)
class Home:
    """Planned home (launch) position: degE7 lat/lon and metres AMSL."""

    lat_e7: int
    lon_e7: int
    alt_amsl_m: float

    def __post_init__(self) -> None:
        for name, limit in (("lat_e7", 900_000_000), ("lon_e7", 1_800_000_000)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or abs(value) > limit:
                raise ItemValueError("home", f"home {name} must be an integer within "
                                     f"+-{limit}, got {value!r}")
        if not math.isfinite(self.alt_amsl_m):
            raise ItemValueError("home", f"home altitude must be finite, got {self.alt_amsl_m}")
        object.__setattr__(self, "alt_amsl_m", float(self.alt_amsl_m))

    @classmethod
    def from_deg(cls, lat_deg: float, lon_deg: float, alt_amsl_m: float) -> Home:
        """From float degrees (rounded to degE7) and metres AMSL."""
        return cls(lat_to_e7(lat_deg, "home latitude"), lon_to_e7(lon_deg, "home longitude"),
                   alt_amsl_m)

    @property
    def lat_deg(self) -> float:
        return e7_to_deg(self.lat_e7)

    @property
    def lon_deg(self) -> float:
        return e7_to_deg(self.lon_e7)

    @property
    def unknown(self) -> bool:
        """0/0/0 is how files and ArduPilot say "home not set"."""
        return self.lat_e7 == 0 and self.lon_e7 == 0 and self.alt_amsl_m == 0.0


@dataclass(frozen=True, slots=True)
class Mission:
    """Vehicle-neutral items (``seq`` == index, no home item) plus home and firmware.

    DO_JUMP targets (param1) are neutral indices; ``wire.to_vehicle_items`` adds the
    ArduPilot home item and shifts them. ``home`` None means unknown (a 0/0/0 Home is
    normalized to None so files round-trip exactly). Speeds feed the .plan header.
    ``takeoff_heading_deg`` is where a plane's NAV_TAKEOFF climbs out (degrees from north;
    None: towards its first waypoint); no file format carries it. ``fence`` and ``rally``:
    the geofence zones and rally points that travel with the mission (a .plan's geoFence and
    rallyPoints; the vehicle keeps them as lists of their own, ``mission.fence``).
    """

    items: tuple[MissionItem, ...]
    home: Home | None = None
    firmware: Firmware = Firmware.ARDUPILOT
    vehicle_type: int = 2  # MAV_TYPE_QUADROTOR
    cruise_speed_m_s: float = 15.0
    hover_speed_m_s: float = 5.0
    takeoff_heading_deg: float | None = None
    fence: tuple[Zone, ...] = ()
    rally: tuple[RallyPoint, ...] = ()

    def __post_init__(self) -> None:
        items = tuple(self.items)
        object.__setattr__(self, "items", items)
        object.__setattr__(self, "fence", tuple(self.fence))
        object.__setattr__(self, "rally", tuple(self.rally))
        object.__setattr__(self, "firmware", Firmware(self.firmware))
        if self.home is not None and self.home.unknown:
            object.__setattr__(self, "home", None)
        for speed_name in ("cruise_speed_m_s", "hover_speed_m_s"):
            speed = getattr(self, speed_name)
            if not (math.isfinite(speed) and speed > 0):
                raise ItemValueError(speed_name, f"{speed_name} must be > 0, got {speed}")
        if not 0 <= self.vehicle_type <= 255:
            raise ItemValueError("vehicle_type", f"vehicle_type {self.vehicle_type} not a MAV_TYPE")
        for index, item in enumerate(items):
            _check_item(item, index, len(items))

    @property
    def positional_items(self) -> tuple[MissionItem, ...]:
        """Items that carry a position."""
        return tuple(item for item in self.items if item.positional)


def _check_item(item: MissionItem, index: int, count: int) -> None:
    if item.seq != index:
        raise ItemValueError("seq", f"seq {item.seq} at position {index}; seq must equal the "
                             "index", index=index)
    if item.mission_type != 0:
        raise ItemValueError("mission_type", "a mission holds mission_type 0 only, got "
                             f"{item.mission_type}", index=index)
    if item.command == DO_JUMP:
        target = item.param1
        if not (target.is_integer() and 0 <= target < count):
            raise ItemValueError("param1", f"DO_JUMP target {target:g} is not an item of the "
                                 f"mission (0..{count - 1})", index=index)
