"""What a flight is made of: positions, the log, the watch's options, distances and hold times."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Literal, get_args

from gcs_planner.link.mav import Message
from gcs_planner.mission.commands import (
    NAV_LAND,
    NAV_LOITER_UNLIM,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_VTOL_LAND,
    NAV_VTOL_TAKEOFF,
    NAV_WAYPOINT,
)
from gcs_planner.mission.items import MissionItem
from gcs_planner.terrain.dem import Terrain, flat_distance_m

__all__ = ["Position", "FlightLog", "OnAlarm", "WatchOptions", "position_of", "horizontal_m",
           "hold_s", "positional", "LANDS", "TAKEOFFS", "NAV_LAST"]

OnAlarm = Literal["rtl", "loiter", "none"]
LANDS = frozenset({NAV_LAND, NAV_VTOL_LAND, NAV_RETURN_TO_LAUNCH})
TAKEOFFS = frozenset({NAV_TAKEOFF, NAV_VTOL_TAKEOFF})
NAV_LAST = 95  # MAV_CMD_NAV_LAST: commands up to it are navigation items
_LOITER_TIME, _LOITER_TURNS, _NAV_DELAY = 19, 18, 93
_OPEN_ENDED = frozenset({NAV_LOITER_UNLIM, _LOITER_TURNS, 92, 94})  # + GUIDED_ENABLE, PAYLOAD


@dataclass(frozen=True, slots=True)
class Position:
    """A GLOBAL_POSITION_INT: time since boot (s), degrees, metres AMSL, metres above our
    DEM there (NaN without a DEM or off it), and when we received it on the link's clock
    (``received_s``; NaN unknown): one clock for several vehicles, whose boot times differ."""

    t_s: float
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    agl_m: float = math.nan
    received_s: float = math.nan


@dataclass(frozen=True, slots=True)
class FlightLog:
    """What a flight reported: reached seqs in order (duplicates removed), positions, whether
    it ended on the ground and disarmed (a LAND or RTL), the lowest AGL seen en route
    (between the first waypoint reached and the last, over our DEM; NaN if unknown), the
    vehicle's STATUSTEXTs, and the item the flight started from (``started_from``: the
    wire seq of the first mission item, or the ``start_item`` made current; None unknown)."""

    reached: tuple[int, ...]
    positions: tuple[Position, ...]
    landed: bool = False
    min_agl_m: float = math.nan
    texts: tuple[str, ...] = ()
    started_from: int | None = None


@dataclass(frozen=True, slots=True)
class WatchOptions:
    """What the flight watch allows, in seconds and metres (see ``fly_mission``).

    ``timeout_s`` for the whole mission, ``link_loss_s`` without a HEARTBEAT,
    ``land_timeout_s`` from the last item to the disarm of a final landing; ``stall_s``
    without progress (plus the hold time of the item flown); ``ground_contact_m`` (AGL over
    our DEM below which a vehicle en route touches the ground); ``required_clearance_m`` less
    ``alarm_margin_m`` the lowest AGL allowed between the first waypoint reached and the
    last (None: not watched); ``on_alarm`` the mode commanded on an alarm, ``verify_s`` the
    wait for the HEARTBEAT that shows it, ``command_retry_s`` between re-sent commands.
    """

    timeout_s: float
    link_loss_s: float = 5.0
    land_timeout_s: float = 120.0
    stall_s: float = 30.0
    ground_contact_m: float = 2.0
    alarm_margin_m: float = 10.0
    required_clearance_m: float | None = None
    on_alarm: OnAlarm = "loiter"
    verify_s: float = 3.0
    command_retry_s: float = 1.0

    def __post_init__(self) -> None:
        if self.on_alarm not in get_args(OnAlarm):
            raise ValueError(f"on_alarm must be one of {', '.join(get_args(OnAlarm))}, got "
                             f"{self.on_alarm!r}")
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "on_alarm" or (value is None and f.name == "required_clearance_m"):
                continue
            if isinstance(value, bool) or not isinstance(value, int | float) or not (
                    math.isfinite(value) and value >= 0):
                raise ValueError(f"{f.name} must be a finite number >= 0, got {value!r}")
            if f.name.endswith("_s") and value <= 0:
                raise ValueError(f"{f.name} must be a number of seconds > 0, got {value!r}")



def position_of(msg: Message, terrain: Terrain | None, received_s: float = math.nan
                ) -> Position:
    """A GLOBAL_POSITION_INT as a Position, with its AGL over ``terrain``."""
    lat, lon, alt = msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000
    agl = math.nan if terrain is None else alt - terrain.height_at(lat, lon)
    return Position(msg.time_boot_ms / 1000, lat, lon, alt, agl, received_s)


def horizontal_m(p: Position, item: MissionItem) -> float:
    """Ground distance from position ``p`` to a positional item (local flat frame)."""
    return flat_distance_m(p.lat_deg, p.lon_deg, item.lat_deg, item.lon_deg)


def hold_s(item: MissionItem | None) -> float:
    """How long the vehicle may stay put on ``item`` without stalling: a waypoint's or a
    LOITER_TIME's param1 (seconds), a NAV_DELAY's seconds; unlimited for the loiters that end
    when the vehicle decides (LOITER_UNLIM, LOITER_TURNS, GUIDED_ENABLE, PAYLOAD_PLACE) and
    for a NAV_DELAY until a time of day (param1 -1)."""
    if item is None:
        return 0.0
    if item.command in _OPEN_ENDED:
        return math.inf
    if item.command in (NAV_WAYPOINT, _LOITER_TIME):
        return max(item.param1, 0.0) if math.isfinite(item.param1) else 0.0
    if item.command == _NAV_DELAY:
        return item.param1 if math.isfinite(item.param1) and item.param1 >= 0 else math.inf
    return 0.0


def positional(item: MissionItem) -> bool:
    """A positional item with a position (not 0, 0: \"here\")."""
    return item.positional and bool(item.x or item.y)

