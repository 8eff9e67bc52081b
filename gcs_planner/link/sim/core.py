"""``VehicleCore``: the simulated vehicle's state, clock, home and position estimate.

The behaviour is split over mixins that share this state (``SimVehicle`` puts them
together): ``modes`` (mode changes), ``arming``, ``commands`` (COMMAND_LONG, mission start),
``reports`` (the messages it sends) and ``terrain_hooks`` (ArduPilot's AP_Terrain). What
differs per firmware and airframe is never decided here by name: it is read from the
vehicle's facts (``self.facts``, a ``gcs_planner.vehicles.FirmwareProfile``).
"""

from __future__ import annotations

import math

from gcs_planner.link.mav import Message, Peer, mavlink
from gcs_planner.link.sim.config import SimConfig
from gcs_planner.link.sim.fence_store import list_storage
from gcs_planner.link.sim.flight import Flight, Phase
from gcs_planner.link.sim.health import GPS_FIXES, Battery
from gcs_planner.link.sim.kinematics import flight_for
from gcs_planner.link.sim.mission_server import MissionServer
from gcs_planner.link.sim.params import ParamTable
from gcs_planner.link.sim.profiles import VehicleProfile
from gcs_planner.link.sim.streams import Streams
from gcs_planner.link.sim.terrain import TerrainDatabase
from gcs_planner.mission.commands import FRAME_GLOBAL, NAV_WAYPOINT
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Firmware, Home
from gcs_planner.vehicles.airframes import Airframe
from gcs_planner.vehicles.mission_commands import command_table
from gcs_planner.vehicles.profile import FirmwareProfile

__all__ = ["VehicleCore", "FORCE_ARM", "whole"]

FORCE_ARM = 21196  # COMPONENT_ARM_DISARM param2: skip the pre-arm checks


def whole(value: float) -> int:
    """A command param as an integer; -1 for NaN or infinity (never a valid choice here)."""
    return int(value) if math.isfinite(value) else -1


def _param_overrides(c: SimConfig) -> dict[str, float]:
    """The table values the simulator's own settings give (disarm delay, ids, terrain)."""
    names = c.facts.params
    values = ((names.disarm_delay, c.disarm_delay_s), (names.system, c.system),
              (names.component, c.component),
              (names.terrain_enable, 1 if c.has_terrain_database else 0),
              (names.terrain_spacing, c.terrain_spacing_m))
    return {name: float(value) for name, value in values if name is not None}


class VehicleCore:
    """State shared by the simulated vehicle's parts (see the module docstring)."""

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = c = config if config is not None else SimConfig()
        self.facts: FirmwareProfile = c.facts
        self.me = Peer(c.system, c.component)
        plane = self.facts.airframe is Airframe.PLANE
        self.server = MissionServer(
            c.profile, self.me, capacity=c.capacity, list_bytes=list_storage(plane),
            commands=command_table(c.profile.firmware, plane=True) if plane else None)
        self.server.busy_check = lambda: self.flying
        self.flight: Flight = flight_for(self.facts, c.home, terrain=c.terrain,
                                         heading_deg=c.heading_deg)
        self.armed = False
        self.mode = self.facts.modes.initial
        self.auto_armed = False  # ArduCopter: AUTO flies only after MISSION_START (throttle)
        self.mission_started = False  # generic: MISSION_START given (AUTO_ENABLED flag)
        self.completed = False  # the mission ran to its end (MISSION_STATE_COMPLETE)
        self.current = self._first_seq()
        self.reached: list[int] = []  # as reported with MISSION_ITEM_REACHED
        self.gcs_seen: set[Peer] = set()
        self.streams = Streams(c)
        self.intervals = self.streams.intervals  # requested period (s), None = off
        self._version = self.server.version
        self._last = self.streams.last
        self.params = ParamTable(self.facts.params, overrides=_param_overrides(c))
        self._disarm_param = self.facts.params.disarm_delay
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
        """The mission-protocol profile the vehicle was configured with."""
        return self.config.profile

    @property
    def firmware(self) -> Firmware:
        return self.facts.firmware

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
        mission_mode = self.facts.modes.mission
        return self.mission_started or (mission_mode is not None and self.mode == mission_mode)

    @property
    def home(self) -> Home | None:
        """The vehicle's home (HOME_POSITION, RTL, relative altitudes): where it was when it
        first had a position, then where it last armed; None before it has a position."""
        return self._home

    @property
    def landed_state(self) -> int:
        """MAV_LANDED_STATE, as EXTENDED_SYS_STATE reports it."""
        return self.flight.landed_state

    def _first_seq(self) -> int:
        return 1 if self.facts.home_item else 0

    def _mission_items(self) -> int:
        """Items of the mission proper (without ArduPilot's home row)."""
        n = len(self.server.mission)
        return n - 1 if self.facts.home_item and n else n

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
        if not (self.facts.home_item and mission):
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

    # --- messages ------------------------------------------------------------------------
    def _ack(self, msg: Message, result: str) -> Message:
        return mavlink.MAVLink_command_ack_message(
            msg.command, getattr(mavlink, "MAV_RESULT_" + result), 0, 0, msg.get_srcSystem(),
            msg.get_srcComponent())

    def _text(self, text: str, severity: int = 4) -> Message:
        return mavlink.MAVLink_statustext_message(severity, text.encode()[:50])

    # --- provided by the other parts (SimVehicle's mixins) --------------------------------
    def _heartbeat(self, now: float) -> Message:
        raise NotImplementedError

    def _home_position(self) -> Message:
        raise NotImplementedError

    def _mission_current(self) -> Message:
        raise NotImplementedError

    def _message(self, name: str, now: float) -> Message | None:
        raise NotImplementedError

    def _set_mode(self, mode: int, now: float) -> tuple[str, list[Message]]:
        raise NotImplementedError

    def _follow_mode(self, now: float) -> list[Message]:
        raise NotImplementedError

    def _fly_mission(self) -> None:
        raise NotImplementedError

    def _arm(self, now: float) -> list[Message]:
        raise NotImplementedError

    def _arm_refusal(self, now: float, forced: bool) -> list[Message] | None:
        raise NotImplementedError

    def _disarm(self, now: float, why: str) -> list[Message]:
        raise NotImplementedError

    def _prearm_refusal(self, now: float) -> str | None:
        raise NotImplementedError

    def _battery_low(self) -> bool:
        raise NotImplementedError

    def _terrain_datum(self, lat_deg: float, lon_deg: float) -> float | None:
        raise NotImplementedError

    def _terrain_refusal(self) -> str | None:
        raise NotImplementedError

    def _terrain_message(self, name: str, now: float) -> Message | None:
        raise NotImplementedError
