"""``SimVehicle``: heartbeat, mission protocol, commands and a kinematic flight, no sockets.

Beyond the mission protocol the vehicle behaves as its firmware does on a real link (measured
on ArduCopter and ArduPlane SITL, read in the PX4 source, or the MAVLink spec for the
generic profile). Every such fact is data in ``gcs_planner.vehicles`` (the vehicle's
``facts``, picked by firmware and airframe); this package only follows it:

- Boot: for ``SimConfig.boot_s`` after it first sees the clock the HEARTBEAT says
  MAV_STATE_BOOT, and ArduPilot answers MISSION_COUNT with NO_SPACE ("Only 0 items are
  supported"); then STANDBY.
- Arming: refused for ``prearm_s`` (no position estimate yet) with the firmware's STATUSTEXT;
  ArduCopter will not arm in AUTO, RTL or LAND, ArduPlane not in RTL. Armed on the ground
  without taking off a copter disarms itself after ``disarm_delay_s`` of simulated time
  (DISARM_DELAY, COM_DISARM_PRFLT), and each after landing (PX4 COM_DISARM_LAND, ArduPlane
  LAND_DISARMDELAY).
- Modes: HEARTBEAT ``custom_mode`` is always the current mode. ArduCopter in AUTO on the
  ground does not take off by itself (zero throttle) until MAV_CMD_MISSION_START; PX4 and
  ArduPlane take off when armed in their mission mode; the generic vehicle flies on
  MISSION_START. ArduPlane ends a mission by switching to RTL.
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
- Kinematics per airframe: a copter climbs in place, flies straight legs and hovers
  (``flight.Flight``); a plane takes off along its heading, flies its airspeed and circles
  where a copter would hover (``plane.PlaneFlight``).
"""

from __future__ import annotations

import math

from gcs_planner.link.mav import Message, Peer, addressed_to, mavlink
from gcs_planner.link.sim.arming import ArmingControl
from gcs_planner.link.sim.commands import CommandHandling
from gcs_planner.link.sim.config import SimConfig
from gcs_planner.link.sim.core import FORCE_ARM
from gcs_planner.link.sim.flight import Phase
from gcs_planner.link.sim.modes import ModeControl
from gcs_planner.link.sim.reports import Reporting
from gcs_planner.link.sim.streams import STREAMS
from gcs_planner.link.sim.terrain_hooks import TerrainHooks
from gcs_planner.mission.commands import NAV_LAND, NAV_LOITER_UNLIM, NAV_WAYPOINT
from gcs_planner.vehicles.ardupilot_modes import CopterMode

__all__ = ["SimConfig", "SimVehicle", "FORCE_ARM", "RTL"]

RTL = CopterMode.RTL  # what the terrain failsafe of a copter switches to
_STAT_FLUSH_S = 30.0  # AP_Stats saves STAT_RUNTIME every 30 simulated s (SITL: each ~31 s)


class SimVehicle(CommandHandling, ModeControl, ArmingControl, Reporting, TerrainHooks):
    """The vehicle side of MAVLink, driven by ``on_message(msg, now)``/``on_tick(now)``.

    Both return the messages the vehicle sends; ``now`` is the caller's clock in seconds,
    so the same object runs on a fake clock in tests or behind ``SimServer`` on a socket.
    The vehicle powers on at the first ``now`` it is given.
    """

    # --- messages in ---------------------------------------------------------------------
    def on_message(self, msg: Message, now: float) -> list[Message]:
        self._clock(now)
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            return self._on_heartbeat(msg, now)
        if self.server.handles(msg):
            return self._on_mission_message(msg, now)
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

    def _on_mission_message(self, msg: Message, now: float) -> list[Message]:
        refusal = self.facts.reports.boot_upload_text
        if msg.get_type() == "MISSION_COUNT" and refusal is not None and self.booting(now):
            # AP_Mission not initialised yet
            return [self._text(refusal, 6),
                    self.server._ack(Peer(msg.get_srcSystem(), msg.get_srcComponent()),
                                     mavlink.MAV_MISSION_NO_SPACE)]
        out = self.server.on_message(msg, now)
        self._mission_changed()
        return out + self._list_totals()

    def _on_heartbeat(self, msg: Message, now: float) -> list[Message]:
        peer = Peer(msg.get_srcSystem(), msg.get_srcComponent())
        if msg.type != mavlink.MAV_TYPE_GCS or peer in self.gcs_seen:
            return []
        self.gcs_seen.add(peer)  # answer a new GCS at once instead of within 1 s
        self._last["HEARTBEAT"] = now
        return [self._heartbeat(now)]

    def _on_command(self, msg: Message, now: float) -> list[Message]:
        if msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            return self._on_arm(msg, now)
        if msg.command == mavlink.MAV_CMD_DO_SET_MODE:
            return self._on_do_set_mode(msg, now)
        return self._on_other_command(msg, now)

    def _list_totals(self) -> list[Message]:
        """FENCE_TOTAL and RALLY_TOTAL follow the stored lists, as ArduPilot sets them
        (``set_and_save``, each change sent to the ground stations unasked)."""
        out = []
        for name, total in (("FENCE_TOTAL", self.server.fence.total),
                            ("RALLY_TOTAL", self.server.rally.total)):
            if name in self.params and self.params[name] != total:
                out.append(self.params.set_internal(name, total))
        return out

    def _mission_changed(self) -> None:
        if self.server.version != self._version:
            self._version = self.server.version
            if not self.flying:
                self.current = self._first_seq()
        self._sync_home_row()

    # --- time ----------------------------------------------------------------------------
    def on_tick(self, now: float) -> list[Message]:
        self._clock(now)
        out = self.server.on_tick(now)
        self._mission_changed()
        out += self._list_totals() + self._home_news
        self._home_news = []
        if not self._booted and not self.booting(now):
            self._booted = True
            if self.facts.reports.ready_text is not None:
                out.append(self._text(self.facts.reports.ready_text, 6))
            self._last.pop("HEARTBEAT", None)  # say STANDBY at once
        out += self._fly(now)
        out += self.params.on_tick()
        self._terrain_update(now)
        for name in STREAMS:
            if self.streams.offers(name) and self.streams.due(name, now):
                msg = self._message(name, now)
                out += [msg] if msg is not None else []
        return out

    def _stat_runtime(self, sim_dt: float) -> list[Message]:
        """ArduPilot's AP_Stats: STAT_RUNTIME saved (and sent, unasked) every 30 s."""
        self._runtime_s += sim_dt
        name = self.facts.params.runtime
        if name is None or self._runtime_s - self._flushed_s < _STAT_FLUSH_S:
            return []
        self._flushed_s = self._runtime_s
        return [self.params.set_internal(name, math.floor(self._runtime_s))]

    # --- flight --------------------------------------------------------------------------
    def _fly(self, now: float) -> list[Message]:
        dt = 0.0 if self._tick_at is None else max(0.0, now - self._tick_at)
        self._tick_at = now
        sim_dt = dt * self.config.speedup
        self.battery.step(sim_dt, armed=self.armed)
        out = self._stat_runtime(sim_dt) if not self.booting(now) else []
        if self.flight.phase is Phase.MISSION or self.flight.moves_in_hold:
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
        out += self._reached(reached, landed)
        self.current = min(self.flight.seq, max(len(self.server.mission) - 1, 0))
        if reached:
            out.append(self._mission_current())
        if self.flight.terrain_missing:
            out += self._terrain_failsafe(now)
        elif (not self.completed and self.flight.phase is Phase.HOLD
              and self.flight.seq >= len(self.flight.items)):
            out += self._mission_complete(now)
        return out

    def _reached(self, reached: list[int], landed: bool) -> list[Message]:
        """MISSION_ITEM_REACHED (and the firmware's text) for the items reached."""
        reports, out = self.facts.reports, []
        for seq in reached:
            item = self.flight.items[seq]
            if (landed and seq == reached[-1] and not reports.reports_land_reached
                    and item.command == NAV_LAND):
                continue  # ArduPilot ends a LAND by disarming, without ITEM_REACHED (an
                # RTL it reports reached, then lands: measured on SITL)
            if item.command == NAV_LOITER_UNLIM and not reports.reports_land_reached:
                continue  # nor does it ever complete a LOITER_UNLIM
            self.reached.append(seq)
            out.append(mavlink.MAVLink_mission_item_reached_message(seq))
            if reports.reached_text is not None and item.command == NAV_WAYPOINT:
                out.append(self._text(reports.reached_text.format(seq=seq), 6))
        return out
