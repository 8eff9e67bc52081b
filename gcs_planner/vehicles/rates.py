"""How fast each firmware's airframe flies a mission by default (parameter defaults)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["FlightRates", "ARDUCOPTER_RATES", "PX4_RATES", "ARDUPLANE_RATES",
           "PX4_PLANE_RATES"]


@dataclass(frozen=True, slots=True)
class FlightRates:
    """How a firmware's airframe flies a mission by default: vertical rates (m/s) and the
    acceleration and jerk its waypoint navigation ramps speed with.

    ``takeoff_m_s`` for the takeoff climb, ``climb_m_s``/``descent_m_s`` on a leg (the
    horizontal speed gives way where the height change needs longer), ``land_m_s`` for the
    last ``land_slow_m`` of a landing (above that it descends at ``descent_m_s``);
    ``accel_m_s2``/``jerk_m_s3`` horizontal and ``accel_z_m_s2``/``jerk_z_m_s3`` vertical
    (None: not modelled). These are the parameter defaults; a vehicle configured otherwise
    flies other times, which the fleet schedule's timing margin has to cover.

    A plane also has ``airspeed_m_s`` (it flies every leg at it, never slower; None for a
    copter, which flies the mission's speed) and ``loiter_radius_m``, the circle it holds on.
    """

    takeoff_m_s: float
    climb_m_s: float
    descent_m_s: float
    land_m_s: float
    land_slow_m: float
    accel_m_s2: float | None = None
    accel_z_m_s2: float | None = None
    jerk_m_s3: float | None = None
    jerk_z_m_s3: float | None = None
    airspeed_m_s: float | None = None
    loiter_radius_m: float = 0.0


# ArduCopter (read from SITL, the defaults of AC_WPNav/AC_PosControl): WPNAV_SPEED_UP 250 cm/s
# (also the auto takeoff's), WPNAV_SPEED_DN 150 cm/s, LAND_SPEED 50 cm/s below LAND_ALT_LOW
# 1000 cm (LAND_SPEED_HIGH 0: WPNAV_SPEED_DN above), WPNAV_ACCEL 250 cm/s/s, WPNAV_ACCEL_Z
# 100 cm/s/s, WPNAV_JERK 1 m/s/s/s, PSC_JERK_Z 5 m/s/s/s.
ARDUCOPTER_RATES = FlightRates(2.5, 2.5, 1.5, 0.5, 10.0, 2.5, 1.0, 1.0, 5.0)
# PX4 multicopter: MPC_TKO_SPEED 1.5, MPC_Z_V_AUTO_UP 3, MPC_Z_V_AUTO_DN 1.5, MPC_LAND_SPEED
# 0.7 below MPC_LAND_ALT2 5 m; its acceleration is not modelled.
PX4_RATES = FlightRates(1.5, 3.0, 1.5, 0.7, 5.0)
# ArduPlane (TECS defaults, SITL's plane.parm): TECS_CLMB_MAX 5 m/s (also the takeoff's),
# TECS_SINK_MAX 5 m/s on a leg, TECS_SINK_MIN 2 m/s in the flare below LAND_FLARE_ALT 3 m
# (the simulator's glide does not model the flare); AIRSPEED_CRUISE 22 m/s, WP_LOITER_RAD
# 80 m (plane.parm). SITL flew 25.4 m/s over the ground at 1477 m AMSL (vehicles.flight_limits).
ARDUPLANE_RATES = FlightRates(5.0, 5.0, 5.0, 2.0, 3.0, airspeed_m_s=22.0,
                              loiter_radius_m=80.0)
# PX4 fixed wing: FW_T_CLMB_MAX 5 m/s, FW_T_SINK_MAX 5 m/s, FW_T_SINK_MIN 2 m/s,
# FW_AIRSPD_TRIM 15 m/s, NAV_LOITER_RAD 80 m.
PX4_PLANE_RATES = FlightRates(5.0, 5.0, 5.0, 2.0, 3.0, airspeed_m_s=15.0,
                              loiter_radius_m=80.0)
