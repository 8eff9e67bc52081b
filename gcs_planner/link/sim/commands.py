"""COMMAND_LONGs besides arming and modes: MISSION_START as each firmware takes it
(``vehicles`` ``MissionStart``), the current item, message intervals and requests."""

from __future__ import annotations

import math
from collections.abc import Callable

from gcs_planner.link.mav import Message, mavlink
from gcs_planner.link.sim.core import VehicleCore, whole
from gcs_planner.link.sim.flight import Phase
from gcs_planner.link.sim.streams import MESSAGE_NAMES
from gcs_planner.vehicles.conduct import MissionStart

__all__ = ["CommandHandling"]


class CommandHandling(VehicleCore):
    """MISSION_START, DO_SET_MISSION_CURRENT, SET_MESSAGE_INTERVAL, REQUEST_MESSAGE."""

    def _on_other_command(self, msg: Message, now: float) -> list[Message]:
        cmd = msg.command
        if cmd == mavlink.MAV_CMD_MISSION_START:
            return self._on_mission_start(msg, now)
        if cmd == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            return [self._ack(msg, self.streams.set_interval(whole(msg.param1), msg.param2))]
        if cmd == mavlink.MAV_CMD_DO_SET_MISSION_CURRENT:
            if self.config.legacy_set_current:
                return [self._ack(msg, "UNSUPPORTED")]
            ok, out = self._set_current(whole(msg.param1))
            return [self._ack(msg, "ACCEPTED" if ok else "DENIED"), *out]
        wanted = whole(msg.param1)
        if cmd == mavlink.MAV_CMD_GET_HOME_POSITION or (
                cmd == mavlink.MAV_CMD_REQUEST_MESSAGE
                and wanted == mavlink.MAVLINK_MSG_ID_HOME_POSITION):
            # SITL: ACCEPTED, but no HOME_POSITION until its home is set
            home = [self._home_position()] if self._home is not None else []
            return [self._ack(msg, "ACCEPTED"), *home]
        if cmd == mavlink.MAV_CMD_REQUEST_MESSAGE:
            name = MESSAGE_NAMES.get(wanted)
            if name is None or not self.streams.offers(name):  # SITL: FAILED (MSG_LAST)
                return [self._ack(msg, self.facts.reports.unknown_message_result)]
            answer = self._message(name, now)  # sent once, as the firmware does
            return [self._ack(msg, "ACCEPTED"), *([answer] if answer is not None else [])]
        return [self._ack(msg, "UNSUPPORTED")]

    def _set_current(self, seq: int) -> tuple[bool, list[Message]]:
        if not 0 <= seq < len(self.server.mission):
            return False, [self._text("WP CURR CMD: Not in list")]
        self.current = seq
        if self.flight.phase is Phase.MISSION and self._flying_mission:
            self.flight.seq = seq
        return True, [self._mission_current()]

    # --- MISSION_START -------------------------------------------------------------------
    def _on_mission_start(self, msg: Message, now: float) -> list[Message]:
        starts: dict[MissionStart, Callable[[Message, float], list[Message]]] = {
            MissionStart.AUTO: self._start_in_auto,
            MissionStart.MODE_AND_ARM: self._start_mode_and_arm,
            MissionStart.ARMED_FIRST: self._start_armed,
        }
        return starts[self.facts.mode_rules.mission_start](msg, now)

    def _flying_the_mission(self) -> bool:
        return self.flight.phase is Phase.MISSION and self._flying_mission

    def _start_in_auto(self, msg: Message, now: float) -> list[Message]:
        """ArduPilot (GCS_MAVLINK_Copter::handle_MAV_CMD_MISSION_START): AUTO, then
        auto-armed; the first and last item (param1, param2) are not supported."""
        if msg.param1 != 0 or msg.param2 != 0:
            return [self._ack(msg, "DENIED")]
        mission_mode = self.facts.modes.mission
        assert mission_mode is not None
        result, out = self._set_mode(mission_mode, now)
        if result != "ACCEPTED":
            return [self._ack(msg, result), *out]
        self.auto_armed = self.armed  # disarmed: nothing flies (and AUTO is not armable)
        if self.armed and self.in_mission_mode and not self._flying_the_mission():
            self._fly_mission()
        return [self._ack(msg, "ACCEPTED"), *out]

    def _start_mode_and_arm(self, msg: Message, now: float) -> list[Message]:
        """PX4 (Commander VEHICLE_CMD_MISSION_START): mission mode and arm, or refuse."""
        n = self._mission_items()
        if not n:
            return [self._ack(msg, "DENIED"), self._text("Mission start denied! No valid "
                                                         "mission", 2)]
        if not (math.isfinite(msg.param1) and -1 <= msg.param1 < n):
            return [self._ack(msg, "DENIED")]
        mission_mode = self.facts.modes.mission
        assert mission_mode is not None
        result, out = self._set_mode(mission_mode, now)
        if result == "ACCEPTED" and not self.armed:
            if self._arm_refusal(now, forced=False) is None:
                out += self._arm(now)
            else:
                result = "TEMPORARILY_REJECTED"
        if result != "ACCEPTED":
            return [self._ack(msg, "TEMPORARILY_REJECTED"), *out,
                    self._text("Mission start denied", 2)]
        if not self._flying_the_mission():
            self._fly_mission()
        return [self._ack(msg, "ACCEPTED"), *out]

    def _start_armed(self, msg: Message, now: float) -> list[Message]:
        """The spec's generic vehicle: starts the mission once armed (no modes)."""
        if not self.armed:
            return [self._ack(msg, "FAILED"), self._text("Arm first")]
        if not self.mission:
            return [self._ack(msg, "FAILED"), self._text("No mission")]
        self.mission_started = True
        self._fly_mission()
        self._last["HEARTBEAT"] = now
        return [self._ack(msg, "ACCEPTED"), self._heartbeat(now)]
