"""``SimVehicle``: heartbeat, mission protocol, commands and a kinematic flight, no sockets.

Beyond the mission protocol the vehicle behaves as its firmware does on a real link (measured
on ArduCopter SITL, read in the PX4 source, or the MAVLink spec for the generic profile):

- Boot: for ``SimConfig.boot_s`` after it first sees the clock the HEARTBEAT says
  MAV_STATE_BOOT, and ArduPilot answers MISSION_COUNT with NO_SPACE ("Only 0 items are
  supported"); then STANDBY.
- Arming: refused for ``prearm_s`` (no position estimate yet) with the firmware's STATUSTEXT;
  ArduPilot will not arm in AUTO, RTL or LAND. Armed on the ground without taking off it
  disarms itself after ``disarm_delay_s`` of simulated time (DISARM_DELAY, COM_DISARM_PRFLT),
  and after landing (PX4 COM_DISARM_LAND).
- Modes: HEARTBEAT ``custom_mode`` is always the current mode. ArduPilot in AUTO on the ground
  does not take off by itself (zero throttle) until MAV_CMD_MISSION_START; PX4 takes off when
  armed in mission mode; the generic vehicle flies on MISSION_START.
- Home: set where the vehicle is once it has a position (HOME_POSITION sent then, none
  before), and moved to where it arms (ArduPilot unless locked, PX4 unless set manually;
  the generic vehicle keeps its first home). Relative-altitude items (frame 3/6) and RTL are
  flown against that home. ArduPilot reads seq 0 back as this home, never as what was
  uploaded there (AP_Mission::read_cmd_from_storage; SITL: 0/0/0 before its home is set).
- Telemetry: ArduPilot streams no GLOBAL_POSITION_INT or EXTENDED_SYS_STATE until asked
  (SET_MESSAGE_INTERVAL, or REQUEST_DATA_STREAM for positions); PX4 and generic vehicles
  stream them by default. HEARTBEAT, MISSION_CURRENT, MISSION_ITEM_REACHED and STATUSTEXT are
  always sent. Stream periods are in the caller's (real) time, like the protocol timers.
- Terrain (ArduPilot, ``SimConfig.terrain_following``): TERRAIN_REQUEST and TERRAIN_REPORT
  are in the EXTRA3 stream, so they go out only once a GCS asks for it (REQUEST_DATA_STREAM
  ALL or EXTRA3, or SET_MESSAGE_INTERVAL for either message). Measured on ArduCopter SITL
  (May 2025 build): nothing after SET_MESSAGE_INTERVAL(GLOBAL_POSITION_INT) or the POSITION
  stream; after REQUEST_DATA_STREAM ALL at 4 Hz, TERRAIN_REPORT at 4 Hz (pending 504 = 9
  grids of 56 blocks, loaded 0) and TERRAIN_REQUEST for the current grid, all 56 blocks,
  every 2 s until answered. TERRAIN_CHECK is answered with a TERRAIN_REPORT for the point.
  Arming with terrain-frame items waits for the data ("Arm: waiting for terrain data",
  ``AP_Arming::terrain_checks``); a terrain-frame item that finds no terrain height in the
  air triggers "Failsafe: Terrain data missing" and RTL (``Copter::failsafe_terrain_on_event``;
  on the ground it disarms). Terrain-frame items fly over that database, never ``terrain``.
"""

from __future__ import annotations

import math

from gcs_planner.link.mav import Message, Peer, addressed_to, mavlink
from gcs_planner.link.sim import health
from gcs_planner.link.sim.config import SimConfig
from gcs_planner.link.sim.flight import Flight, Phase
from gcs_planner.link.sim.health import GPS_FIXES, Battery, HealthState
from gcs_planner.link.sim.mission_server import MissionServer
from gcs_planner.link.sim.params import ParamTable
from gcs_planner.link.sim.profiles import ARDUCOPTER_MODES, PX4_MODES, VehicleProfile
from gcs_planner.link.sim.streams import EKF, ESTIMATOR, MESSAGE_NAMES, STREAMS, Streams
from gcs_planner.link.sim.terrain import TerrainDatabase, VehiclePosition
from gcs_planner.mission.commands import (
    FRAME_GLOBAL,
    FRAME_TERRAIN,
    FRAME_TERRAIN_INT,
    NAV_LAND,
    NAV_LOITER_UNLIM,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_VTOL_TAKEOFF,
    NAV_WAYPOINT,
)
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Firmware, Home
from gcs_planner.mission.profiles import (
    PROFILES,
    CopterMode,
    Px4Auto,
    Px4Main,
    px4_custom_mode,
    px4_mode,
)

__all__ = ["SimConfig", "SimVehicle"]

FORCE_ARM = 21196  # COMPONENT_ARM_DISARM param2: skip the pre-arm checks

_TERRAIN_STREAMS = ("TERRAIN_REPORT", "TERRAIN_REQUEST")
_STAT_FLUSH_S = 30.0  # AP_Stats saves STAT_RUNTIME every 30 simulated s (SITL: each ~31 s)
_TERRAIN_UPDATE_S = 1.0  # AP_Terrain::update runs at 1 Hz
_TERRAIN_FRAMES = frozenset({FRAME_TERRAIN, FRAME_TERRAIN_INT})

# ArduCopter modes
STABILIZE, AUTO, GUIDED, LOITER, RTL, LAND = (
    CopterMode.STABILIZE, CopterMode.AUTO, CopterMode.GUIDED, CopterMode.LOITER,
    CopterMode.RTL, CopterMode.LAND)
_AP_NOT_ARMABLE = frozenset({AUTO, RTL, LAND})
_AP_NEEDS_POSITION = frozenset({AUTO, GUIDED, LOITER, RTL})
_AP_POSITION_CONTROL = frozenset({AUTO, GUIDED, LOITER, RTL, LAND})  # GUIDED_ENABLED flag
_TAKEOFFS = frozenset({NAV_TAKEOFF, mavlink.MAV_CMD_NAV_TAKEOFF_LOCAL, NAV_VTOL_TAKEOFF})
_AP_BASE = (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
            | mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED)
# PX4 modes
PX4_MISSION = px4_custom_mode(Px4Main.AUTO, Px4Auto.MISSION)
PX4_RTL, PX4_LAND = px4_custom_mode(Px4Main.AUTO, Px4Auto.RTL), px4_custom_mode(Px4Main.AUTO,
                                                                              Px4Auto.LAND)
_PX4_NO_POSITION_NEEDED = frozenset({px4_custom_mode(Px4Main.MANUAL),
                                     px4_custom_mode(Px4Main.ALTCTL)})
_PX4_FLAGS: dict[int, int] = {  # HEARTBEAT base_mode flags per main mode, as PX4 sets them
    Px4Main.MANUAL: mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED,
    Px4Main.ALTCTL: (mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
                     | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED),
    Px4Main.POSCTL: (mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
                     | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
                     | mavlink.MAV_MODE_FLAG_GUIDED_ENABLED),
    Px4Main.AUTO: (mavlink.MAV_MODE_FLAG_AUTO_ENABLED | mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
                   | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED)}


def _param_overrides(c: SimConfig) -> dict[str, float]:
    """The table values the simulator's own settings give (disarm delay, ids, terrain)."""
    if c.profile.firmware is Firmware.ARDUPILOT:
        return {"DISARM_DELAY": c.disarm_delay_s, "MAV_SYSID": c.system,
                "TERRAIN_ENABLE": 1 if c.has_terrain_database else 0,
                "TERRAIN_SPACING": c.terrain_spacing_m}
    if c.profile.firmware is Firmware.PX4:
        return {"COM_DISARM_PRFLT": c.disarm_delay_s, "MAV_SYS_ID": c.system,
                "MAV_COMP_ID": c.component}
    return {}


def _whole(value: float) -> int:
    """A command param as an integer; -1 for NaN or infinity (never a valid choice here)."""
    return int(value) if math.isfinite(value) else -1


class SimVehicle:
    """The vehicle side of MAVLink, driven by ``on_message(msg, now)``/``on_tick(now)``.

    Both return the messages the vehicle sends; ``now`` is the caller's clock in seconds,
    so the same object runs on a fake clock in tests or behind ``SimServer`` on a socket.
    The vehicle powers on at the first ``now`` it is given.
    """

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = c = config if config is not None else SimConfig()
        self.me = Peer(c.system, c.component)
        self.server = MissionServer(c.profile, self.me, capacity=c.capacity)
        self.server.busy_check = lambda: self.flying
        self.flight = Flight(c.home, terrain=c.terrain, rates=PROFILES[c.profile.firmware].rates)
        self.armed = False
        self.mode = c.profile.initial_mode
        self.auto_armed = False  # ArduPilot: AUTO flies only after MISSION_START (throttle)
        self.mission_started = False  # generic: MISSION_START given (AUTO_ENABLED flag)
        self.current = self._first_seq()
        self.reached: list[int] = []  # as reported with MISSION_ITEM_REACHED
        self.gcs_seen: set[Peer] = set()
        self.streams = Streams(c)
        self.intervals = self.streams.intervals  # requested period (s), None = off
        self._version = self.server.version
        self._last = self.streams.last
        self.params = ParamTable(c.profile.firmware, overrides=_param_overrides(c))
        self._disarm_param = {Firmware.ARDUPILOT: "DISARM_DELAY",
                              Firmware.PX4: "COM_DISARM_PRFLT"}.get(c.profile.firmware)
        self._disarm_initial = None if self._disarm_param is None else \
            self.params[self._disarm_param]
        self.battery = Battery(c.battery_pct, c.battery_drain_pct_per_min)
        self._runtime_s = 0.0  # simulated seconds since boot (STAT_RUNTIME)
        self._flushed_s = 0.0
        self._tick_at: float | None = None
        self._epoch: float | None = None
        self._booted = False
        self._flying_mission = False  # the flight follows the stored mission (not RTL/LAND)
        self._ground_s = 0.0  # simulated seconds armed on the ground
        self._landed_s: float | None = None  # simulated seconds since touchdown, armed
        self._home: Home | None = None  # set once the vehicle has a position
        self._home_news: list[Message] = []  # HOME_POSITION to send on the next tick
        self.terrain_db = (TerrainDatabase(c.terrain_spacing_m) if c.has_terrain_database
                           else None)
        if self.terrain_db is not None:
            self.flight.follow = self._terrain_datum
        self.flight.ground = self._ground_at

    # --- state ---------------------------------------------------------------------------
    @property
    def profile(self) -> VehicleProfile:
        return self.config.profile

    @property
    def firmware(self) -> Firmware:
        return self.profile.firmware

    @property
    def mission(self) -> tuple[MissionItem, ...]:
        """The stored mission (wire numbering), as a download would return it."""
        return tuple(self.server.mission)

    @property
    def flying(self) -> bool:
        return self.flight.phase in (Phase.MISSION, Phase.HOLD)

    @property
    def in_mission_mode(self) -> bool:
        """AUTO (ArduPilot), AUTO.MISSION (PX4), or started by MISSION_START (generic)."""
        if self.firmware is Firmware.GENERIC:
            return self.mission_started
        return self.mode == self.profile.mission_mode

    @property
    def home(self) -> Home | None:
        """The vehicle's home (HOME_POSITION, RTL, relative altitudes): where it was when it
        first had a position, then where it last armed; None before it has a position."""
        return self._home

    def _first_seq(self) -> int:
        return 1 if self.profile.home_item else 0

    def _mission_items(self) -> int:
        """Items of the mission proper (without ArduPilot's home row)."""
        n = len(self.server.mission)
        return n - 1 if self.profile.home_item and n else n

    def _clock(self, now: float) -> None:
        if self._epoch is None:
            self._epoch = now
        if self._home is None and self.position_ok(now):
            # Copter::update_home_from_EKF, PX4 HomePosition::update: home where it stands
            self._home_news = [self._set_home()]

    def _here(self) -> Home:
        f = self.flight
        return Home.from_deg(f.lat, f.lon, f.alt)

    def _set_home(self) -> Message:
        """Home to where the vehicle is now; the HOME_POSITION the firmware then sends
        (AP_AHRS::set_home sends MSG_HOME; PX4 streams HOME_POSITION on a change)."""
        self._home = self.flight.home = self._here()
        self._sync_home_row()
        return self._home_position()

    def _sync_home_row(self) -> None:
        """ArduPilot's seq 0 reads as its current home, whatever was uploaded there
        (AP_Mission::read_cmd_from_storage: index 0 is AP::ahrs().get_home(), all zeros
        before home is set; MissionItemProtocol_Waypoints::get_item always serves it)."""
        mission = self.server.mission
        if not (self.profile.home_item and mission):
            return
        h = self._home
        lat, lon, alt = (h.lat_e7, h.lon_e7, round(h.alt_amsl_m * 100) / 100) if h else (0, 0, 0.0)
        row = MissionItem(seq=0, frame=FRAME_GLOBAL, command=NAV_WAYPOINT, x=lat, y=lon, z=alt)
        if mission[0] != row:
            mission[0] = row

    def booting(self, now: float) -> bool:
        """True while the vehicle is still starting up (MAV_STATE_BOOT)."""
        return self._epoch is None or now - self._epoch < self.config.boot_s

    def position_ok(self, now: float) -> bool:
        """True once the estimator has a position (the pre-arm checks can pass); never with
        a GPS that reaches no 3D fix (``SimConfig.gps_fix``)."""
        return (self._epoch is not None and self._gps_usable
                and now - self._epoch >= max(self.config.prearm_s, self.config.boot_s))

    @property
    def _gps_usable(self) -> bool:
        return GPS_FIXES[self.config.gps_fix] >= mavlink.GPS_FIX_TYPE_3D_FIX

    # --- messages in ---------------------------------------------------------------------
    def on_message(self, msg: Message, now: float) -> list[Message]:
        self._clock(now)
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            return self._on_heartbeat(msg, now)
        if self.server.handles(msg):
            if (kind == "MISSION_COUNT" and self.firmware is Firmware.ARDUPILOT
                    and self.booting(now)):  # AP_Mission not initialised yet
                return [self._text("Only 0 items are supported", 6),
                        self.server._ack(Peer(msg.get_srcSystem(), msg.get_srcComponent()),
                                         mavlink.MAV_MISSION_NO_SPACE)]
            out = self.server.on_message(msg, now)
            self._mission_changed()
            return out
        if kind in ("TERRAIN_DATA", "TERRAIN_CHECK"):  # no target fields
            return self._on_terrain(msg)
        if self.params.handles(msg):
            return self.params.on_message(msg, self.me, ready=not self.booting(now))
        if not addressed_to(msg, self.me):
            return []
        if kind == "COMMAND_LONG":
            return self._on_command(msg, now)
        if kind == "MISSION_SET_CURRENT":
            return self._set_current(msg.seq)[1]
        if kind == "SET_MODE":
            return self._on_set_mode_message(msg, now)
        if kind == "REQUEST_DATA_STREAM":
            self.streams.request_data_stream(msg)  # a message, not a command: no ACK
        return []

    def _on_heartbeat(self, msg: Message, now: float) -> list[Message]:
        peer = Peer(msg.get_srcSystem(), msg.get_srcComponent())
        if msg.type != mavlink.MAV_TYPE_GCS or peer in self.gcs_seen:
            return []
        self.gcs_seen.add(peer)  # answer a new GCS at once instead of within 1 s
        self._last["HEARTBEAT"] = now
        return [self._heartbeat(now)]

    def _mission_changed(self) -> None:
        if self.server.version != self._version:
            self._version = self.server.version
            if not self.flying:
                self.current = self._first_seq()
        self._sync_home_row()

    def _ack(self, msg: Message, result: str) -> Message:
        return mavlink.MAVLink_command_ack_message(
            msg.command, getattr(mavlink, "MAV_RESULT_" + result), 0, 0, msg.get_srcSystem(),
            msg.get_srcComponent())

    def _text(self, text: str, severity: int = 4) -> Message:
        return mavlink.MAVLink_statustext_message(severity, text.encode()[:50])

    def _on_command(self, msg: Message, now: float) -> list[Message]:
        cmd = msg.command
        if cmd == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            return self._on_arm(msg, now)
        if cmd == mavlink.MAV_CMD_DO_SET_MODE:
            return self._on_do_set_mode(msg, now)
        if cmd == mavlink.MAV_CMD_MISSION_START:
            return self._on_mission_start(msg, now)
        if cmd == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            return [self._ack(msg, self.streams.set_interval(_whole(msg.param1), msg.param2))]
        if cmd == mavlink.MAV_CMD_DO_SET_MISSION_CURRENT:
            if self.config.legacy_set_current:
                return [self._ack(msg, "UNSUPPORTED")]
            ok, out = self._set_current(_whole(msg.param1))
            return [self._ack(msg, "ACCEPTED" if ok else "DENIED"), *out]
        wanted = _whole(msg.param1)
        if cmd == mavlink.MAV_CMD_GET_HOME_POSITION or (
                cmd == mavlink.MAV_CMD_REQUEST_MESSAGE
                and wanted == mavlink.MAVLINK_MSG_ID_HOME_POSITION):
            # SITL: ACCEPTED, but no HOME_POSITION until its home is set
            home = [self._home_position()] if self._home is not None else []
            return [self._ack(msg, "ACCEPTED"), *home]
        if cmd == mavlink.MAV_CMD_REQUEST_MESSAGE:
            name = MESSAGE_NAMES.get(wanted)
            if name is None or not self.streams.offers(name):  # SITL: FAILED (MSG_LAST)
                return [self._ack(msg, "FAILED" if self.firmware is Firmware.ARDUPILOT
                                  else "UNSUPPORTED")]
            answer = self._message(name, now)  # sent once, as the firmware does
            return [self._ack(msg, "ACCEPTED"), *([answer] if answer is not None else [])]
        return [self._ack(msg, "UNSUPPORTED")]

    # --- modes ---------------------------------------------------------------------------
    def _on_do_set_mode(self, msg: Message, now: float) -> list[Message]:
        if self.firmware is Firmware.GENERIC:
            return [self._ack(msg, "UNSUPPORTED")]
        base = max(_whole(msg.param1), 0)
        if not base & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            if self.firmware is Firmware.PX4 and base & mavlink.MAV_MODE_FLAG_AUTO_ENABLED:
                result, out = self._set_mode(PX4_MISSION, now)
                return [self._ack(msg, result), *out]
            return [self._ack(msg, "DENIED")]
        if self.firmware is Firmware.PX4:
            main, sub = _whole(msg.param2), _whole(msg.param3)
            if main < 0 or sub < 0:
                return [self._ack(msg, "DENIED")]
            auto = main == Px4Main.AUTO  # AUTO without a sub mode: MISSION
            mode = px4_custom_mode(main, (sub or Px4Auto.MISSION) if auto else 0)
        else:
            mode = _whole(msg.param2)
        result, out = self._set_mode(mode, now)
        return [self._ack(msg, result), *out]

    def _on_set_mode_message(self, msg: Message, now: float) -> list[Message]:
        """SET_MODE (11): the mode changes, no COMMAND_ACK comes back (measured on SITL)."""
        if (self.firmware is Firmware.GENERIC
                or not msg.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED):
            return []
        return self._set_mode(int(msg.custom_mode), now)[1]

    def _set_mode(self, mode: int, now: float) -> tuple[str, list[Message]]:
        """Switch to ``mode`` as the firmware would: (MAV_RESULT name, messages)."""
        if self.firmware is Firmware.ARDUPILOT:
            refusal = self._ardupilot_mode_refusal(mode, now)
            if refusal is not None:
                return "FAILED", refusal
        else:
            refusal = self._px4_mode_refusal(mode, now)
            if refusal is not None:
                return "TEMPORARILY_REJECTED", refusal
        if mode == self.mode:
            return "ACCEPTED", []
        self.mode = mode
        self._follow_mode()
        self._last["HEARTBEAT"] = now  # the firmware sends its HEARTBEAT on a mode change
        return "ACCEPTED", [self._heartbeat(now)]

    def _ardupilot_mode_refusal(self, mode: int, now: float) -> list[Message] | None:
        if mode not in ARDUCOPTER_MODES:
            return [self._text(f"No such mode {mode}")]
        if mode == self.mode or not self.armed:  # disarmed: any mode (the arming checks gate)
            return None
        name = CopterMode(mode).name

        def failed(reason: str, *before: Message) -> list[Message]:
            return [*before, self._text(f"Mode change to {name} failed: {reason}")]

        if mode in _AP_NEEDS_POSITION and not self.position_ok(now):
            return failed("requires position")
        if mode == AUTO:
            if len(self.server.mission) <= 1:
                return failed("init failed")
            if self.flight.on_ground and not self._starts_with_takeoff():
                return failed("init failed", self._text("Auto: Missing Takeoff Cmd", 2))
        return None

    def _starts_with_takeoff(self) -> bool:
        """ArduPilot's ``starts_with_takeoff_cmd``: the next NAV command (from the current
        item, NAV_DELAY skipped) is a takeoff."""
        for item in self.server.mission[max(self.current, self._first_seq()):]:
            if (item.command > mavlink.MAV_CMD_NAV_LAST
                    or item.command == mavlink.MAV_CMD_NAV_DELAY):
                continue
            return item.command in _TAKEOFFS
        return False

    def _px4_mode_refusal(self, mode: int, now: float) -> list[Message] | None:
        name = PX4_MODES.get(mode)
        if name is None:
            auto = px4_mode(mode)[0] == Px4Main.AUTO
            return [self._text("Unsupported auto mode", 2)] if auto else []
        if mode == self.mode:
            return None
        if ((mode not in _PX4_NO_POSITION_NEEDED and not self.position_ok(now))
                or (mode == PX4_MISSION and not self._mission_items())):
            return [self._text(f"Switching to {name} is currently not available", 2)]
        return None

    def _follow_mode(self) -> None:
        """What the flight does after a mode change (or arming in the mission mode)."""
        if self.in_mission_mode:
            if self.armed and (not self.flight.on_ground or self._takes_off_in_auto()):
                self._fly_mission()
            return
        if self.flight.on_ground:
            return
        if self.mode in (RTL, PX4_RTL) and self.firmware is not Firmware.GENERIC:
            self._fly_synthetic(MissionItem(seq=0, frame=FRAME_GLOBAL,
                                            command=NAV_RETURN_TO_LAUNCH))
        elif self.mode in (LAND, PX4_LAND) and self.firmware is not Firmware.GENERIC:
            self._fly_synthetic(self._land_here())
        else:
            self.flight.hold()  # GUIDED, LOITER, Hold, Position...: stop and hover

    def _takes_off_in_auto(self) -> bool:
        """On the ground in the mission mode: PX4 takes off by itself, ArduPilot only after
        MISSION_START (its throttle is at zero)."""
        return self.firmware is not Firmware.ARDUPILOT or self.auto_armed

    def _fly_mission(self) -> None:
        self._flying_mission = True
        self.flight.start(self.mission, self.current)

    def _fly_synthetic(self, item: MissionItem) -> None:
        self._flying_mission = False
        self.flight.start((item,), 0)

    def _land_here(self) -> MissionItem:
        f = self.flight
        ground = f.home.alt_amsl_m
        if self.config.terrain is not None:
            height = self.config.terrain.height_at(f.lat, f.lon)
            ground = height if math.isfinite(height) else ground
        return MissionItem(seq=0, frame=FRAME_GLOBAL, command=NAV_LAND, x=round(f.lat * 1e7),
                           y=round(f.lon * 1e7), z=ground)

    # --- arming and starting -------------------------------------------------------------
    def _on_arm(self, msg: Message, now: float) -> list[Message]:
        if not math.isfinite(msg.param1):
            return [self._ack(msg, "DENIED")]
        if msg.param1 < 0.5:
            return self._on_disarm(msg, now)
        if self.armed:
            return [self._ack(msg, "ACCEPTED")]
        forced = _whole(msg.param2) == FORCE_ARM
        refusal = self._arm_refusal(now, forced)
        if refusal is not None:
            result = "FAILED" if self.firmware is Firmware.ARDUPILOT else "TEMPORARILY_REJECTED"
            return [self._ack(msg, result), *refusal]
        return [self._ack(msg, "ACCEPTED"), *self._arm(now)]

    def _arm_refusal(self, now: float, forced: bool) -> list[Message] | None:
        prearm = None if forced else self._prearm_refusal(now)
        if prearm is not None:
            return [self._text(prearm, 2)]
        if self.firmware is Firmware.ARDUPILOT:
            if not forced and not self.position_ok(now):
                return [self._text("Arm: Need Position Estimate", 2)]
            if self.mode == AUTO and len(self.server.mission) <= 1:
                return [self._text("Arm: Mode requires mission", 2)]
            if self.mode in _AP_NOT_ARMABLE:  # AUTO_OPTIONS "allow arming" is off
                return [self._text(f"Arm: {CopterMode(self.mode).name} mode not armable", 2)]
            if not forced and (refusal := self._terrain_refusal()) is not None:
                return [self._text(f"Arm: {refusal}", 2)]
            return None
        if not forced and not self.position_ok(now):
            text = ("Preflight Fail: ekf2 missing data" if self.firmware is Firmware.PX4
                    else "Arming denied: not ready")
            return [self._text(text, 2)]
        return None

    def _arm(self, now: float) -> list[Message]:
        self.armed, self.auto_armed = True, False
        self._ground_s, self._landed_s = 0.0, None
        out: list[Message] = []
        if self.firmware is not Firmware.GENERIC or self._home is None:
            # Home moves to where it arms: AP_Arming_Copter::arm (set_home_to_current_location
            # unless home is locked), PX4 Commander::arm (setHomePosition unless set manually)
            out.append(self._set_home())
            self._home_news = []
        if self.firmware is Firmware.ARDUPILOT:
            out.append(self._text("Arming motors", 6))
        self._follow_mode()  # PX4 in mission mode takes off
        self._last["HEARTBEAT"] = now
        return [*out, self._heartbeat(now)]

    def _on_disarm(self, msg: Message, now: float) -> list[Message]:
        if not self.armed:
            return [self._ack(msg, "ACCEPTED")]
        if not self.flight.on_ground and _whole(msg.param2) != FORCE_ARM:
            result = {Firmware.ARDUPILOT: "FAILED", Firmware.PX4: "TEMPORARILY_REJECTED"}
            return [self._ack(msg, result.get(self.firmware, "DENIED"))]
        return [self._ack(msg, "ACCEPTED"), *self._disarm(now, "command")]

    def _disarm(self, now: float, why: str) -> list[Message]:
        """Disarm; ArduPilot resets its mission to the first item (SITL: "Mission: 1")."""
        self.armed = self.auto_armed = self.mission_started = False
        self._ground_s, self._landed_s = 0.0, None
        if self.flying:  # forced in the air: it falls; the simulator puts it down
            self.flight.phase = Phase.LANDED
        if self.firmware is Firmware.ARDUPILOT:  # SITL: MISSION_CURRENT 1 before HEARTBEAT
            self.current = self._first_seq()
            out = [self._text("Disarming motors", 6), self._mission_current()]
        elif self.firmware is Firmware.PX4 and why != "command":
            out = [self._text(f"Disarmed by {why}", 6)]
        else:
            out = []
        self._last["HEARTBEAT"] = now
        return [*out, self._heartbeat(now)]

    def _on_mission_start(self, msg: Message, now: float) -> list[Message]:
        if self.firmware is Firmware.ARDUPILOT:
            return self._ardupilot_mission_start(msg, now)
        if self.firmware is Firmware.PX4:
            return self._px4_mission_start(msg, now)
        items = self.mission
        if not self.armed:
            return [self._ack(msg, "FAILED"), self._text("Arm first")]
        if not items:
            return [self._ack(msg, "FAILED"), self._text("No mission")]
        self.mission_started = True
        self._fly_mission()
        self._last["HEARTBEAT"] = now
        return [self._ack(msg, "ACCEPTED"), self._heartbeat(now)]

    def _ardupilot_mission_start(self, msg: Message, now: float) -> list[Message]:
        """GCS_MAVLINK_Copter::handle_MAV_CMD_MISSION_START: AUTO, then auto-armed."""
        if msg.param1 != 0 or msg.param2 != 0:  # first/last item: not supported
            return [self._ack(msg, "DENIED")]
        result, out = self._set_mode(AUTO, now)
        if result != "ACCEPTED":
            return [self._ack(msg, result), *out]
        self.auto_armed = self.armed  # disarmed: nothing flies (and AUTO is not armable)
        if self.armed and not (self.flight.phase is Phase.MISSION and self._flying_mission):
            self._fly_mission()
        return [self._ack(msg, "ACCEPTED"), *out]

    def _px4_mission_start(self, msg: Message, now: float) -> list[Message]:
        """Commander VEHICLE_CMD_MISSION_START: mission mode and arm, or refuse."""
        n = self._mission_items()
        if not n:
            return [self._ack(msg, "DENIED"), self._text("Mission start denied! No valid "
                                                         "mission", 2)]
        if not (math.isfinite(msg.param1) and -1 <= msg.param1 < n):
            return [self._ack(msg, "DENIED")]
        result, out = self._set_mode(PX4_MISSION, now)
        if result == "ACCEPTED" and not self.armed:
            if self._arm_refusal(now, forced=False) is None:
                out += self._arm(now)
            else:
                result = "TEMPORARILY_REJECTED"
        if result != "ACCEPTED":
            return [self._ack(msg, "TEMPORARILY_REJECTED"), *out,
                    self._text("Mission start denied", 2)]
        if not (self.flight.phase is Phase.MISSION and self._flying_mission):
            self._fly_mission()
        return [self._ack(msg, "ACCEPTED"), *out]

    def _set_current(self, seq: int) -> tuple[bool, list[Message]]:
        if not 0 <= seq < len(self.server.mission):
            return False, [self._text("WP CURR CMD: Not in list")]
        self.current = seq
        if self.flight.phase is Phase.MISSION and self._flying_mission:
            self.flight.seq = seq
        return True, [self._mission_current()]

    # --- messages out --------------------------------------------------------------------
    def _heartbeat(self, now: float) -> Message:
        armed = mavlink.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0
        if self.firmware is Firmware.ARDUPILOT:
            base = _AP_BASE | (mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
                               if self.mode in _AP_POSITION_CONTROL else 0)
            airborne = not self.flight.on_ground  # armed on the ground: STANDBY (SITL)
        elif self.firmware is Firmware.PX4:
            base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | self._px4_flags()
            airborne = True
        else:
            base = mavlink.MAV_MODE_FLAG_AUTO_ENABLED if self.mission_started else 0
            airborne = True
        if self.booting(now):
            status = mavlink.MAV_STATE_BOOT
        elif self.armed and airborne:
            status = mavlink.MAV_STATE_ACTIVE
        else:
            status = mavlink.MAV_STATE_STANDBY
        return mavlink.MAVLink_heartbeat_message(self.config.mav_type, int(self.firmware),
                                                 base | armed, self.mode, status, 3)

    def _px4_flags(self) -> int:
        return _PX4_FLAGS.get(px4_mode(self.mode)[0], 0)

    def _home_position(self) -> Message:
        h = self._home
        assert h is not None
        return mavlink.MAVLink_home_position_message(
            h.lat_e7, h.lon_e7, round(h.alt_amsl_m * 1000), 0, 0, 0, [1, 0, 0, 0], 0, 0, 0)

    def _mission_current(self) -> Message:
        n = self._mission_items()
        phase = self.flight.phase
        if n <= 0:
            state = mavlink.MISSION_STATE_NO_MISSION
        elif self.firmware is Firmware.ARDUPILOT:
            done = (phase is Phase.HOLD and self._flying_mission
                    and self.flight.seq >= len(self.flight.items))
            if self.mode == AUTO:  # AUTO runs it, even on the ground
                state = mavlink.MISSION_STATE_COMPLETE if done else mavlink.MISSION_STATE_ACTIVE
            else:
                state = (mavlink.MISSION_STATE_PAUSED if self.flying and not done
                         else mavlink.MISSION_STATE_NOT_STARTED)
        elif phase is Phase.MISSION:  # Return/Land instead of the mission: paused
            state = (mavlink.MISSION_STATE_ACTIVE if self._flying_mission
                     else mavlink.MISSION_STATE_PAUSED)
        else:
            state = (mavlink.MISSION_STATE_NOT_STARTED if phase is Phase.GROUND
                     else mavlink.MISSION_STATE_COMPLETE)
        total = 65535 if n <= 0 and not self.profile.home_item else max(n, 0)
        mode = 1 if self.in_mission_mode else 0
        return mavlink.MAVLink_mission_current_message(self.current, total, state, mode)

    def _position(self) -> Message:
        f, h = self.flight, self.flight.home
        return mavlink.MAVLink_global_position_int_message(
            int(f.t_s * 1000) & 0xFFFFFFFF, round(f.lat * 1e7), round(f.lon * 1e7),
            round(f.alt * 1000), round((f.alt - h.alt_amsl_m) * 1000),
            *(round(v * 100) for v in f.velocity_ned), 65535)

    def _extended_sys_state(self) -> Message:
        vtol = (mavlink.MAV_VTOL_STATE_MC if self.firmware is Firmware.ARDUPILOT
                else mavlink.MAV_VTOL_STATE_UNDEFINED)  # as ArduCopter SITL reports it
        return mavlink.MAVLink_extended_sys_state_message(vtol, self.flight.landed_state)

    def _message(self, name: str, now: float) -> Message | None:
        if name == "HEARTBEAT":
            return self._heartbeat(now)
        if name == "MISSION_CURRENT":
            return self._mission_current()
        if name == "GLOBAL_POSITION_INT":
            return self._position()
        if name == "EXTENDED_SYS_STATE":
            return self._extended_sys_state()
        if name == "HOME_POSITION":
            return self._home_position() if self._home is not None else None
        if name in _TERRAIN_STREAMS:
            return self._terrain_message(name, now)
        return self._health_message(name, now)

    # --- health (SYS_STATUS, GPS, battery, estimator) ------------------------------------
    def _health(self, now: float) -> HealthState:
        f = self.flight
        north, east, _ = f.velocity_ned
        booting = self.booting(now)
        fix = health.gps_fix_type(booting=booting, position_ok=self.position_ok(now),
                                  best=GPS_FIXES[self.config.gps_fix])
        return HealthState(
            time_s=0.0 if self._epoch is None else now - self._epoch, fix_type=fix,
            position_ok=self.position_ok(now), arming_ok=self._prearm_refusal(now) is None,
            battery_low=self._battery_low(), lat_deg=f.lat, lon_deg=f.lon, alt_amsl_m=f.alt,
            ground_speed_m_s=math.hypot(north, east),
            course_deg=math.degrees(math.atan2(east, north)) % 360.0)

    def _health_message(self, name: str, now: float) -> Message:
        h = self._health(now)
        if name == "SYS_STATUS":
            return health.sys_status(h, self.battery,
                                     ardupilot=self.firmware is Firmware.ARDUPILOT)
        if name == "GPS_RAW_INT":
            return health.gps_raw_int(h)
        if name == "BATTERY_STATUS":
            return health.battery_status(self.battery, low=h.battery_low)
        if name == EKF:
            return health.ekf_status_report(h, booting=self.booting(now))
        assert name == ESTIMATOR, name
        return health.estimator_status(h)

    def _battery_low(self) -> bool:
        """Below the low-voltage threshold (ArduPilot BATT_LOW_VOLT, PX4 BAT_LOW_THR)."""
        if self.firmware is Firmware.ARDUPILOT:
            low = self.params["BATT_LOW_VOLT"]
            return low > 0 and self.battery.volts < low
        if self.firmware is Firmware.PX4:
            return self.battery.pct / 100.0 < self.params["BAT_LOW_THR"]
        return False

    def _prearm_refusal(self, now: float) -> str | None:
        """The pre-arm check that fails now (GPS, battery), as the firmware words it."""
        ardupilot = self.firmware is Firmware.ARDUPILOT
        if ardupilot and self.params["ARMING_CHECK"] == 0:
            return None
        if not self._gps_usable and not self.booting(now):
            return "PreArm: GPS 1: Bad fix" if ardupilot else "Preflight Fail: GPS fix too low"
        if ardupilot and self._battery_low():  # AP_BattMonitor arming_checks, low_voltage
            return "PreArm: Battery 1 low voltage failsafe"
        return None

    # --- parameters ----------------------------------------------------------------------
    def _disarm_delay_s(self) -> float:
        """DISARM_DELAY / COM_DISARM_PRFLT once a ground station set it, else the config's
        (which may be fractional, unlike ArduPilot's whole seconds)."""
        name = self._disarm_param
        if name is None or self.params[name] == self._disarm_initial:
            return self.config.disarm_delay_s
        return max(self.params[name], 0.0)

    def _stat_runtime(self, sim_dt: float) -> list[Message]:
        """ArduPilot's AP_Stats: STAT_RUNTIME saved (and sent, unasked) every 30 s."""
        self._runtime_s += sim_dt
        if self.firmware is not Firmware.ARDUPILOT or \
                self._runtime_s - self._flushed_s < _STAT_FLUSH_S:
            return []
        self._flushed_s = self._runtime_s
        return [self.params.set_internal("STAT_RUNTIME", math.floor(self._runtime_s))]

    def _ground_at(self, lat_deg: float, lon_deg: float) -> float | None:
        """SITL's ground: flat at the boot altitude, shifted by the terrain's rise from the
        boot point (``Aircraft::ground_height_difference``), so a home far from the DEM
        still boots on its own ground."""
        boot, terrain = self.config.home, self.config.terrain
        if terrain is None:
            return boot.alt_amsl_m
        here = terrain.height_at(lat_deg, lon_deg)
        there = terrain.height_at(boot.lat_deg, boot.lon_deg)
        if not (math.isfinite(here) and math.isfinite(there)):
            return boot.alt_amsl_m
        return boot.alt_amsl_m + (here - there)

    def on_tick(self, now: float) -> list[Message]:
        self._clock(now)
        out = self.server.on_tick(now)
        self._mission_changed()
        out += self._home_news
        self._home_news = []
        if not self._booted and not self.booting(now):
            self._booted = True
            if self.firmware is Firmware.ARDUPILOT:
                out.append(self._text("ArduPilot Ready", 6))
            self._last.pop("HEARTBEAT", None)  # say STANDBY at once
        out += self._fly(now)
        out += self.params.on_tick()
        if self.terrain_db is not None and self.streams.due_every(
                "TERRAIN_UPDATE", _TERRAIN_UPDATE_S, now):
            self._terrain_update(now)
        for name in STREAMS:
            if self.streams.offers(name) and self.streams.due(name, now):
                msg = self._message(name, now)
                out += [msg] if msg is not None else []
        return out

    # --- flight --------------------------------------------------------------------------
    def _fly(self, now: float) -> list[Message]:
        dt = 0.0 if self._tick_at is None else max(0.0, now - self._tick_at)
        self._tick_at = now
        sim_dt = dt * self.config.speedup
        self.battery.step(sim_dt, armed=self.armed)
        out = self._stat_runtime(sim_dt) if not self.booting(now) else []
        if self.flight.phase is Phase.MISSION:
            out += self._step(sim_dt, now)
        if self.armed:
            out += self._auto_disarm(now, sim_dt)
        return out

    def _step(self, sim_dt: float, now: float) -> list[Message]:
        out = []
        reached = self.flight.step(sim_dt)
        if self.flight.hit is not None:  # SITL's text (MAV_SEVERITY_INFO, velocity_ef.z)
            out.append(self._text(f"SIM Hit ground at {self.flight.hit:f} m/s", 6))
            self.flight.hit = None
        landed = self.flight.phase is Phase.LANDED
        if landed:
            self._landed_s = 0.0
        if not self._flying_mission:
            return out
        for seq in reached:
            item = self.flight.items[seq]
            if (landed and seq == reached[-1] and not self.profile.reports_land_reached
                    and item.command == NAV_LAND):
                continue  # ArduCopter ends a LAND by disarming, without ITEM_REACHED (an
                # RTL it reports reached, then lands: measured on SITL)
            if (item.command == NAV_LOITER_UNLIM and not self.profile.reports_land_reached):
                continue  # nor does it ever complete a LOITER_UNLIM
            self.reached.append(seq)
            out.append(mavlink.MAVLink_mission_item_reached_message(seq))
            if self.firmware is Firmware.ARDUPILOT and item.command == NAV_WAYPOINT:
                out.append(self._text(f"Reached command #{seq}", 6))
        self.current = min(self.flight.seq, max(len(self.server.mission) - 1, 0))
        if reached:
            out.append(self._mission_current())
        if self.flight.terrain_missing:
            out += self._terrain_failsafe(now)
        return out

    def _auto_disarm(self, now: float, sim_dt: float) -> list[Message]:
        if self._landed_s is not None and self.flight.phase is Phase.LANDED:
            self._landed_s += sim_dt
            if self._landed_s >= self.profile.land_disarm_s:
                return self._disarm(now, "landing")
            return []
        delay = self._disarm_delay_s()
        if not (self.flight.on_ground and self.profile.ground_disarm and delay > 0):
            return []
        self._ground_s += sim_dt
        if self._ground_s >= delay:
            return self._disarm(now, "auto preflight disarming")
        return []

    @property
    def landed_state(self) -> int:
        """MAV_LANDED_STATE, as EXTENDED_SYS_STATE reports it."""
        return self.flight.landed_state

    # --- terrain (ArduPilot AP_Terrain) --------------------------------------------------
    def _terrain_position(self) -> VehiclePosition | None:
        """Where the vehicle is, for the terrain database; None without a position yet
        (``send_request`` and ``update`` wait for ``ahrs.get_location``)."""
        f, home = self.flight, self._home
        if home is None:
            return None
        return VehiclePosition(round(f.lat * 1e7), round(f.lon * 1e7), f.alt, home)

    def _terrain_datum(self, lat_deg: float, lon_deg: float) -> float | None:
        assert self.terrain_db is not None
        return self.terrain_db.follow_datum(round(lat_deg * 1e7), round(lon_deg * 1e7),
                                            self.flight.home)

    def _terrain_update(self, now: float) -> None:
        here = self._terrain_position()
        if here is not None and self.terrain_db is not None:
            self.terrain_db.update(here, self.server.mission, self.server.version)

    def _terrain_message(self, name: str, now: float) -> Message | None:
        """One pass of the EXTRA3 stream's MSG_TERRAIN_REPORT / MSG_TERRAIN_REQUEST."""
        here = self._terrain_position()
        if self.terrain_db is None or here is None:
            return None
        if name == "TERRAIN_REPORT":
            return self.terrain_db.report(here.lat_e7, here.lon_e7, here, extrapolate=True)
        return self.terrain_db.request(now, here.lat_e7, here.lon_e7)

    def _on_terrain(self, msg: Message) -> list[Message]:
        """TERRAIN_DATA is stored; TERRAIN_CHECK gets a TERRAIN_REPORT for its point
        (``AP_Terrain::handle_terrain_check``, no extrapolation)."""
        if self.terrain_db is None:
            return []
        if msg.get_type() == "TERRAIN_DATA":
            self.terrain_db.on_data(msg)
            return []
        here = self._terrain_position()
        return [self.terrain_db.report(msg.lat, msg.lon, here, extrapolate=False)]

    def _terrain_refusal(self) -> str | None:
        """``AP_Arming::terrain_checks``: only a mission with terrain-frame items needs the
        database (``AP_Mission::contains_terrain_alt_items``)."""
        if not any(item.positional and item.frame in _TERRAIN_FRAMES
                   for item in self.server.mission):
            return None
        if self.terrain_db is None:
            return "terrain disabled"
        return None if self.terrain_db.ready() else "waiting for terrain data"

    def _terrain_failsafe(self, now: float) -> list[Message]:
        """``Copter::failsafe_terrain_on_event``: disarm on the ground, else RTL."""
        self.flight.terrain_missing = False
        out = [self._text("Failsafe: Terrain data missing", 2)]
        if self.flight.on_ground:
            return [*out, *self._disarm(now, "terrain failsafe")]
        return [*out, *self._set_mode(RTL, now)[1]]
