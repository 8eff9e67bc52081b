"""One report per flown leg and one verdict on them, for plan, check, show, plot and transit.

A leg's clearance is always the exact one (``terrain.clearance``): the lowest height above
the DEM's bilinear surface along the leg, and where it lies. Every leg is judged alike: a
takeoff, climb or landing leg (``LegKind.terminal``) must only stay above ground, every
other leg must keep the required clearance (the clearance plus the DEM's vertical error),
and a leg on a void or off the DEM proves nothing, so it fails. Judged against the
planner's ``Limits``, the turn and climb of the planned (``route``) legs and the ceilings of
every leg count too (a climb limit derived from an airframe's parameters is refused naming
them). ``Verdict.to_json`` is the one JSON form of the legs and the verdict.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from gcs_planner.planning.limits import Limits, VehicleParams
from gcs_planner.planning.report import climb_angles_deg

if TYPE_CHECKING:
    from gcs_planner.planning.planner import RoutePlan
    from gcs_planner.terrain.clearance import PathClearance

__all__ = ["LegKind", "LegStatus", "VerdictStatus", "LegReport", "ClearanceLimit", "Verdict",
           "judge", "leg_kinds", "reports_from_clearance", "path_legs", "planned_legs",
           "climb_angles_deg", "clearance_text"]

_ANGLE_TOLERANCE_DEG = 1e-6


class LegKind(StrEnum):
    """What a leg is; its value is the ``kind`` of every JSON form."""

    ROUTE = "route"  # between two (planned) waypoints; turn and climb limits apply
    TAKEOFF = "takeoff"  # the vertical climb over the launch point (a plane's climb-out)
    CLIMB = "climb"  # a transit's climb where the vehicle stands
    TRANSIT = "transit"  # any other flown leg, and the way from the vehicle to the mission
    RETURN = "return"  # an RTL's straight flight home
    JUMP = "jump"  # a DO_JUMP's leg back to its target
    LANDING = "landing"  # the vertical descent over the landing point (a plane's glide)
    LOITER = "loiter"  # a plane's circle at a loiter item, all round

    @property
    def terminal(self) -> bool:
        """A vertical leg at either end, judged only for staying above ground."""
        return self in (LegKind.TAKEOFF, LegKind.CLIMB, LegKind.LANDING)


class LegStatus(StrEnum):
    """One leg's verdict, as tables and ``check --json`` show it."""

    OK = "OK"
    VERTICAL = "VERTICAL"  # a terminal leg that stays above ground
    LOW = "LOW"
    BELOW_GROUND = "BELOW GROUND"  # a terminal leg that does not
    NO_DATA = "NO DATA"


class VerdictStatus(StrEnum):
    SAFE = "safe"
    UNSAFE = "unsafe"
    NO_LEGS = "no legs"  # fewer than two flight positions


def _number(value: float) -> float | None:
    """JSON has no NaN or infinity: an unknown or unbounded value is null."""
    return value if math.isfinite(value) else None


@dataclass(frozen=True, slots=True)
class LegReport:
    """One flown leg, ``from_seq`` to ``to_seq`` (wire seqs, or path node indices; ``from_seq``
    None: from where the vehicle is), and its exact clearance over the DEM.

    ``min_clearance_m`` is the lowest height above the DEM along the leg (metres; NaN: no
    ground data), at ``min_lat``/``min_lon`` (degrees), ``min_fraction`` (0..1) along the
    leg, over ground ``ground_m``; ``max_agl_m`` the highest (-inf: no data);
    ``start_alt_m``/``end_alt_m`` the ends' altitudes AMSL; ``turn_deg`` the larger
    horizontal turn at the ends of a planned leg (0 for every other leg); ``climb_deg`` the
    flight-path angle; ``unknown`` True if part of the leg lies on a void or off the DEM.
    """

    index: int
    kind: LegKind
    from_seq: int | None
    to_seq: int
    length_m: float
    horizontal_m: float
    min_clearance_m: float
    min_lat: float
    min_lon: float
    min_fraction: float
    ground_m: float
    max_agl_m: float
    start_alt_m: float
    end_alt_m: float
    unknown: bool
    turn_deg: float = 0.0
    climb_deg: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", LegKind(self.kind))  # "route" -> LegKind.ROUTE

    @property
    def terminal(self) -> bool:
        """A vertical takeoff, climb or landing leg (judged only for staying above ground)."""
        return self.kind.terminal

    @property
    def jump(self) -> bool:
        return self.kind is LegKind.JUMP

    @property
    def max_amsl_m(self) -> float:
        """The higher end's altitude AMSL, metres."""
        return max(self.start_alt_m, self.end_alt_m)

    @property
    def min_along_m(self) -> float:
        """Horizontal distance from the leg's start to its lowest point, metres."""
        return self.min_fraction * self.horizontal_m

    @property
    def name(self) -> str:
        """``"leg 3 (seq 4->5)"``, with the kind first unless it is a route leg."""
        kind = "" if self.kind is LegKind.ROUTE else f"{self.kind} "
        seqs = f"seq {self.from_seq}->" if self.from_seq is not None else "to seq "
        return f"{kind}leg {self.index} ({seqs}{self.to_seq})"

    def required_m(self, required_m: float) -> float:
        """What this leg must keep when the mission must keep ``required_m``: 0 (above
        ground) for a terminal leg."""
        return 0.0 if self.terminal else required_m

    def keeps(self, required_m: float) -> bool:
        """True if the leg proves its clearance (NaN or unknown ground never does)."""
        return not self.unknown and self.min_clearance_m >= self.required_m(required_m)

    def status(self, required_m: float) -> LegStatus:
        if self.unknown:
            return LegStatus.NO_DATA
        if not self.keeps(required_m):
            return LegStatus.BELOW_GROUND if self.terminal else LegStatus.LOW
        return LegStatus.VERTICAL if self.terminal else LegStatus.OK

    def to_json(self, required_m: float) -> dict[str, Any]:
        """The one JSON form of a leg, judged against ``required_m``: the keys of ``plan
        --json`` (``min_lat``, ``unknown``, ...) and of ``check --json`` (``at_lat``,
        ``status``, ...) alike, null for an unknown number."""
        at_lat, at_lon = _number(self.min_lat), _number(self.min_lon)
        return {
            "leg": self.index, "from_seq": self.from_seq, "to_seq": self.to_seq,
            "kind": self.kind.value, "length_m": _number(self.length_m),
            "horizontal_m": _number(self.horizontal_m),
            "min_clearance_m": _number(self.min_clearance_m),
            "min_lat": at_lat, "min_lon": at_lon, "at_lat": at_lat, "at_lon": at_lon,
            "at_fraction": _number(self.min_fraction),
            "at_distance_m": _number(self.min_along_m), "ground_m": _number(self.ground_m),
            "max_agl_m": _number(self.max_agl_m), "max_amsl_m": _number(self.max_amsl_m),
            "climb_deg": _number(self.climb_deg), "turn_deg": _number(self.turn_deg),
            "unknown": self.unknown, "terminal": self.terminal, "jump": self.jump,
            "required_clearance_m": self.required_m(required_m),
            "ok": self.keeps(required_m), "status": self.status(required_m).value,
        }


@dataclass(frozen=True, slots=True)
class ClearanceLimit:
    """A clearance-only requirement (check, transit, plot): no turn, climb or ceiling."""

    clearance_m: float
    vertical_error_m: float = 0.0

    @property
    def required_m(self) -> float:
        return self.clearance_m + self.vertical_error_m


@dataclass(frozen=True, slots=True)
class Verdict:
    """The legs and what they prove: ``fault`` is the first limit they break (None: none).

    ``required_m`` (``clearance_m`` plus the DEM's ``vertical_error_m``) is what every
    en-route leg had to keep; ``offending`` the legs that do not keep theirs.
    """

    legs: tuple[LegReport, ...]
    clearance_m: float
    vertical_error_m: float
    fault: str | None

    @property
    def required_m(self) -> float:
        return self.clearance_m + self.vertical_error_m

    @property
    def offending(self) -> tuple[LegReport, ...]:
        return tuple(leg for leg in self.legs if not leg.keeps(self.required_m))

    @property
    def status(self) -> VerdictStatus:
        if not self.legs:
            return VerdictStatus.NO_LEGS
        unsafe = self.fault is not None or bool(self.offending)
        return VerdictStatus.UNSAFE if unsafe else VerdictStatus.SAFE

    @property
    def feasible(self) -> bool:
        """Nothing is broken (also true without legs, where nothing is flown)."""
        return self.status is not VerdictStatus.UNSAFE

    @property
    def reason(self) -> str:
        """The fault, or ``"ok"`` (the words of ``plan --json``)."""
        return "ok" if self.fault is None else self.fault

    @property
    def lowest(self) -> LegReport | None:
        """The en-route leg with the lowest known clearance (None if there is none)."""
        known = [leg for leg in self.legs
                 if not leg.terminal and not math.isnan(leg.min_clearance_m)]
        return min(known, key=lambda leg: leg.min_clearance_m, default=None)

    @property
    def min_clearance_m(self) -> float:
        """Lowest clearance over the en-route legs, metres (NaN if none is known)."""
        low = self.lowest
        return math.nan if low is None else low.min_clearance_m

    def legs_json(self) -> list[dict[str, Any]]:
        return [leg.to_json(self.required_m) for leg in self.legs]

    def to_json(self) -> dict[str, Any]:
        """The verdict with every leg: ``check --json``'s keys plus ``feasible``,
        ``reason`` and ``lowest_leg`` (the leg number, null if none)."""
        rows = self.legs_json()
        low = self.lowest
        return {
            "verdict": self.status.value, "feasible": self.feasible, "reason": self.reason,
            "required_clearance_m": self.required_m, "clearance_m": self.clearance_m,
            "vertical_error_m": self.vertical_error_m,
            "min_clearance_m": _number(self.min_clearance_m),
            "lowest_leg": None if low is None else low.index, "legs": rows,
            "offending_legs": [rows[i] for i, leg in enumerate(self.legs)
                               if not leg.keeps(self.required_m)],
        }


def clearance_text(value_m: float) -> str:
    """A clearance for a message, rounded down to the centimetre so that a value below a
    limit never reads as it ("-" when unknown)."""
    return "-" if math.isnan(value_m) else f"{math.floor(value_m * 100.0) / 100.0:.2f}"


_RETURN_NOTE = ("; RTL flies straight home, no lower than where it starts, without avoiding "
                "terrain")


def _clearance_fault(leg: LegReport, limits: Limits | ClearanceLimit) -> str | None:
    if leg.keeps(limits.required_m):
        return None
    if leg.unknown:
        return f"{leg.name} crosses a DEM void or leaves the DEM"
    where = f"{leg.name} near ({leg.min_lat:.7f}, {leg.min_lon:.7f})"
    if leg.terminal:
        return f"{where}: the {leg.kind} leg is {-leg.min_clearance_m:.2f} m below ground"
    climb = _climb_fault(leg, limits, where) if isinstance(limits, Limits) else None
    if climb is not None:
        return climb
    error = (f" ({limits.clearance_m:g} m + {limits.vertical_error_m:g} m DEM error)"
             if limits.vertical_error_m else "")
    note = _RETURN_NOTE if leg.kind is LegKind.RETURN else ""
    return (f"{where}: clearance {clearance_text(leg.min_clearance_m)} m is below the "
            f"required {limits.required_m:g} m{error}{note}")


def _climb_fault(leg: LegReport, limits: Limits, where: str) -> str | None:
    """A leg too low where its airframe could not have climbed clear: the climb angle from
    the leg's start over its lowest point that keeping the clearance needs, when it is above
    a climb limit derived from the airframe's parameters (None otherwise)."""
    source = limits.source("max_climb_deg")
    if not isinstance(source, VehicleParams):
        return None
    rise = leg.ground_m + limits.required_m - leg.start_alt_m
    need = math.degrees(math.atan2(rise, leg.min_along_m))
    if need <= limits.max_climb_deg:
        return None
    return (f"{where}: keeping {limits.required_m:g} m above the terrain needs a climb of "
            f"{need:.1f} deg, above the {source.airframe}'s {limits.max_climb_deg:.1f} deg "
            f"({source.text})")


def _limit_fault(legs: Sequence[LegReport], limits: Limits) -> str | None:
    """Turn and climb of the route legs, height above ground of every leg, then the AMSL
    ceiling: the first one broken."""
    route = [leg for leg in legs if leg.kind is LegKind.ROUTE]
    checks = (
        ("turn", route, "turn_deg", limits.max_turn_deg, "deg"),
        ("climb angle", route, "climb_deg", limits.max_climb_deg, "deg"),
        ("height above ground", list(legs), "max_agl_m", limits.ceiling_agl_m, "m"),
    )
    for name, judged, attr, limit, unit in checks:
        values = [getattr(leg, attr) for leg in judged]
        if limit is not None and values and max(values) > limit + _ANGLE_TOLERANCE_DEG:
            leg = judged[int(np.argmax(values))]
            source = limits.source("max_climb_deg")
            if attr == "climb_deg" and isinstance(source, VehicleParams):
                return (f"{leg.name} climbs {leg.climb_deg:.1f} deg, above the "
                        f"{source.airframe}'s {limit:.1f} deg ({source.text})")
            return (f"{leg.name}: {name} {getattr(leg, attr):.1f} {unit} exceeds "
                    f"{limit:g} {unit}")
    if limits.ceiling_amsl_m is not None and legs:
        leg = max(legs, key=lambda s: s.max_amsl_m)
        if leg.max_amsl_m > limits.ceiling_amsl_m:
            return (f"{leg.name}: {leg.max_amsl_m:.2f} m AMSL is above the ceiling "
                    f"{limits.ceiling_amsl_m:g} m")
    return None


def judge(legs: Sequence[LegReport], limits: Limits | ClearanceLimit) -> Verdict:
    """The verdict on ``legs``: the first leg that does not keep its clearance, else (for
    the planner's ``Limits``) the first turn, climb or ceiling broken.

    Parameters
    ----------
    legs : the flown legs, in order.
    limits : ``Limits`` (plan) or a clearance-only ``ClearanceLimit`` (check, transit, plot).
    """
    fault = next((f for f in (_clearance_fault(leg, limits) for leg in legs) if f), None)
    if fault is None and isinstance(limits, Limits):
        fault = _limit_fault(legs, limits)
    return Verdict(tuple(legs), limits.clearance_m, limits.vertical_error_m, fault)


def leg_kinds(terminal: ArrayLike, route: ArrayLike, *, jump: ArrayLike | None = None,
              returns: ArrayLike | None = None) -> tuple[LegKind, ...]:
    """The kind of each of L legs from (L,) flags, in this order: a DO_JUMP's leg back
    (``jump``); a terminal leg (takeoff while the run from the first leg lasts, else
    landing); an RTL's leg home (``returns``); a planned leg (``route``); else transit."""
    end = np.asarray(terminal, dtype=bool)
    lead = np.logical_and.accumulate(end)
    none = np.zeros(end.shape, bool)
    back = none if jump is None else np.asarray(jump, dtype=bool)
    home = none if returns is None else np.asarray(returns, dtype=bool)
    planned = np.asarray(route, dtype=bool)
    kinds = []
    for i in range(end.size):
        if back[i]:
            kinds.append(LegKind.JUMP)
        elif end[i]:
            kinds.append(LegKind.TAKEOFF if lead[i] else LegKind.LANDING)
        elif home[i]:
            kinds.append(LegKind.RETURN)
        else:
            kinds.append(LegKind.ROUTE if planned[i] else LegKind.TRANSIT)
    return tuple(kinds)


def reports_from_clearance(clear: PathClearance, seqs: Sequence[tuple[int | None, int]],
                           alts: ArrayLike, kinds: Sequence[LegKind], *,
                           turn_deg: ArrayLike | None = None,
                           climb_deg: ArrayLike | None = None) -> tuple[LegReport, ...]:
    """Reports for the L legs whose exact clearance is ``clear``.

    ``seqs`` gives each leg's (from, to) numbers, ``alts`` (L, 2) its ends' altitudes AMSL
    (metres), ``kinds`` its kind; ``turn_deg`` and ``climb_deg`` (L,) come from the
    planner's geometry where it has them (default: no turn, the climb of the ends).
    """
    ends = np.asarray(alts, dtype=np.float64).reshape(-1, 2)
    n = clear.n_legs
    turns = np.zeros(n) if turn_deg is None else np.asarray(turn_deg, dtype=np.float64)
    climbs = (climb_angles_deg(ends[:, 1] - ends[:, 0], clear.horizontal_m)
              if climb_deg is None else np.asarray(climb_deg, dtype=np.float64))
    return tuple(
        LegReport(i, kinds[i], seqs[i][0], seqs[i][1], float(clear.length_m[i]),
                  float(clear.horizontal_m[i]), float(clear.min_clearance_m[i]),
                  float(clear.min_lat[i]), float(clear.min_lon[i]),
                  float(clear.min_fraction[i]), float(clear.ground_m[i]),
                  float(clear.max_agl_m[i]), float(ends[i, 0]), float(ends[i, 1]),
                  bool(clear.unknown[i]), float(turns[i]), float(climbs[i]))
        for i in range(n))


def path_legs(points: ArrayLike, clear: PathClearance, *, turn_deg: ArrayLike | None = None,
              climb_deg: ArrayLike | None = None) -> tuple[LegReport, ...]:
    """Reports for the legs of a bare path ``points`` (N, 3: lat, lon degrees, alt AMSL
    metres) whose exact clearance is ``clear`` (``leg_clearance(points, terrain)``),
    numbered by node: the takeoff and landing legs over its ends, route legs between."""
    p = np.asarray(points, dtype=np.float64)
    seqs: list[tuple[int | None, int]] = [(i, i + 1) for i in range(clear.n_legs)]
    kinds = leg_kinds(clear.terminal, np.ones(clear.n_legs, bool))
    return reports_from_clearance(clear, seqs, np.column_stack([p[:-1, 2], p[1:, 2]]), kinds,
                                  turn_deg=turn_deg, climb_deg=climb_deg)


def planned_legs(plan: RoutePlan) -> tuple[LegReport, ...]:
    """The planner's path as legs (``path_legs``, numbered by node), with the turn and climb
    it optimized; ``judge(planned_legs(plan), limits)`` is the verdict on the path itself."""
    return path_legs(plan.geodetic, plan.clearance, turn_deg=plan.turn_deg,
                     climb_deg=plan.climb_deg)
