"""Pre-flight checks: what a vehicle says about itself, judged before we act on it.

Every command that would change a vehicle (upload, clear, fly, arm, mode, disarm, a
parameter, the current item) first reads its state (``link.telemetry.read_state``) and has
it judged here. The judge is pure: a ``VehicleState`` and the action in, one ``Check`` per
rule out, so each rule is tested on plain values. A failed check refuses the action with one
line naming the check and the measured value (``Preflight.refusal``: InputError, exit 2);
nothing is sent to the vehicle before that.

Why these rules: a second ground station must never take over a flight by accident (armed or
in the air refuses anything that changes the mission or arms, unless the operator names the
item the vehicle is flying: ``takeover_item``); a copter plan flown by a plane flew into a
hillside (airframe); a home far from our DEM's ground means a wrong datum, DEM or home, and
every relative altitude is off by that much (home); and the vehicle must know where it is
(GPS 3D fix, EKF) and have the energy to fly (battery).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from enum import Enum
from typing import Any

from gcs_planner.errors import InputError
from gcs_planner.vehicles.airframes import airframe_class

__all__ = ["Action", "Verdict", "Check", "PreflightLimits", "VehicleState", "Preflight",
           "judge", "WAITABLE", "PREFLIGHT_RANGES"]


class Action(Enum):
    """What the command is about to do to the vehicle."""

    STATUS = "status"
    UPLOAD = "upload"
    CLEAR = "clear"
    FLY = "fly"
    ARM = "arm"
    DISARM = "disarm"
    MODE = "mode"
    PARAM_SET = "param set"
    SET_CURRENT = "set current"


# Actions that change the vehicle's mission or arm it: refused while it is armed or flying.
_CHANGES = frozenset({Action.UPLOAD, Action.CLEAR, Action.FLY, Action.ARM, Action.PARAM_SET,
                      Action.SET_CURRENT})
# Actions after which it flies: it must know where it is and have energy.
_FLIES = frozenset({Action.FLY, Action.ARM})


class Verdict(Enum):
    OK = "ok"
    WARN = "warn"
    FAIL = "FAIL"
    SKIP = "-"


@dataclass(frozen=True, slots=True)
class Check:
    """One rule's result: ``measured`` is what the vehicle said, ``required`` the rule."""

    name: str
    verdict: Verdict
    measured: str
    required: str

    def to_json(self) -> dict[str, str]:
        return {"check": self.name, "verdict": self.verdict.name.lower(),
                "measured": self.measured, "required": self.required}


WAITABLE = frozenset({"gps", "ekf", "home", "position"})
"""Checks a vehicle that has just booted passes by itself once its GPS and EKF settle."""

# field: (request key, low, high); the one range table of these limits.
PREFLIGHT_RANGES: dict[str, tuple[str, float, float]] = {
    "home_tolerance_m": ("constraints.home_tolerance_m", 0.0, 10_000.0),
    "battery_min_pct": ("constraints.battery_min_pct", 0.0, 100.0),
}


@dataclass(frozen=True, slots=True)
class PreflightLimits:
    """How far the vehicle's home may lie from our DEM's ground there (metres), and the
    least battery charge (percent) to arm and fly with."""

    home_tolerance_m: float = 30.0
    battery_min_pct: float = 30.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            key, low, high = PREFLIGHT_RANGES[f.name]
            if not (isinstance(value, int | float) and math.isfinite(value)
                    and low <= value <= high):
                raise InputError(f"must be in [{low:g}, {high:g}], got {value!r}", field=key)

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> PreflightLimits:
        """The limits among a ``[constraints]`` table's keys (the others are not ours)."""
        return cls(**{f.name: table[f.name] for f in fields(cls) if f.name in table})


@dataclass(frozen=True, slots=True)
class VehicleState:
    """What a vehicle said about itself in the messages a ground station reads first.

    None marks a message (or field) that did not arrive. Positions are degrees and metres
    AMSL; ``home`` is HOME_POSITION (lat, lon, alt AMSL); ``in_air`` comes from
    EXTENDED_SYS_STATE's landed state; ``ekf_ok`` from EKF_STATUS_REPORT (ArduPilot) or
    ESTIMATOR_STATUS (PX4) with ``ekf_note`` saying why; ``other_gcs`` are the system ids of
    other ground stations heard on the link, ``gcs_sysid`` ours; ``vehicles`` every vehicle
    system heard.
    """

    system: int
    component: int
    autopilot: str
    mav_type: int
    mav_type_name: str
    armed: bool
    mode: str
    system_status: str
    gcs_sysid: int = 255
    in_air: bool | None = None
    landed_state: str | None = None
    gps_fix: int | None = None
    satellites: int | None = None
    lat_deg: float | None = None
    lon_deg: float | None = None
    alt_amsl_m: float | None = None
    relative_alt_m: float | None = None
    home: tuple[float, float, float] | None = None
    battery_pct: float | None = None
    voltage_v: float | None = None
    ekf_ok: bool | None = None
    ekf_note: str = ""
    mission_current: int | None = None
    mission_total: int | None = None
    other_gcs: tuple[int, ...] = ()
    vehicles: tuple[int, ...] = ()
    heard: tuple[str, ...] = ()

    @property
    def airframe(self) -> str:
        return airframe_class(self.mav_type)

    @property
    def flying(self) -> bool:
        """Armed, or in the air by its own account (a disarmed vehicle can still fall)."""
        return self.armed or bool(self.in_air)

    def to_json(self) -> dict[str, Any]:
        data = {f.name: getattr(self, f.name) for f in fields(self)}
        data["airframe"] = self.airframe
        data["home"] = None if self.home is None else dict(zip(("lat", "lon", "alt_amsl_m"),
                                                               self.home, strict=True))
        for key in ("other_gcs", "vehicles", "heard"):
            data[key] = list(data[key])
        return data


@dataclass(frozen=True, slots=True)
class Preflight:
    """Every check's result for ``action`` on ``state``."""

    action: Action
    state: VehicleState
    checks: tuple[Check, ...]

    @property
    def failures(self) -> tuple[Check, ...]:
        return tuple(c for c in self.checks if c.verdict is Verdict.FAIL)

    @property
    def warnings(self) -> tuple[Check, ...]:
        return tuple(c for c in self.checks if c.verdict is Verdict.WARN)

    @property
    def waiting(self) -> bool:
        """Only checks a settling vehicle passes by itself fail: worth waiting for."""
        return bool(self.failures) and all(self._mends(c) for c in self.failures)

    def _mends(self, check: Check) -> bool:
        """True for a failure a settling vehicle mends (a home there but wrong does not)."""
        return check.name in WAITABLE and (check.name != "home" or self.state.home is None)

    def refusal(self) -> InputError | None:
        """The first failed check as one line (None: all passed); nothing was sent."""
        if not self.failures:
            return None
        # what waiting cannot mend first: it is why the action is refused now
        failures = sorted(self.failures, key=self._mends)
        c = failures[0]
        more = len(failures) - 1
        also = f" (and {more} more: {', '.join(f.name for f in failures[1:])})" \
            if more else ""
        return InputError(f"pre-flight check '{c.name}' failed: {c.measured}; {c.required}"
                          f"{also}; refusing to {self.action.value}, nothing was sent",
                          field="vehicle")

    def with_check(self, check: Check) -> Preflight:
        return Preflight(self.action, self.state, (*self.checks, check))

    def to_json(self) -> list[dict[str, str]]:
        return [c.to_json() for c in self.checks]


def judge(state: VehicleState, action: Action, *, limits: PreflightLimits = PreflightLimits(),
          airframe: str | None = None, ground_at_home_m: float | None = None,
          takeover_item: int | None = None) -> Preflight:
    """Judge ``state`` for ``action``.

    ``airframe`` is the class the request plans for (``airframe_class``; None: any);
    ``ground_at_home_m`` our DEM's height at the vehicle's home (None: no DEM; NaN: the
    home is off the DEM); ``takeover_item`` the item the operator says the vehicle flies
    (``--takeover N``), the only way to change an armed vehicle's mission.
    """
    # in this order, so a refusal names the cause first (no fix -> no EKF position -> no home)
    checks = (_gcs(state, action), _vehicles(state), _armed(state, action, takeover_item),
              _airframe(state, action, airframe), _gps(state, action), _ekf(state, action),
              _position(state, action), _home(state, action, limits, ground_at_home_m),
              _battery(state, action, limits))
    return Preflight(action, state, checks)


def _gcs(state: VehicleState, action: Action) -> Check:
    need = f"our GCS system id {state.gcs_sysid} must be ours alone on the link"
    if state.gcs_sysid in state.other_gcs:
        others = sorted(set(range(200, 256)) - set(state.other_gcs))
        free = f" (free: --gcs-sysid {others[-1]})" if others else ""
        # reading the state changes nothing; any command would look like the other's
        verdict = Verdict.WARN if action is Action.STATUS else Verdict.FAIL
        return Check("gcs id", verdict, f"another ground station on the link already "
                     f"uses system id {state.gcs_sysid}{free}", need)
    heard = ", ".join(map(str, state.other_gcs)) or "none"
    return Check("gcs id", Verdict.OK, f"other ground stations: {heard}", need)


def _vehicles(state: VehicleState) -> Check:
    others = [s for s in state.vehicles if s != state.system]
    need = "one vehicle, or the one --target-system names"
    if others:
        return Check("target", Verdict.WARN, f"system {state.system} of "
                     f"{', '.join(map(str, sorted({state.system, *others})))} on the link", need)
    return Check("target", Verdict.OK, f"system {state.system}, component {state.component}",
                 need)


def _where(state: VehicleState) -> str:
    parts = [f"{'ARMED' if state.armed else 'disarmed'} in {state.mode}"]
    if state.in_air is not None:
        parts.append("in the air" if state.in_air else "on the ground")
    if state.mission_current is not None:
        parts.append(f"current item {state.mission_current}")
    return ", ".join(parts)


def _armed(state: VehicleState, action: Action, takeover_item: int | None) -> Check:
    need = "disarmed and on the ground to change its mission or arm it"
    if not state.flying:
        return Check("armed", Verdict.OK, _where(state), need)
    if action not in _CHANGES:
        return Check("armed", Verdict.WARN if action is not Action.STATUS else Verdict.OK,
                     _where(state), need)
    if takeover_item is None:
        item = state.mission_current if state.mission_current is not None else "N"
        return Check("armed", Verdict.FAIL, f"the vehicle is {_where(state)}",
                     f"{need} (another ground station may be flying it; --takeover {item} "
                     "takes it over)")
    if state.mission_current != takeover_item:
        return Check("armed", Verdict.FAIL, f"the vehicle is {_where(state)}",
                     f"--takeover {takeover_item} names item {takeover_item}, but the vehicle "
                     f"flies item {state.mission_current}")
    return Check("armed", Verdict.WARN, f"taking over: {_where(state)}",
                 f"--takeover {takeover_item}")


def _airframe(state: VehicleState, action: Action, airframe: str | None) -> Check:
    measured = f"{state.mav_type_name} (MAV_TYPE {state.mav_type}, {state.airframe})"
    if airframe is None or action not in (*_FLIES, Action.UPLOAD):
        return Check("airframe", Verdict.SKIP if airframe is None else Verdict.OK, measured,
                     "the airframe the request plans for")
    ok = state.airframe == airframe
    return Check("airframe", Verdict.OK if ok else Verdict.FAIL, measured,
                 f"the request plans for a {airframe}")


def _home(state: VehicleState, action: Action, limits: PreflightLimits,
          ground: float | None) -> Check:
    tol = limits.home_tolerance_m
    need = f"home within {tol:g} m of our DEM's ground there (constraints.home_tolerance_m)"
    if ground is None:
        return Check("home", Verdict.SKIP, _home_text(state), "a DEM to compare with")
    if state.home is None:
        verdict = Verdict.FAIL if action in _FLIES else Verdict.WARN
        return Check("home", verdict, "no HOME_POSITION: the vehicle has no home yet", need)
    if not math.isfinite(ground):
        return Check("home", Verdict.FAIL if action in _FLIES else Verdict.WARN,
                     f"home {state.home[0]:.6f}, {state.home[1]:.6f} is off our DEM", need)
    off = state.home[2] - ground
    measured = (f"home {state.home[2]:.1f} m AMSL, our DEM {ground:.1f} m there "
                f"({off:+.1f} m)")
    if abs(off) <= tol:
        return Check("home", Verdict.OK, measured, need)
    why = " (wrong datum, wrong DEM or wrong home)"
    return Check("home", Verdict.FAIL if action in _FLIES else Verdict.WARN, measured + why,
                 need)


def _home_text(state: VehicleState) -> str:
    if state.home is None:
        return "no HOME_POSITION"
    return f"{state.home[0]:.6f}, {state.home[1]:.6f}, {state.home[2]:.1f} m AMSL"


_FIX_NAMES = {0: "no GPS", 1: "no fix", 2: "2D fix", 3: "3D fix", 4: "DGPS", 5: "RTK float",
              6: "RTK fixed", 7: "static", 8: "PPP"}


def _gps(state: VehicleState, action: Action) -> Check:
    need = "a 3D fix (GPS_RAW_INT fix_type >= 3)"
    if state.gps_fix is None:
        return Check("gps", Verdict.FAIL if action in _FLIES else Verdict.SKIP,
                     "no GPS_RAW_INT heard", need)
    name = _FIX_NAMES.get(state.gps_fix, f"fix_type {state.gps_fix}")
    sats = "" if state.satellites is None else f", {state.satellites} satellites"
    ok = state.gps_fix >= 3
    verdict = Verdict.OK if ok else (Verdict.FAIL if action in _FLIES else Verdict.WARN)
    return Check("gps", verdict, f"{name} (fix_type {state.gps_fix}){sats}", need)


def _ekf(state: VehicleState, action: Action) -> Check:
    need = "EKF healthy: attitude, velocity, absolute position"
    if state.ekf_ok is None:
        return Check("ekf", Verdict.FAIL if action in _FLIES else Verdict.SKIP,
                     state.ekf_note or "no EKF_STATUS_REPORT or ESTIMATOR_STATUS heard", need)
    verdict = Verdict.OK if state.ekf_ok else (
        Verdict.FAIL if action in _FLIES else Verdict.WARN)
    return Check("ekf", verdict, state.ekf_note or ("healthy" if state.ekf_ok else "unhealthy"),
                 need)


def _position(state: VehicleState, action: Action) -> Check:
    need = "a position (GLOBAL_POSITION_INT, not 0, 0)"
    if state.lat_deg is None or state.lon_deg is None or state.alt_amsl_m is None:
        return Check("position", Verdict.FAIL if action is Action.FLY else Verdict.SKIP,
                     "no position heard", need)
    rel = "" if state.relative_alt_m is None else f", {state.relative_alt_m:.1f} m above home"
    return Check("position", Verdict.OK, f"{state.lat_deg:.6f}, {state.lon_deg:.6f}, "
                 f"{state.alt_amsl_m:.1f} m AMSL{rel}", need)


def _battery(state: VehicleState, action: Action, limits: PreflightLimits) -> Check:
    floor = limits.battery_min_pct
    need = f"at least {floor:g} % (constraints.battery_min_pct)"
    if state.battery_pct is None:
        volts = "" if state.voltage_v is None else f" ({state.voltage_v:.2f} V)"
        return Check("battery", Verdict.WARN if action in _FLIES else Verdict.SKIP,
                     f"charge unknown{volts}", need)
    volts = "" if state.voltage_v is None else f", {state.voltage_v:.2f} V"
    measured = f"{state.battery_pct:g} %{volts}"
    if state.battery_pct >= floor:
        return Check("battery", Verdict.OK, measured, need)
    return Check("battery", Verdict.FAIL if action in _FLIES else Verdict.WARN, measured, need)
