"""What a plan must satisfy: one frozen ``Limits``, checked once, from the request to the verdict.

The request's ``[constraints]`` (and ``terrain.vertical_error_m``) become a ``Limits``; the
cost derives its thresholds from it (``cost.CostConfig``) and the verdict judges the legs
against it (``report.verdict``). Errors name the request key the value comes from.

Each limit also says where it came from (``Limits.source``): its request key (given or the
default), or an airframe's parameters (a plane's climb from TECS_CLMB_MAX and
AIRSPEED_CRUISE), so that a refusal and ``plan --json`` can name it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from gcs_planner.errors import InputError

__all__ = ["Limits", "LIMIT_RANGES", "PAPER_LIMITS", "DEFAULT_CLEARANCE_M", "RequestKey",
           "ParamValue", "VehicleParams", "LimitSource", "LimitOrigin", "LIMIT_UNITS"]

DEFAULT_CLEARANCE_M = 30.0  # every command's default: plan, check, plot

# field: (request key, low, high, low open); None leaves that side open. The one range table.
LIMIT_RANGES: dict[str, tuple[str, float | None, float | None, bool]] = {
    "clearance_m": ("constraints.clearance_m", 0.0, None, False),
    "max_turn_deg": ("constraints.max_turn_deg", 0.0, 180.0, True),
    "max_climb_deg": ("constraints.max_climb_deg", 0.0, 89.0, True),
    "ceiling_amsl_m": ("constraints.ceiling_amsl_m", None, None, False),
    "ceiling_agl_m": ("constraints.ceiling_agl_m", 0.0, None, True),
    "vertical_error_m": ("terrain.vertical_error_m", 0.0, 500.0, False),  # SRTM LE90 ~16 m
}


LIMIT_UNITS = {"clearance_m": "m", "max_turn_deg": "deg", "max_climb_deg": "deg",
               "ceiling_amsl_m": "m", "ceiling_agl_m": "m", "vertical_error_m": "m"}


@dataclass(frozen=True, slots=True)
class RequestKey:
    """A limit set by the request key ``key`` (or that key's default)."""

    key: str

    @property
    def text(self) -> str:
        return self.key


@dataclass(frozen=True, slots=True)
class ParamValue:
    """One vehicle parameter a limit is derived from: its name, value and unit."""

    name: str
    value: float
    unit: str

    @property
    def text(self) -> str:
        return f"{self.name} {self.value:g} {self.unit}"


@dataclass(frozen=True, slots=True)
class VehicleParams:
    """A limit derived from the parameters ``params`` of the ``airframe`` (its name, e.g.
    ``"plane"``), as the vehicle's firmware sets them by default."""

    airframe: str
    params: tuple[ParamValue, ...]

    @property
    def text(self) -> str:
        """``"TECS_CLMB_MAX 5 m/s at AIRSPEED_CRUISE 22 m/s"``."""
        return " at ".join(p.text for p in self.params)


LimitSource = RequestKey | VehicleParams


@dataclass(frozen=True, slots=True)
class LimitOrigin:
    """Where the ``Limits`` field ``limit`` came from, when not from its request key."""

    limit: str
    source: LimitSource


@dataclass(frozen=True, slots=True)
class Limits:
    """Clearance above ground, turn and climb angles, ceilings (metres, degrees; None = none).

    ``vertical_error_m`` is the DEM's vertical error, added to ``clearance_m`` wherever
    clearance is judged (``required_m``). ``origins`` names the limits that did not come
    from their request key (``source``).

    Raises
    ------
    InputError
        For a value outside ``LIMIT_RANGES``, naming the request key.
    """

    clearance_m: float = DEFAULT_CLEARANCE_M
    max_turn_deg: float = 60.0
    max_climb_deg: float = 45.0
    ceiling_amsl_m: float | None = None
    ceiling_agl_m: float | None = None
    vertical_error_m: float = 0.0
    origins: tuple[LimitOrigin, ...] = ()

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "origins":
                continue
            value = getattr(self, f.name)
            if value is None and f.default is None:
                continue
            key, low, high, low_open = LIMIT_RANGES[f.name]
            inside = isinstance(value, int | float) and math.isfinite(value) and (
                low is None or value > low or (not low_open and value == low)) and (
                high is None or value <= high)
            if not inside:
                shown = f"{value:g}" if isinstance(value, int | float) else repr(value)
                raise InputError(f"must be {_allowed(low, high, low_open)}, got {shown}",
                                 field=key)

    def source(self, limit: str) -> LimitSource:
        """Where the field ``limit`` came from: its origin, else its request key."""
        for origin in self.origins:
            if origin.limit == limit:
                return origin.source
        return RequestKey(LIMIT_RANGES[limit][0])

    @property
    def required_m(self) -> float:
        """The clearance every en-route leg must prove on the DEM, metres."""
        return self.clearance_m + self.vertical_error_m


def _allowed(low: float | None, high: float | None, low_open: bool) -> str:
    if low is None:
        return "a finite number"
    if high is None:
        return f"{'>' if low_open else '>='} {low:g}"
    return f"in {'(' if low_open else '['}{low:g}, {high:g}]"


PAPER_LIMITS = Limits(clearance_m=5.0, ceiling_amsl_m=200.0)
"""The paper's h_min = ground + 5 m and h_max = 200 m, with its 60 and 45 degree limits."""
