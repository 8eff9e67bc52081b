"""What the simulated vehicle says about itself: HEARTBEAT, MISSION_CURRENT, positions, home
and health, shaped by its firmware's ``Reports`` and ``ModeTable`` facts."""

from __future__ import annotations

import math

from gcs_planner.link.mav import Message, mavlink
from gcs_planner.link.sim import health
from gcs_planner.link.sim.core import VehicleCore
from gcs_planner.link.sim.flight import Phase
from gcs_planner.link.sim.health import GPS_FIXES, HealthState
from gcs_planner.link.sim.streams import EKF, ESTIMATOR, TERRAIN_STREAMS

__all__ = ["Reporting"]


class Reporting(VehicleCore):
    """The messages the vehicle sends, streamed or asked for."""

    def _heartbeat(self, now: float) -> Message:
        modes = self.facts.modes
        base = (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED if modes.settable else 0) \
            | modes.base_flags(self.mode) \
            | (mavlink.MAV_MODE_FLAG_AUTO_ENABLED if self.mission_started else 0)
        armed = mavlink.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0
        # ArduPilot armed on the ground but not flying says STANDBY (SITL)
        airborne = not (self.facts.reports.standby_on_ground and self.flight.on_ground)
        if self.booting(now):
            status = mavlink.MAV_STATE_BOOT
        elif self.armed and airborne:
            status = mavlink.MAV_STATE_ACTIVE
        else:
            status = mavlink.MAV_STATE_STANDBY
        return mavlink.MAVLink_heartbeat_message(self.config.mav_type, int(self.firmware),
                                                 base | armed, self.mode, status, 3)

    def _home_position(self) -> Message:
        h = self._home
        assert h is not None
        return mavlink.MAVLink_home_position_message(
            h.lat_e7, h.lon_e7, round(h.alt_amsl_m * 1000), 0, 0, 0, [1, 0, 0, 0], 0, 0, 0)

    def _mission_current(self) -> Message:
        n = self._mission_items()
        if n <= 0:
            state = mavlink.MISSION_STATE_NO_MISSION
        elif self.facts.reports.mission_state_by_mode:
            state = self._mission_state_of_mode()
        else:
            state = self._mission_state_of_flight()
        total = 65535 if n <= 0 and not self.facts.home_item else max(n, 0)
        mode = 1 if self.in_mission_mode else 0
        return mavlink.MAVLink_mission_current_message(self.current, total, state, mode)

    def _mission_state_of_mode(self) -> int:
        """ArduPilot: the mission runs in AUTO, even on the ground; it stays complete (a
        plane that then switched to RTL too) until it runs again."""
        done = self.completed or (self.flight.phase is Phase.HOLD and self._flying_mission
                                  and self.flight.seq >= len(self.flight.items))
        if self.in_mission_mode:
            return mavlink.MISSION_STATE_COMPLETE if done else mavlink.MISSION_STATE_ACTIVE
        if self.completed:
            return mavlink.MISSION_STATE_COMPLETE
        return (mavlink.MISSION_STATE_PAUSED if self.flying and not done
                else mavlink.MISSION_STATE_NOT_STARTED)

    def _mission_state_of_flight(self) -> int:
        """PX4 and the spec: active while flying it, paused while returning or landing
        instead, complete once flown."""
        phase = self.flight.phase
        if phase is Phase.MISSION:
            return (mavlink.MISSION_STATE_ACTIVE if self._flying_mission
                    else mavlink.MISSION_STATE_PAUSED)
        return (mavlink.MISSION_STATE_NOT_STARTED if phase is Phase.GROUND
                else mavlink.MISSION_STATE_COMPLETE)

    def _position(self) -> Message:
        f, h = self.flight, self.flight.home
        return mavlink.MAVLink_global_position_int_message(
            int(f.t_s * 1000) & 0xFFFFFFFF, round(f.lat * 1e7), round(f.lon * 1e7),
            round(f.alt * 1000), round((f.alt - h.alt_amsl_m) * 1000),
            *(round(v * 100) for v in f.velocity_ned), 65535)

    def _extended_sys_state(self) -> Message:
        return mavlink.MAVLink_extended_sys_state_message(self.facts.reports.vtol_state,
                                                          self.flight.landed_state)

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
        if name in TERRAIN_STREAMS:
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
            return health.sys_status(h, self.battery, sensors=self.facts.reports.sensors)
        if name == "GPS_RAW_INT":
            return health.gps_raw_int(h)
        if name == "BATTERY_STATUS":
            return health.battery_status(self.battery, low=h.battery_low)
        if name == EKF:
            return health.ekf_status_report(h, booting=self.booting(now))
        assert name == ESTIMATOR, name
        return health.estimator_status(h)
