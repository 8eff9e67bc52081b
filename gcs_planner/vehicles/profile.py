"""``FirmwareProfile``: every fact of one firmware on one airframe, in one object."""

from __future__ import annotations

from dataclasses import dataclass

from gcs_planner.mavlink_ids import GLOBAL_FRAMES, Firmware
from gcs_planner.vehicles.airframes import Airframe
from gcs_planner.vehicles.altitude import centimetre_altitude, float32_altitude
from gcs_planner.vehicles.conduct import Arming, ModeRules, Reports
from gcs_planner.vehicles.modes import ModeTable
from gcs_planner.vehicles.params import ParamSet
from gcs_planner.vehicles.protocol import MissionProtocol
from gcs_planner.vehicles.rates import FlightRates
from gcs_planner.vehicles.telemetry import Telemetry

__all__ = ["FirmwareProfile", "FlightStart"]


@dataclass(frozen=True, slots=True)
class FlightStart:
    """How a firmware's mission is started: the flight mode to arm in (a HEARTBEAT
    custom_mode; None: arm as it is), its mission mode (None: it has none, the spec's AUTO
    flag tells), and whether MAV_CMD_MISSION_START must follow the arming."""

    arm_mode: int | None
    auto_mode: int | None
    mission_start: bool


@dataclass(frozen=True, slots=True, kw_only=True)
class FirmwareProfile:
    """One firmware on one airframe (ArduCopter, ArduPlane, PX4, a generic MAVLink vehicle).

    The ground station's rules: ``home_item`` (the home-row rule: seq 0 holds home, the
    mission from 1), ``positional_frames`` it may send, ``command_frame`` for DO_ items,
    ``stored_altitude`` (what the vehicle keeps of an altitude), and the tolerances for
    comparing an upload with its read-back (``diff_items``): ArduPilot keeps altitude as
    int32 centimetres and many params in 8/16-bit slots (whole seconds, metres up to 255),
    never stores ``autocontinue`` and returns DO_ items in frame 0; PX4 keeps floats
    (float32 params and altitude) and the frames it was given (NOTES 1.12, 2.3).
    ``takeoff_here``: NAV_TAKEOFF's lat/lon are ignored (ArduPilot climbs where it is: the
    builder sends 0/0); otherwise the launch point is sent.

    What the vehicle is and does: ``modes`` (name <-> custom_mode, what each mode flies),
    ``start`` (how a mission is started), ``rates`` (how fast it flies), ``protocol`` (its
    mission server: accepted commands and frames, timers, storage), ``telemetry`` (what it
    streams), ``params`` (its parameters), ``arming``, ``mode_rules`` and ``reports`` (how
    it acts on the link), ``kinematics`` (how the simulator flies it: "copter" or "plane"),
    ``survey_camera`` (how a survey fires its camera: "distance", DO_SET_CAM_TRIGG_DIST, which
    ArduPilot and PX4 missions run; "capture", the MAVLink camera protocol's
    IMAGE_START_CAPTURE at an interval and IMAGE_STOP_CAPTURE, the common set's way).
    """

    firmware: Firmware
    airframe: Airframe
    label: str
    protocol: MissionProtocol
    modes: ModeTable
    start: FlightStart
    rates: FlightRates
    telemetry: Telemetry
    params: ParamSet
    arming: Arming
    mode_rules: ModeRules
    reports: Reports
    z_tol_m: float
    param_tol: float
    takeoff_here: bool = False
    kinematics: str = "copter"
    survey_camera: str = "distance"

    # --- the ground station's mission rules, from what the vehicle accepts and stores ----
    @property
    def home_item(self) -> bool:
        """Seq 0 holds home and execution starts at 1 (ArduPilot)."""
        return self.protocol.home_item

    @property
    def positional_frames(self) -> frozenset[int]:
        """The canonical frames (0, 3, 10) the vehicle accepts on a position."""
        return self.protocol.positional_frames & GLOBAL_FRAMES

    @property
    def command_frame(self) -> int | None:
        """The frame DO_/CONDITION_ items must be sent in (None: any, ArduPilot)."""
        frames = self.protocol.command_frames
        return None if frames is None else min(frames)

    @property
    def compare_autocontinue(self) -> bool:
        return self.protocol.keeps_autocontinue

    @property
    def compare_command_frame(self) -> bool:
        return self.protocol.command_frame_readback is None

    @property
    def seq_offset(self) -> int:
        """Wire seq of neutral item 0: 1 on ArduPilot (home is seq 0), 0 on PX4.

        Every user-facing item number (tables, warnings, errors, files) is the wire seq,
        ``item.seq + seq_offset``.
        """
        return 1 if self.home_item else 0

    def stored_altitude(self, z: float) -> float:
        """The altitude the vehicle holds, and reads back, after ``z`` was sent
        (``wire_altitude``): ArduPilot whole centimetres, PX4 and generic the float32."""
        if self.protocol.centimetre_altitudes:
            return centimetre_altitude(z)
        return float32_altitude(z)

    # --- flight modes --------------------------------------------------------------------
    def mode_name(self, custom_mode: int, mav_type: int | None = None) -> str | None:
        """A HEARTBEAT custom_mode as the firmware names it on a vehicle of ``mav_type``
        (None: this profile's airframe), a number when unknown; None for a firmware without
        flight modes (generic)."""
        return self.modes.name_of(custom_mode, mav_type)

    def mode_params(self, custom_mode: int) -> tuple[int, int]:
        """DO_SET_MODE param2 and param3 for a custom_mode: PX4 (main, sub), else (mode, 0);
        equal for two custom_modes exactly when they are the same flight mode."""
        return self.modes.params_of(custom_mode)

    def alarm_mode(self, on_alarm: str) -> int | None:
        """The custom_mode an alarm's ``on_alarm`` ("rtl", "loiter") commands; None for
        "none" and for a firmware without flight modes."""
        return self.modes.alarm.get(on_alarm)
