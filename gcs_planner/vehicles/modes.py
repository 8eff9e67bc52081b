"""Flight modes: name <-> HEARTBEAT custom_mode, DO_SET_MODE params, and what each mode does.

A ``ModeTable`` is one firmware's (and airframe's) modes: ``names`` holds every mode it has,
as ground stations name them (``mode_table``); ``flown`` the modes the simulator flies, with
what each needs and does. ArduPilot numbers its modes per vehicle (``custom_mode`` is the
mode number, DO_SET_MODE param2 too); PX4 packs a main and a sub mode into ``custom_mode``
(``px4_custom_mode``) and takes them as DO_SET_MODE param2 and param3.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum, IntEnum

__all__ = ["Role", "Mode", "ModeTable", "ArduPilotModes", "Px4Modes", "NoModes", "NO_MODES",
           "Px4Main", "Px4Auto", "px4_custom_mode", "px4_mode", "mode_label",
           "CUSTOM_MODE_ENABLED", "AUTO_ENABLED", "GUIDED_ENABLED", "STABILIZE_ENABLED",
           "MANUAL_INPUT_ENABLED", "SAFETY_ARMED"]

# MAV_MODE_FLAG bits of HEARTBEAT base_mode (common.xml; a test checks them against pymavlink)
CUSTOM_MODE_ENABLED, AUTO_ENABLED, GUIDED_ENABLED = 1, 4, 8
STABILIZE_ENABLED, MANUAL_INPUT_ENABLED, SAFETY_ARMED = 16, 64, 128

Px4Main = IntEnum("Px4Main", {
    "MANUAL": 1, "ALTCTL": 2, "POSCTL": 3, "AUTO": 4, "ACRO": 5, "OFFBOARD": 6,
    "STABILIZED": 7, "RATTITUDE": 8, "TERMINATION": 10})
"""PX4 main modes (px4_custom_mode.h PX4_CUSTOM_MAIN_MODE_*; 8 is RATTITUDE_LEGACY, 9 the
reserved SIMPLE)."""
Px4Auto = IntEnum("Px4Auto", {
    "READY": 1, "TAKEOFF": 2, "LOITER": 3, "MISSION": 4, "RTL": 5, "LAND": 6, "RTGS": 7,
    "FOLLOW_TARGET": 8, "PRECLAND": 9, "VTOL_TAKEOFF": 10})
"""PX4 sub modes of AUTO (PX4_CUSTOM_SUB_MODE_AUTO_*; 7 was RTGS, now reserved)."""


def px4_custom_mode(main: int, sub: int = 0) -> int:
    """PX4's HEARTBEAT custom_mode: main mode in bits 16-23, sub mode in bits 24-31
    (px4_custom_mode.h: reserved uint16, main_mode uint8, sub_mode uint8)."""
    return (main & 0xFF) << 16 | (sub & 0xFF) << 24


def px4_mode(custom_mode: int) -> tuple[int, int]:
    """PX4's (main, sub) mode from a HEARTBEAT custom_mode (the inverse of
    ``px4_custom_mode``; the reserved low bits are ignored)."""
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF


def mode_label(modes: type[IntEnum], value: int, unknown: str) -> str:
    """The member name of ``value`` in ``modes``, else ``unknown`` followed by the number."""
    try:
        return modes(value).name
    except ValueError:  # a mode newer than this table
        return f"{unknown}{value}"


class Role(Enum):
    """What the simulated vehicle flies in a mode."""

    MISSION = "mission"  # the stored mission (AUTO, AUTO.MISSION)
    RETURN = "return"  # home, then lands (copter) or circles there (plane)
    LAND = "land"  # down where it is
    HOLD = "hold"  # stays where it is: hovers, or circles (GUIDED, LOITER, Hold, Position)
    MANUAL = "manual"  # the pilot's sticks, centred: as HOLD in the air


@dataclass(frozen=True, slots=True)
class Mode:
    """One mode the simulator flies.

    ``label`` is how the firmware's own messages name it ("AUTO", PX4 "Mission");
    ``needs_position`` that it refuses to engage (armed) without a position estimate;
    ``armable`` that the vehicle may arm in it; ``base_flags`` the HEARTBEAT base_mode bits
    it sets besides CUSTOM_MODE_ENABLED and SAFETY_ARMED.
    """

    custom_mode: int
    label: str
    role: Role
    needs_position: bool = True
    armable: bool = True
    base_flags: int = 0


@dataclass(frozen=True, slots=True)
class ModeTable:
    """A firmware's flight modes (see the module docstring); ``initial`` is the mode after
    boot, ``mission`` the mission mode, ``alarm`` the modes an alarm may command ("rtl",
    "loiter"). ``settable``: DO_SET_MODE and SET_MODE are understood at all."""

    names: Mapping[str, int]
    flown: Mapping[int, Mode]
    initial: int
    mission: int | None
    alarm: Mapping[str, int] = field(default_factory=dict)
    settable: bool = True

    @property
    def rtl(self) -> int | None:
        """The return-to-launch mode (None without flight modes)."""
        return self.alarm.get("rtl")

    def mode(self, custom_mode: int) -> Mode | None:
        """The flown mode of that number; None for one the simulator does not fly."""
        return self.flown.get(custom_mode)

    def names_for(self, mav_type: int) -> Mapping[str, int]:
        """Every mode's name -> custom_mode on a vehicle of that HEARTBEAT MAV_TYPE (only
        ArduPilot numbers its modes per vehicle type)."""
        return self.names

    def name_of(self, custom_mode: int, mav_type: int | None = None) -> str | None:
        """A custom_mode as the firmware names it on that MAV_TYPE (None: this table's own
        vehicle), a number when unknown; None without flight modes."""
        raise NotImplementedError

    def params_of(self, custom_mode: int) -> tuple[int, int]:
        """DO_SET_MODE param2 and param3 for a custom_mode; equal for two custom_modes
        exactly when they are the same flight mode."""
        return custom_mode, 0

    def from_command(self, base_mode: int, param2: int, param3: int) -> int | None:
        """The custom_mode a DO_SET_MODE asks for (params as integers, -1 for NaN); None
        when it names none (refused with DENIED)."""
        if not base_mode & CUSTOM_MODE_ENABLED:
            return None
        return param2

    def unknown_text(self, custom_mode: int) -> tuple[int, str] | None:
        """(severity, STATUSTEXT) refusing a mode the vehicle does not fly; None: silent."""
        return None

    def base_flags(self, custom_mode: int) -> int:
        mode = self.flown.get(custom_mode)
        return 0 if mode is None else mode.base_flags


@dataclass(frozen=True, slots=True)
class ArduPilotModes(ModeTable):
    """ArduPilot: ``custom_mode`` is the vehicle's mode number (Copter ``Mode::Number``);
    ``by_mav_type`` the names of every ArduPilot vehicle (Rover, Sub, ...) by MAV_TYPE."""

    by_mav_type: Mapping[int, Mapping[str, int]] = field(default_factory=dict)

    def names_for(self, mav_type: int) -> Mapping[str, int]:
        return self.by_mav_type.get(mav_type, self.names)

    def name_of(self, custom_mode: int, mav_type: int | None = None) -> str | None:
        names = self.names if mav_type is None else self.names_for(mav_type)
        for name, number in names.items():
            if number == custom_mode:
                return name
        return f"mode {custom_mode}"

    def unknown_text(self, custom_mode: int) -> tuple[int, str] | None:
        return 4, f"No such mode {custom_mode}"  # GCS_MAVLINK::_set_mode_common, warning


@dataclass(frozen=True, slots=True)
class Px4Modes(ModeTable):
    """PX4: main and sub mode packed into ``custom_mode``; named MAIN or AUTO.SUB."""

    def name_of(self, custom_mode: int, mav_type: int | None = None) -> str | None:
        main, sub = px4_mode(custom_mode)
        name = mode_label(Px4Main, main, "main ")
        return f"{name}.{mode_label(Px4Auto, sub, '')}" if main == Px4Main.AUTO else name

    def params_of(self, custom_mode: int) -> tuple[int, int]:
        return px4_mode(custom_mode)

    def from_command(self, base_mode: int, param2: int, param3: int) -> int | None:
        """Commander: the AUTO flag alone means mission mode; AUTO without a sub mode too."""
        if not base_mode & CUSTOM_MODE_ENABLED:
            return self.mission if base_mode & AUTO_ENABLED else None
        if param2 < 0 or param3 < 0:
            return None
        auto = param2 == Px4Main.AUTO
        return px4_custom_mode(param2, (param3 or Px4Auto.MISSION) if auto else 0)

    def unknown_text(self, custom_mode: int) -> tuple[int, str] | None:
        if px4_mode(custom_mode)[0] == Px4Main.AUTO:
            return 2, "Unsupported auto mode"
        return None


@dataclass(frozen=True, slots=True)
class NoModes(ModeTable):
    """A vehicle without flight modes (the MAVLink spec's generic vehicle): custom_mode 0,
    the AUTO_ENABLED flag says whether a mission runs."""

    def name_of(self, custom_mode: int, mav_type: int | None = None) -> str | None:
        return None


NO_MODES = NoModes(names={}, flown={}, initial=0, mission=None, settable=False)
