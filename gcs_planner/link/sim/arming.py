"""Arming and disarming the simulated vehicle as its firmware does (``vehicles`` ``Arming``):
the pre-arm checks and their texts, home on arming, the automatic disarms."""

from __future__ import annotations

import math

from gcs_planner.link.mav import Message
from gcs_planner.link.sim.core import FORCE_ARM, VehicleCore, whole
from gcs_planner.link.sim.flight import Phase

__all__ = ["ArmingControl"]


class ArmingControl(VehicleCore):
    """MAV_CMD_COMPONENT_ARM_DISARM, and the disarms the vehicle decides itself."""

    def _on_arm(self, msg: Message, now: float) -> list[Message]:
        if not math.isfinite(msg.param1):
            return [self._ack(msg, "DENIED")]
        if msg.param1 < 0.5:
            return self._on_disarm(msg, now)
        if self.armed:
            return [self._ack(msg, "ACCEPTED")]
        refusal = self._arm_refusal(now, whole(msg.param2) == FORCE_ARM)
        if refusal is not None:
            return [self._ack(msg, self.facts.arming.refused_result), *refusal]
        return [self._ack(msg, "ACCEPTED"), *self._arm(now)]

    def _arm_refusal(self, now: float, forced: bool) -> list[Message] | None:
        """The STATUSTEXT refusing to arm now, in the order the firmware checks; None: it
        may arm (``forced``: the pre-arm and position checks are skipped)."""
        a = self.facts.arming
        prearm = None if forced else self._prearm_refusal(now)
        if prearm is not None:
            return [self._text(prearm, 2)]
        if not forced and not self.position_ok(now):
            return [self._text(a.no_position_text, 2)]
        mode = self.facts.modes.mode(self.mode)
        if (a.needs_mission_text is not None and self.mode == self.facts.modes.mission
                and not self._mission_items()):
            return [self._text(a.needs_mission_text, 2)]
        if mode is not None and not mode.armable and a.not_armable_text is not None:
            # ArduCopter AUTO_OPTIONS "allow arming" is off
            return [self._text(a.not_armable_text.format(name=mode.label), 2)]
        if a.terrain_checks and not forced and (refusal := self._terrain_refusal()) is not None:
            return [self._text(f"Arm: {refusal}", 2)]
        return None

    def _prearm_refusal(self, now: float) -> str | None:
        """The pre-arm check that fails now (GPS, battery), as the firmware words it; none
        with ArduPilot's ARMING_CHECK 0."""
        a, check = self.facts.arming, self.facts.params.arming_check
        if check is not None and self.params[check] == 0:
            return None
        if not self._gps_usable and not self.booting(now):
            return a.gps_text
        if a.battery_text is not None and self._battery_low():  # AP_BattMonitor arming_checks
            return a.battery_text
        return None

    def _battery_low(self) -> bool:
        """Below the low threshold (ArduPilot BATT_LOW_VOLT volts, PX4 BAT_LOW_THR charge)."""
        rule = self.facts.arming.battery
        if rule is None:
            return False
        low = self.params[rule.param]
        if rule.volts:
            return low > 0 and self.battery.volts < low
        return self.battery.pct / 100.0 < low

    def _arm(self, now: float) -> list[Message]:
        a = self.facts.arming
        self.armed, self.auto_armed = True, False
        self._ground_s, self._landed_s = 0.0, None
        out: list[Message] = []
        if a.home_on_arm or self._home is None:
            # Home moves to where it arms: AP_Arming_Copter::arm (set_home_to_current_location
            # unless home is locked), PX4 Commander::arm (setHomePosition unless set manually)
            out.append(self._set_home())
            self._home_news = []
        if a.armed_text is not None:
            out.append(self._text(a.armed_text, 6))
        out += self._follow_mode(now)  # in the mission mode PX4 and ArduPlane take off
        self._last["HEARTBEAT"] = now
        return [*out, self._heartbeat(now)]

    def _on_disarm(self, msg: Message, now: float) -> list[Message]:
        if not self.armed:
            return [self._ack(msg, "ACCEPTED")]
        if not self.flight.on_ground and whole(msg.param2) != FORCE_ARM:
            return [self._ack(msg, self.facts.arming.disarm_refused_result)]
        return [self._ack(msg, "ACCEPTED"), *self._disarm(now, "command")]

    def _disarm(self, now: float, why: str) -> list[Message]:
        """Disarm (``why``: "command", or why it disarms itself); ArduCopter resets its
        mission to the first item (SITL: "Mission: 1", MISSION_CURRENT before HEARTBEAT)."""
        a = self.facts.arming
        self.armed = self.auto_armed = self.mission_started = False
        self._ground_s, self._landed_s = 0.0, None
        if self.flying:  # forced in the air: it falls; the simulator puts it down
            self.flight.phase = Phase.LANDED
        out: list[Message] = []
        if a.disarmed_text is not None:
            out.append(self._text(a.disarmed_text, 6))
        if a.auto_disarm_text is not None and why != "command":
            out.append(self._text(a.auto_disarm_text.format(why=why), 6))
        if a.disarm_resets_mission:
            self.current, self.completed = self._first_seq(), False
            out.append(self._mission_current())
        self._last["HEARTBEAT"] = now
        return [*out, self._heartbeat(now)]

    def _disarm_delay_s(self) -> float:
        """DISARM_DELAY / COM_DISARM_PRFLT once a ground station set it, else the config's
        (which may be fractional, unlike ArduPilot's whole seconds)."""
        name = self._disarm_param
        if name is None or self.params[name] == self._disarm_initial:
            return self.config.disarm_delay_s
        return max(self.params[name], 0.0)

    def _auto_disarm(self, now: float, sim_dt: float) -> list[Message]:
        """Disarm after a landing (``land_disarm_s``), or armed on the ground without taking
        off for the disarm delay (where the firmware does)."""
        a = self.facts.arming
        if self._landed_s is not None and self.flight.phase is Phase.LANDED:
            self._landed_s += sim_dt
            if self._landed_s >= a.land_disarm_s:
                return self._disarm(now, "landing")
            return []
        delay = self._disarm_delay_s()
        if not (self.flight.on_ground and a.ground_disarm and delay > 0):
            return []
        self._ground_s += sim_dt
        if self._ground_s >= delay:
            return self._disarm(now, "auto preflight disarming")
        return []
