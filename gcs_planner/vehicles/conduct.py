"""How a firmware acts on the link: arming, mode changes, mission start, what it reports.

Data the simulator's generic code follows (``link/sim``), each rule measured on ArduPilot
SITL, read in the PX4 source, or taken from the MAVLink spec for the generic vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

__all__ = ["MissionStart", "BatteryRule", "Arming", "ModeRules", "Reports"]


class MissionStart(Enum):
    """What MAV_CMD_MISSION_START does.

    ``AUTO``: enters the mission mode (ArduPilot ``handle_MAV_CMD_MISSION_START``; param1
    and param2, the first and last item, must be 0), and lets an AUTO that waits for it
    take off (``ModeRules.auto_waits_for_start``). ``MODE_AND_ARM``: mission mode, then it
    arms if it is not armed (PX4 Commander VEHICLE_CMD_MISSION_START; param1 the first
    item, -1 the current). ``ARMED_FIRST``: starts the mission of an armed vehicle (the
    spec's generic vehicle, which has no modes).
    """

    AUTO = "auto"
    MODE_AND_ARM = "mode_and_arm"
    ARMED_FIRST = "armed_first"


@dataclass(frozen=True, slots=True)
class BatteryRule:
    """When the pack counts as low: below a voltage (``param`` in volts, 0 disables it;
    ArduPilot BATT_LOW_VOLT) or below a fraction of its charge (PX4 BAT_LOW_THR)."""

    param: str
    volts: bool


@dataclass(frozen=True, slots=True)
class Arming:
    """Arming and disarming.

    ``refused_result``/``disarm_refused_result``: the COMMAND_ACK result of a refused arm,
    or of a disarm in the air (not forced). The STATUSTEXTs (critical) of the refusals, in
    the order the checks run: ``gps_text`` (no 3D fix), ``battery_text`` (pack low; None:
    not a pre-arm check), ``no_position_text`` (no position estimate yet),
    ``needs_mission_text`` (arming in the mission mode without a mission),
    ``not_armable_text`` (the mode does not allow arming; ``{name}`` is its label);
    ``terrain_checks``: a terrain-frame mission needs the vehicle's terrain data first.
    ``armed_text``/``disarmed_text``: what it says on arming/disarming (None: nothing);
    ``auto_disarm_text``: when it disarms itself (``{why}``). ``home_on_arm``: home moves
    to where it arms (else only set once). ``disarm_resets_mission``: disarming makes the
    first item current again (SITL: MISSION_CURRENT 1 before the HEARTBEAT).
    ``ground_disarm``: armed on the ground without taking off it disarms after the disarm
    delay; ``land_disarm_s``: simulated seconds from touchdown to the automatic disarm.
    """

    refused_result: str
    disarm_refused_result: str
    gps_text: str
    no_position_text: str
    battery_text: str | None = None
    needs_mission_text: str | None = None
    not_armable_text: str | None = None
    terrain_checks: bool = False
    armed_text: str | None = None
    disarmed_text: str | None = None
    auto_disarm_text: str | None = None
    home_on_arm: bool = True
    disarm_resets_mission: bool = False
    ground_disarm: bool = True
    land_disarm_s: float = 0.0
    battery: BatteryRule | None = None


@dataclass(frozen=True, slots=True)
class ModeRules:
    """Mode changes and the mission start.

    ``refused_result``: the COMMAND_ACK result of a refused mode change; ``failed_text``
    its STATUSTEXT (``{name}`` the mode's label, ``{reason}`` why) and ``failed_severity``.
    ``checks_disarmed``: the mode's requirements are checked when disarmed too (PX4;
    ArduPilot lets any mode be chosen on the ground, the arming checks gate it).
    ``mission_needs_items``: the mission mode is refused without a mission ("init failed";
    ArduPlane takes it and ends the empty mission at once). ``auto_needs_takeoff``: the
    mission mode on the ground needs the next NAV command to be a takeoff ("Auto: Missing
    Takeoff Cmd", ArduCopter ``ModeAuto::init``);
    ``auto_waits_for_start``: armed in the mission mode on the ground it does not take off
    until MISSION_START (ArduCopter: zero throttle, ``auto_armed``). ``mission_start``
    says what MISSION_START does. ``mission_end_rtl``: at the end of the mission (or in the
    mission mode without one) it switches to RTL by itself ("Mission complete, changing
    mode to RTL", ArduPlane); otherwise it holds where the mission ended.
    """

    refused_result: str
    failed_text: str
    failed_severity: int
    mission_start: MissionStart
    checks_disarmed: bool = False
    mission_needs_items: bool = True
    auto_needs_takeoff: bool = False
    auto_waits_for_start: bool = False
    mission_end_rtl: bool = False


@dataclass(frozen=True, slots=True)
class Reports:
    """What the vehicle says about itself.

    ``ready_text``: STATUSTEXT once booted ("ArduPilot Ready"); ``boot_upload_text``: a
    MISSION_COUNT while booting is refused with NO_SPACE and this text (AP_Mission not yet
    initialised); ``reached_text``: STATUSTEXT with each NAV_WAYPOINT reached (``{seq}``);
    ``reports_land_reached``: MISSION_ITEM_REACHED for the LAND/RTL that ends the mission
    and for a LOITER_UNLIM (ArduCopter sends neither); ``unknown_message_result``: the
    COMMAND_ACK result of a REQUEST_MESSAGE for a message it lacks. ``mission_state_by_mode``:
    MISSION_CURRENT's mission_state follows the mode (ArduPilot: ACTIVE in AUTO even on the
    ground) rather than the flight. ``standby_on_ground``: armed on the ground its
    HEARTBEAT still says STANDBY (ArduCopter SITL), not ACTIVE. ``vtol_state``:
    EXTENDED_SYS_STATE's MAV_VTOL_STATE. ``sensors``: SYS_STATUS present, enabled and
    health bits when all is well. ``terrain_database``: it keeps a terrain database the
    ground station fills (ArduPilot AP_Terrain, TERRAIN_ENABLE 1 by default).
    """

    sensors: tuple[int, int, int]
    unknown_message_result: str = "UNSUPPORTED"
    ready_text: str | None = None
    boot_upload_text: str | None = None
    reached_text: str | None = None
    reports_land_reached: bool = True
    mission_state_by_mode: bool = False
    standby_on_ground: bool = False
    vtol_state: int = 0
    terrain_database: bool = False
