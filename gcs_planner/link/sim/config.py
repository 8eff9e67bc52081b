"""``SimConfig``: the options of a simulated vehicle, and its configurable faults."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from gcs_planner.link.mav import mavlink
from gcs_planner.link.sim.health import GPS_FIXES
from gcs_planner.link.sim.profiles import ARDUPILOT, VehicleProfile
from gcs_planner.mission.model import Home
from gcs_planner.terrain.dem import HeightSource
from gcs_planner.vehicles.lookup import profile_for
from gcs_planner.vehicles.profile import FirmwareProfile

__all__ = ["SimConfig", "DEFAULT_HOME", "AIRFRAMES", "airframe_type"]

DEFAULT_HOME = Home.from_deg(46.125, -29.875, 0.0)
_NOT_AIRFRAMES = frozenset({"GCS", "ENUM_END", "GIMBAL", "ADSB", "ONBOARD_CONTROLLER", "CAMERA",
                            "ANTENNA_TRACKER", "BATTERY", "CHARGING_STATION", "FLARM", "GPS",
                            "GRIPPER", "ILLUMINATOR", "IMU", "LOG", "ODID", "OSD", "PARACHUTE",
                            "SERVO", "WINCH"})
AIRFRAMES = {name.removeprefix("MAV_TYPE_").lower(): int(getattr(mavlink, name))
             for name in dir(mavlink) if name.startswith("MAV_TYPE_")
             and name.removeprefix("MAV_TYPE_") not in _NOT_AIRFRAMES}
"""Airframe names (pymavlink's MAV_TYPE names, lower case, without the prefix) -> MAV_TYPE."""


def airframe_type(name: str) -> int:
    """``"quadrotor"``, ``"fixed_wing"``... to its MAV_TYPE; ValueError listing the names."""
    try:
        return AIRFRAMES[name.strip().lower()]
    except KeyError:
        raise ValueError(f"unknown airframe {name!r}; expected one of "
                         f"{', '.join(sorted(AIRFRAMES))}") from None


@dataclass(frozen=True, slots=True)
class SimConfig:
    """Options of a simulated vehicle.

    ``speedup`` scales simulated flight time against the caller's clock (protocol timers,
    ``boot_s``, ``prearm_s`` and stream periods keep real time, as on a real radio; the
    firmware's own timers, ``disarm_delay_s`` and landing, run in simulated time).
    ``legacy_set_current`` makes the vehicle answer DO_SET_MISSION_CURRENT with UNSUPPORTED,
    to exercise the GCS fallback.

    ``boot_s``: time after the vehicle first sees the clock during which it is booting
    (HEARTBEAT MAV_STATE_BOOT; ArduPilot answers a MISSION_COUNT with NO_SPACE).
    ``prearm_s``: time after that first clock reading until ARM is accepted (the estimator
    has no position before; ArduPilot "Arm: Need Position Estimate").
    ``disarm_delay_s``: simulated seconds armed on the ground, not taking off, before the
    vehicle disarms itself (ArduPilot DISARM_DELAY, PX4 COM_DISARM_PRFLT; 0 never).
    ``stream_position``: send GLOBAL_POSITION_INT (every ``position_s``) and
    EXTENDED_SYS_STATE without being asked; None as the firmware does (ArduPilot no, PX4
    and generic yes).
    ``home``: where the vehicle boots (on the ground); ``home_on_terrain`` replaces its
    altitude by the ground height of ``terrain`` there (ValueError when there is none).
    ``terrain_following``: the vehicle keeps its own terrain database, filled over MAVLink
    (TERRAIN_ENABLE); None as the profile does (ArduPilot on, as on Copter; others have
    none). ``terrain_spacing_m``: its grid spacing (TERRAIN_SPACING, 100 m by default).

    ``mav_type`` is the airframe the HEARTBEAT reports (MAV_TYPE; ``airframe_type`` names
    them); with ``profile`` it picks the vehicle's facts (``facts``: ArduPlane for a fixed
    wing or QuadPlane VTOL type on ArduPilot, else the firmware's multicopter), so a plane
    flies plane modes and kinematics. ``heading_deg`` is where it points at boot (as SITL's
    ``--home lat,lon,alt,heading``): a plane's NAV_TAKEOFF runs along it.

    Faults: ``gps_fix`` is the best fix the GPS ever reaches (``"none"``, ``"2d"``,
    ``"3d"``): below 3D the estimator never has a position (no home, EKF without position,
    arming refused with "PreArm: GPS 1: Bad fix"). ``battery_pct`` is the charge at boot, which
    drains by ``battery_drain_pct_per_min`` per simulated minute while armed (3S pack, 12.6 V
    full; ArduPilot refuses to arm below BATT_LOW_VOLT 10.5 V, about 22 %).

    ``signing_key``: the 32-byte MAVLink 2 signing key the vehicle boots with (None: none
    until a SETUP_SIGNING gives it one; ``signing_gate``); kept out of ``repr``.
    ``usb_ports``: the indexes of the server's ports that are USB (ArduPilot's channel 0,
    SITL's SERIAL0): they accept unsigned and wrongly signed packets even while signing.
    """

    profile: VehicleProfile = ARDUPILOT
    system: int = 1
    component: int = 1
    home: Home = DEFAULT_HOME
    capacity: int | None = None
    speedup: float = 1.0
    heartbeat_s: float = 1.0
    status_s: float = 1.0
    position_s: float = 0.2
    legacy_set_current: bool = False
    mav_type: int = mavlink.MAV_TYPE_QUADROTOR
    terrain: HeightSource | None = None
    boot_s: float = 0.3
    prearm_s: float = 2.0
    disarm_delay_s: float = 10.0
    stream_position: bool | None = None
    home_on_terrain: bool = False
    terrain_following: bool | None = None
    terrain_spacing_m: int = 100
    gps_fix: str = "3d"
    battery_pct: float = 100.0
    battery_drain_pct_per_min: float = 0.3
    heading_deg: float = 0.0
    signing_key: bytes | None = field(default=None, repr=False)
    usb_ports: tuple[int, ...] = (0,)

    def __post_init__(self) -> None:
        if not isinstance(self.home, Home):
            raise ValueError(f"home must be a Home, got {self.home!r}")
        if self.home_on_terrain:
            object.__setattr__(self, "home", _on_ground(self.home, self.terrain))
        if not math.isfinite(self.heading_deg):
            raise ValueError(f"heading_deg must be finite, got {self.heading_deg}")
        if not (math.isfinite(self.speedup) and self.speedup > 0):
            raise ValueError(f"speedup must be > 0, got {self.speedup}")
        for name in ("boot_s", "prearm_s", "disarm_delay_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be >= 0, got {value}")
        if self.terrain_following and not self.facts.reports.terrain_database:
            raise ValueError(f"terrain_following needs the ArduPilot profile, got "
                             f"{self.profile.name}")
        if not (isinstance(self.terrain_spacing_m, int) and 1 <= self.terrain_spacing_m <= 65535):
            raise ValueError(f"terrain_spacing_m must be an int in 1..65535, got "
                             f"{self.terrain_spacing_m!r}")
        self._check_faults()

    def _check_faults(self) -> None:
        if self.gps_fix not in GPS_FIXES:
            raise ValueError(f"gps_fix must be one of {', '.join(GPS_FIXES)}, got "
                             f"{self.gps_fix!r}")
        if not (math.isfinite(self.battery_pct) and 0.0 <= self.battery_pct <= 100.0):
            raise ValueError(f"battery_pct must be in 0..100, got {self.battery_pct}")
        drain = self.battery_drain_pct_per_min
        if not (math.isfinite(drain) and drain >= 0):
            raise ValueError(f"battery_drain_pct_per_min must be >= 0, got {drain}")
        key = self.signing_key
        if key is not None and not (isinstance(key, bytes) and len(key) == 32):
            raise ValueError("signing_key must be 32 bytes (a MAVLink 2 signing key)")
        if not all(isinstance(p, int) and p >= 0 for p in self.usb_ports):
            raise ValueError(f"usb_ports must be port indexes >= 0, got {self.usb_ports!r}")
        if not (isinstance(self.mav_type, int) and 0 <= self.mav_type <= 255):
            raise ValueError(f"mav_type must be a MAV_TYPE in 0..255, got {self.mav_type!r}")

    @property
    def facts(self) -> FirmwareProfile:
        """Everything the vehicle is and does besides its mission protocol: its firmware
        on its airframe (``gcs_planner.vehicles``)."""
        return profile_for(self.profile.firmware, self.mav_type)

    @property
    def has_terrain_database(self) -> bool:
        """True when the vehicle keeps its own terrain database (``terrain_following``)."""
        if self.terrain_following is None:
            return self.facts.reports.terrain_database
        return self.terrain_following


def _on_ground(home: Home, terrain: HeightSource | None) -> Home:
    """``home`` at the ground height of ``terrain`` there; ValueError without one."""
    if terrain is None:
        raise ValueError("home_on_terrain needs terrain (a DEM) to take the height from")
    ground = terrain.height_at(home.lat_deg, home.lon_deg)
    if not math.isfinite(ground):
        raise ValueError(f"the terrain has no ground height at home {home.lat_deg:.7f},"
                         f"{home.lon_deg:.7f} (outside it, or a void)")
    return Home(home.lat_e7, home.lon_e7, float(ground))
