"""What a flight is made of, for the watch and its callers: positions, the log, the record of
what the vehicle said, flight modes, the alarm's mode, distances and hold times."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Literal, get_args

from gcs_planner.link.connection import Vehicle
from gcs_planner.link.mav import Message, mavlink, mavutil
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
from gcs_planner.mission.model import Firmware
from gcs_planner.mission.profiles import (
    PROFILES,
    CopterMode,
    FirmwareProfile,
    Px4Auto,
    Px4Main,
    px4_custom_mode,
)
from gcs_planner.progress import ProgressEvent
from gcs_planner.terrain.dem import Terrain, flat_distance_m

__all__ = ["Position", "FlightLog", "OnAlarm", "WatchOptions", "ARMED", "mode_name", "mode_table",
           "in_mission_mode", "set_mode_command", "alarm_mode", "position_of", "horizontal_m",
           "hold_s", "positional", "LANDS", "TAKEOFFS", "FlightRecord"]

ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
OnAlarm = Literal["rtl", "loiter", "none"]
LANDS = frozenset({NAV_LAND, NAV_VTOL_LAND, NAV_RETURN_TO_LAUNCH})
TAKEOFFS = frozenset({NAV_TAKEOFF, NAV_VTOL_TAKEOFF})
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


def mode_table(vehicle: Vehicle) -> dict[str, int]:
    """The vehicle's own flight modes, NAME -> HEARTBEAT custom_mode: ArduPilot's per
    airframe (Copter, Plane, Rover, ... as pymavlink maps MAV_TYPE), PX4's main/sub modes;
    empty for a firmware without flight modes (generic)."""
    if vehicle.firmware is Firmware.ARDUPILOT:
        return dict(mavutil.mode_mapping_byname(vehicle.mav_type) or
                    mavutil.mode_mapping_byname(mavlink.MAV_TYPE_QUADROTOR))
    if vehicle.firmware is Firmware.PX4:
        return {name: px4_custom_mode(main, sub)
                for name, (_, main, sub) in mavutil.px4_map.items()}
    return {}


def mode_name(vehicle: Vehicle, heartbeat: Message) -> str:
    """The vehicle's flight mode as its firmware names it (a number when unknown):
    ArduPilot's names for its airframe (custom_mode 11 is a plane's RTL, a copter's DRIFT),
    PX4's main.sub names, for a generic vehicle AUTO or not."""
    custom = int(heartbeat.custom_mode)
    if vehicle.firmware is Firmware.ARDUPILOT:
        names = {value: name for name, value in mode_table(vehicle).items()}
        return names.get(custom, f"mode {custom}")
    name = PROFILES[vehicle.firmware].mode_name(custom)
    if name is not None:
        return name
    return "AUTO" if heartbeat.base_mode & mavlink.MAV_MODE_FLAG_AUTO_ENABLED else "not AUTO"


def in_mission_mode(vehicle: Vehicle, heartbeat: Message) -> bool:
    """True when ``heartbeat`` reports the firmware's mission mode (generic: the AUTO flag)."""
    profile = PROFILES[vehicle.firmware]
    auto = profile.start.auto_mode
    if auto is None:
        return bool(heartbeat.base_mode & mavlink.MAV_MODE_FLAG_AUTO_ENABLED)
    return profile.mode_params(int(heartbeat.custom_mode)) == profile.mode_params(auto)


def set_mode_command(profile: FirmwareProfile, custom_mode: int) -> tuple[int, ...]:
    """The DO_SET_MODE command (number and params) that selects ``custom_mode``."""
    return (mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            *profile.mode_params(custom_mode))


_ALARM_MODES: dict[Firmware, dict[str, int]] = {
    Firmware.ARDUPILOT: {"rtl": CopterMode.RTL, "loiter": CopterMode.LOITER},
    Firmware.PX4: {"rtl": px4_custom_mode(Px4Main.AUTO, Px4Auto.RTL),
                   "loiter": px4_custom_mode(Px4Main.AUTO, Px4Auto.LOITER)},  # Return, Hold
}


def alarm_mode(firmware: Firmware, on_alarm: OnAlarm) -> int | None:
    """The HEARTBEAT custom_mode ``on_alarm`` commands on ``firmware``: ArduCopter RTL or
    LOITER, PX4 AUTO.RTL (Return) or AUTO.LOITER (Hold); None for "none" and for the generic
    profile, which knows no flight modes."""
    return _ALARM_MODES.get(firmware, {}).get(on_alarm)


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


class FlightRecord:
    """What a flight's messages said, in order, without judging them: HEARTBEAT, positions
    (with their AGL over ``terrain``), items reached, STATUSTEXT, EXTENDED_SYS_STATE and,
    once ``started``, MISSION_CURRENT. The flight watch judges on top of it."""

    def __init__(self, vehicle: Vehicle, items: tuple[MissionItem, ...], *,
                 terrain: Terrain | None = None) -> None:
        self.vehicle, self.items, self.terrain = vehicle, items, terrain
        self.profile = PROFILES[vehicle.firmware]
        self.reached: list[int] = []
        self.positions: list[Position] = []
        self.texts: list[str] = []
        self._timeline: list[int | Position] = []  # seqs reached, positions, in order
        self.heartbeat: Message | None = None
        self.current: int | None = None  # MISSION_CURRENT since the start
        self.ground: bool | None = None  # EXTENDED_SYS_STATE on the ground (None: never sent)
        self.landed = False
        self.started = False  # a HEARTBEAT has shown the vehicle armed in its mission mode
        self._body = [i for i in items if i.seq >= self.profile.seq_offset] or list(items)
        self._wps = [i.seq for i in self._body if i.command == NAV_WAYPOINT]
        self.started_from: int | None = self._body[0].seq if self._body else None

    @property
    def armed(self) -> bool:
        return self.heartbeat is not None and bool(self.heartbeat.base_mode & ARMED)

    def note(self, msg: Message, now: float) -> bool:
        """Record a message's facts without judging the flight; False for what is not new
        (PX4's repeats of the same item reached)."""
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            self.heartbeat = msg
        elif kind == "GLOBAL_POSITION_INT":
            pos = position_of(msg, self.terrain, now)
            self.positions.append(pos)
            self._timeline.append(pos)
        elif kind == "STATUSTEXT":
            self.texts.append(msg.text)
        elif kind == "MISSION_ITEM_REACHED":
            if self.reached and msg.seq == self.reached[-1]:
                return False
            self.reached.append(msg.seq)
            self._timeline.append(msg.seq)
        elif kind == "EXTENDED_SYS_STATE":
            self.ground = msg.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND
        elif kind == "MISSION_CURRENT" and self.started:
            self.current = int(msg.seq)
        return True

    def log(self) -> FlightLog:
        """What was heard so far, as a FlightLog."""
        return FlightLog(tuple(self.reached), tuple(self.positions), self.landed,
                         self.lowest_agl(), tuple(self.texts), self.started_from)

    def lowest_agl(self) -> float:
        """Lowest AGL heard after reaching a waypoint other than the last and before
        reaching the last waypoint; NaN if none."""
        if not self._wps:
            return math.nan
        low, flying, last = math.inf, False, self._wps[-1]
        for event in self._timeline:
            if isinstance(event, int):
                if event == last:
                    break
                flying = flying or event in self._wps
            elif flying and not math.isnan(event.agl_m):
                low = min(low, event.agl_m)
        return low if math.isfinite(low) else math.nan

    def state_text(self) -> str:
        """The last observed state, for messages: armed, mode, last item, position, AGL."""
        hb = self.heartbeat
        parts = []
        if hb is not None:
            armed = "armed" if self.armed else "disarmed"
            parts.append(f"last heard {armed} in {mode_name(self.vehicle, hb)}")
        parts.append(f"last item reached {self.reached[-1]}" if self.reached
                     else "no item reached")
        if self.positions:
            p = self.positions[-1]
            agl = "" if math.isnan(p.agl_m) else f", {p.agl_m:.0f} m above our DEM"
            parts.append(f"at {p.lat_deg:.6f}, {p.lon_deg:.6f}, {p.alt_amsl_m:.0f} m AMSL{agl}")
        if self.texts:
            parts.append(f"it last said {self.texts[-1]!r}")
        return "; ".join(parts)

    def flight_event(self) -> ProgressEvent:
        """Items reached, and from the last position the distance to the next item and AGL."""
        notes = []
        if self.positions:
            p = self.positions[-1]
            after = self.reached[-1] if self.reached else -1
            ahead = [i for i in self.items if i.seq > after and positional(i)]
            if ahead:
                notes.append(f"{horizontal_m(p, ahead[0]):.0f} m to item {ahead[0].seq}")
            if not math.isnan(p.agl_m):
                notes.append(f"{p.agl_m:.0f} m AGL")
        return ProgressEvent("fly", len(self.reached), self.items[-1].seq + 1 - self.items[0].seq,
                             seq=self.reached[-1] if self.reached else None,
                             info=", ".join(notes) or None)

