"""What the simulated vehicle says about its health: SYS_STATUS, GPS_RAW_INT, BATTERY_STATUS,
EKF_STATUS_REPORT (ArduPilot) and ESTIMATOR_STATUS (PX4), as pymavlink messages.

Field values follow ArduCopter SITL (May 2025 build, measured by MAV_CMD_REQUEST_MESSAGE on
the ground): SYS_STATUS sensor bits below, 12600 mV and 100 % on a full 3S pack; GPS_RAW_INT
with 10 satellites, eph 121, epv 200, h_acc/v_acc 300 mm (SITL reports fix type 6, RTK fixed;
the simulator reports 3, a plain 3D fix); BATTERY_STATUS with the pack voltage in
``voltages[0]`` and 65535 in the other cells, temperature 32767 (unknown); EKF flags 0x33f
once the position is used. The GPS reports no receiver (fix 0) while the vehicle boots, no fix
(1) until its position is good, then what ``SimConfig.gps_fix`` allows.
"""

from __future__ import annotations

from dataclasses import dataclass

from gcs_planner.link.mav import Message, mavlink

__all__ = ["GPS_FIXES", "Battery", "HealthState", "gps_fix_type", "sys_status", "gps_raw_int",
           "battery_status", "ekf_status_report", "estimator_status", "cell_volts"]

GPS_FIXES = {"none": mavlink.GPS_FIX_TYPE_NO_FIX, "2d": mavlink.GPS_FIX_TYPE_2D_FIX,
             "3d": mavlink.GPS_FIX_TYPE_3D_FIX}
"""``SimConfig.gps_fix`` names and the best GPS_RAW_INT fix_type each lets the GPS reach."""

CELLS = 3  # SITL's pack: SIM_BATT_VOLTAGE 12.6 V
_CELL_EMPTY_V, _CELL_FULL_V = 3.3, 4.2
_S = mavlink  # short alias for the many MAV_SYS_STATUS_* names
# Bits that follow the vehicle's state (cleared in ``health`` when it is not good)
_GPS, _AHRS, _BATTERY, _PREARM = (_S.MAV_SYS_STATUS_SENSOR_GPS, _S.MAV_SYS_STATUS_AHRS,
                                  _S.MAV_SYS_STATUS_SENSOR_BATTERY,
                                  _S.MAV_SYS_STATUS_PREARM_CHECK)
_EKF_ATTITUDE = (mavlink.EKF_ATTITUDE | mavlink.EKF_VELOCITY_HORIZ | mavlink.EKF_VELOCITY_VERT
                 | mavlink.EKF_POS_VERT_ABS)
EKF_NO_POSITION = _EKF_ATTITUDE | mavlink.EKF_CONST_POS_MODE
EKF_POSITION = (_EKF_ATTITUDE | mavlink.EKF_POS_HORIZ_REL | mavlink.EKF_POS_HORIZ_ABS
                | mavlink.EKF_PRED_POS_HORIZ_REL | mavlink.EKF_PRED_POS_HORIZ_ABS)  # 0x33f


def cell_volts(pct: float) -> float:
    """Resting voltage of one LiPo cell at ``pct`` % charge (linear 3.3 V .. 4.2 V)."""
    return _CELL_EMPTY_V + (_CELL_FULL_V - _CELL_EMPTY_V) * max(0.0, min(pct, 100.0)) / 100.0


class Battery:
    """The pack: charge drains at ``drain_pct_per_min`` per simulated minute while armed.

    ``capacity_mah`` (BATT_CAPACITY) turns the drain into a current and a consumed charge.
    """

    def __init__(self, pct: float, drain_pct_per_min: float, capacity_mah: float = 3300.0
                 ) -> None:
        self.start_pct = self.pct = float(pct)
        self.drain_pct_per_min, self.capacity_mah = drain_pct_per_min, capacity_mah
        self.armed = False

    def step(self, sim_dt_s: float, *, armed: bool) -> None:
        self.armed = armed
        if armed:
            self.pct = max(0.0, self.pct - self.drain_pct_per_min * sim_dt_s / 60.0)

    @property
    def volts(self) -> float:
        return CELLS * cell_volts(self.pct)

    @property
    def current_a(self) -> float:
        """The current that drains it at the set rate (0 disarmed, as SITL on the ground)."""
        if not self.armed:
            return 0.0
        return self.drain_pct_per_min / 100.0 * self.capacity_mah * 60.0 / 1000.0

    @property
    def consumed_mah(self) -> float:
        return (self.start_pct - self.pct) / 100.0 * self.capacity_mah

    @property
    def remaining(self) -> int:
        """battery_remaining, whole percent (ArduPilot rounds down)."""
        return int(self.pct)


@dataclass(frozen=True, slots=True)
class HealthState:
    """A snapshot of what the health messages report.

    ``fix_type`` is GPS_RAW_INT's; ``position_ok`` says the estimator uses the position;
    ``arming_ok`` that the pre-arm checks pass; ``battery_low`` that the pack is below its
    low-voltage threshold. Position in degrees and metres AMSL, ``ground_speed_m_s`` and
    ``course_deg`` of the motion, ``time_s`` since boot.
    """

    time_s: float
    fix_type: int
    position_ok: bool
    arming_ok: bool
    battery_low: bool
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    ground_speed_m_s: float = 0.0
    course_deg: float = 0.0


def gps_fix_type(*, booting: bool, position_ok: bool, best: int) -> int:
    """GPS_RAW_INT fix_type: no GPS while booting, no fix until the position is good (the
    receiver is still acquiring), then the best the configured GPS reaches."""
    if booting:
        return mavlink.GPS_FIX_TYPE_NO_GPS
    if not position_ok and best >= mavlink.GPS_FIX_TYPE_3D_FIX:
        return mavlink.GPS_FIX_TYPE_NO_FIX
    return best


def sys_status(h: HealthState, battery: Battery, *, sensors: tuple[int, int, int]) -> Message:
    """SYS_STATUS: the firmware's sensor bits (present, enabled, health when all is well;
    ``vehicles`` ``Reports.sensors``) with GPS healthy only with a 3D fix, AHRS once the
    position is used, battery above its low voltage, PREARM_CHECK when arming would pass."""
    present, enabled, health = sensors
    if h.fix_type == mavlink.GPS_FIX_TYPE_NO_GPS:  # ArduPilot: present once status > NO_GPS
        present &= ~_GPS
        enabled &= ~_GPS
    bad = 0
    if h.fix_type < mavlink.GPS_FIX_TYPE_3D_FIX:
        bad |= _GPS
    if not h.position_ok:
        bad |= _AHRS
    if h.battery_low:
        bad |= _BATTERY
    if not h.arming_ok:
        bad |= _PREARM
    return mavlink.MAVLink_sys_status_message(
        present, enabled, health & ~bad, 0, round(battery.volts * 1000),
        round(battery.current_a * 100), battery.remaining, 0, 0, 0, 0, 0, 0)


def gps_raw_int(h: HealthState) -> Message:
    """GPS_RAW_INT: no location without a fix, no altitude with a 2D fix."""
    fix = h.fix_type
    has_pos = fix >= mavlink.GPS_FIX_TYPE_2D_FIX
    three_d = fix >= mavlink.GPS_FIX_TYPE_3D_FIX
    lat, lon = (round(h.lat_deg * 1e7), round(h.lon_deg * 1e7)) if has_pos else (0, 0)
    alt = round(h.alt_amsl_m * 1000) if three_d else 0
    sats = 10 if three_d else (5 if has_pos else (3 if fix else 0))
    eph, epv = (121, 200) if three_d else ((250, 65535) if has_pos else (65535, 65535))
    acc = 300 if three_d else (2500 if has_pos else 0)
    vel = round(h.ground_speed_m_s * 100) if has_pos else 0
    cog = round(h.course_deg * 100) % 36000 if has_pos else 0
    return mavlink.MAVLink_gps_raw_int_message(
        round(h.time_s * 1e6), fix, lat, lon, alt, eph, epv, vel, cog, sats, alt, acc,
        acc if three_d else 0, 0, 0, 0)


def battery_status(battery: Battery, *, low: bool) -> Message:
    """BATTERY_STATUS: the pack voltage in the first cell (ArduPilot without cell monitoring)."""
    state = (mavlink.MAV_BATTERY_CHARGE_STATE_LOW if low
             else mavlink.MAV_BATTERY_CHARGE_STATE_OK)
    voltages = [round(battery.volts * 1000)] + [65535] * 9
    return mavlink.MAVLink_battery_status_message(
        0, mavlink.MAV_BATTERY_FUNCTION_UNKNOWN, mavlink.MAV_BATTERY_TYPE_UNKNOWN, 32767,
        voltages, round(battery.current_a * 100), round(battery.consumed_mah),
        round(battery.consumed_mah * battery.volts * 3.6 / 100), battery.remaining, 0, state)


def ekf_status_report(h: HealthState, *, booting: bool) -> Message:
    """EKF_STATUS_REPORT: ArduCopter's flags before and after the position is used (and
    UNINITIALIZED while booting); variances as SITL reports them on the ground."""
    if h.position_ok:
        return mavlink.MAVLink_ekf_status_report_message(EKF_POSITION, 0.008, 0.005, 0.0001,
                                                         0.0015, 0.0)
    flags = EKF_NO_POSITION | (mavlink.EKF_UNINITIALIZED if booting else 0)
    return mavlink.MAVLink_ekf_status_report_message(flags, 0.008, 0.0, 0.0001, 0.0015, 0.0)


def estimator_status(h: HealthState) -> Message:
    """ESTIMATOR_STATUS (PX4): the same flag bits; horizontal accuracy in metres."""
    ok = h.position_ok
    flags = EKF_POSITION if ok else EKF_NO_POSITION
    return mavlink.MAVLink_estimator_status_message(
        round(h.time_s * 1e6), flags, 0.05, 0.05 if ok else 0.0, 0.05, 0.1, 0.0, 0.0,
        0.5 if ok else 1000.0, 0.8 if ok else 1000.0)
