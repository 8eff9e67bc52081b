"""Flight modes of the simulated vehicle: DO_SET_MODE and SET_MODE, the checks a mode change
passes (``vehicles`` ``ModeTable`` and ``ModeRules``), and what the flight does in each mode."""

from __future__ import annotations

import math

from gcs_planner.link.mav import Message, mavlink
from gcs_planner.link.sim.core import VehicleCore, whole
from gcs_planner.mission.commands import (
    FRAME_GLOBAL,
    NAV_LAND,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_VTOL_TAKEOFF,
)
from gcs_planner.mission.items import MissionItem
from gcs_planner.vehicles.modes import Role

__all__ = ["ModeControl"]

_TAKEOFFS = frozenset({NAV_TAKEOFF, mavlink.MAV_CMD_NAV_TAKEOFF_LOCAL, NAV_VTOL_TAKEOFF})


class ModeControl(VehicleCore):
    """Mode changes, and the flight each mode flies."""

    def _on_do_set_mode(self, msg: Message, now: float) -> list[Message]:
        modes = self.facts.modes
        if not modes.settable:
            return [self._ack(msg, "UNSUPPORTED")]
        mode = modes.from_command(max(whole(msg.param1), 0), whole(msg.param2),
                                  whole(msg.param3))
        if mode is None:
            return [self._ack(msg, "DENIED")]
        result, out = self._set_mode(mode, now)
        return [self._ack(msg, result), *out]

    def _on_set_mode_message(self, msg: Message, now: float) -> list[Message]:
        """SET_MODE (11): the mode changes, no COMMAND_ACK comes back (measured on SITL)."""
        if (not self.facts.modes.settable
                or not msg.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED):
            return []
        return self._set_mode(int(msg.custom_mode), now)[1]

    def _set_mode(self, mode: int, now: float) -> tuple[str, list[Message]]:
        """Switch to ``mode`` as the firmware would: (MAV_RESULT name, messages)."""
        refusal = self._mode_refusal(mode, now)
        if refusal is not None:
            return self.facts.mode_rules.refused_result, refusal
        if mode == self.mode:
            return "ACCEPTED", []
        self.mode = mode
        self._last["HEARTBEAT"] = now  # the firmware sends its HEARTBEAT on a mode change
        beat = self._heartbeat(now)
        return "ACCEPTED", [beat, *self._follow_mode(now)]

    def _mode_refusal(self, mode: int, now: float) -> list[Message] | None:
        """The STATUSTEXTs refusing ``mode`` now (possibly none); None: it may engage."""
        modes, rules = self.facts.modes, self.facts.mode_rules
        spec = modes.mode(mode)
        if spec is None:
            said = modes.unknown_text(mode)
            return [] if said is None else [self._text(said[1], said[0])]
        if mode == self.mode or not (self.armed or rules.checks_disarmed):
            return None  # ArduPilot disarmed: any mode (the arming checks gate)

        def failed(reason: str, *before: Message) -> list[Message]:
            text = rules.failed_text.format(name=spec.label, reason=reason)
            return [*before, self._text(text, rules.failed_severity)]

        if spec.needs_position and not self.position_ok(now):
            return failed("requires position")
        if spec.role is Role.MISSION and rules.mission_needs_items:
            if not self._mission_items():
                return failed("init failed")
            if (rules.auto_needs_takeoff and self.flight.on_ground
                    and not self._starts_with_takeoff()):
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

    def _follow_mode(self, now: float) -> list[Message]:
        """What the flight does after a mode change (or arming in the mission mode)."""
        if self.in_mission_mode:
            if self.facts.mode_rules.mission_end_rtl and not self._mission_items():
                return self._mission_complete(now)  # ArduPlane: nothing to fly, RTL
            if self.armed and (not self.flight.on_ground or self._takes_off_in_auto()):
                self._fly_mission()
            return []
        if self.flight.on_ground:
            return []
        spec = self.facts.modes.mode(self.mode)
        role = None if spec is None else spec.role
        if role is Role.RETURN:
            self._fly_synthetic(MissionItem(seq=0, frame=FRAME_GLOBAL,
                                            command=NAV_RETURN_TO_LAUNCH))
        elif role is Role.LAND:
            self._fly_synthetic(self._land_here())
        else:
            self.flight.hold()  # GUIDED, LOITER, Hold, Position...: stop and hover (circle)
        return []

    def _mission_complete(self, now: float) -> list[Message]:
        """The mission ran out of items: ArduPlane says so and switches to RTL by itself;
        others hold where they are (still in the mission mode)."""
        self.completed = True
        rtl = self.facts.modes.rtl
        if not self.facts.mode_rules.mission_end_rtl or rtl is None:
            return []
        out = [self._text("Mission complete, changing mode to RTL", 6)]
        self.mode = rtl
        out += self._follow_mode(now)
        self._last["HEARTBEAT"] = now
        return [*out, self._heartbeat(now)]

    def _takes_off_in_auto(self) -> bool:
        """On the ground in the mission mode: PX4 and ArduPlane take off by themselves,
        ArduCopter only after MISSION_START (its throttle is at zero)."""
        return not self.facts.mode_rules.auto_waits_for_start or self.auto_armed

    def _fly_mission(self) -> None:
        self._flying_mission, self.completed = True, False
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
