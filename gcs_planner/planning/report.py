"""Per-leg report of a planned path or a mission's flown legs, and the verdict on them.

Clearance always comes from ``terrain.clearance.leg_clearance``, the exact lowest height
above the DEM's bilinear surface along each straight leg, never from the optimizer's grid or
a sampler. A plan is only called safe when that exact check proves the required clearance
(plus the DEM's vertical error) along every en-route leg.

Leg kinds: ``route`` legs join the planned waypoints (turn and climb limits apply);
``takeoff``/``landing`` are the vertical legs over the launch and landing points, which must
only stay above ground; ``return`` is an RTL's straight flight home, ``jump`` a DO_JUMP's
leg back to its target and ``transit`` any other flown leg, all judged for clearance like
route legs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs_planner.planning.limits import Limits
from gcs_planner.terrain.clearance import PathClearance, leg_clearance
from gcs_planner.terrain.dem import Terrain

__all__ = ["SegmentReport", "segment_reports", "leg_reports", "verdict",
           "turn_angles_deg", "climb_angles_deg", "clearance_text", "LEG_KINDS"]

FloatArray = NDArray[np.float64]
_ANGLE_TOLERANCE_DEG = 1e-6
LEG_KINDS = ("route", "takeoff", "landing", "return", "jump", "transit")


@dataclass(frozen=True, slots=True)
class SegmentReport:
    """One leg, from vertex ``from_seq`` to ``to_seq`` (path node indices, or the mission's
    wire seqs).

    Clearance is the exact lowest height above the DEM along the leg (metres) and where it
    occurs (degrees, fraction 0..1 along the leg); ``max_agl_m`` the highest; ``max_amsl_m``
    the higher end's altitude; ``turn_deg`` the larger horizontal turn at the leg's two ends;
    ``climb_deg`` the flight-path angle; ``unknown`` True if part of the leg lies on a void or
    off the DEM; ``kind`` one of ``LEG_KINDS``.
    """

    index: int
    length_m: float
    horizontal_m: float
    min_clearance_m: float
    min_lat: float
    min_lon: float
    min_fraction: float
    max_agl_m: float
    turn_deg: float
    climb_deg: float
    unknown: bool
    kind: str = "route"
    from_seq: int = 0
    to_seq: int = 1
    max_amsl_m: float = float("nan")

    @property
    def terminal(self) -> bool:
        """A vertical takeoff or landing leg (judged only for staying above ground)."""
        return self.kind in ("takeoff", "landing")


def turn_angles_deg(xy: FloatArray) -> FloatArray:
    """(n,) horizontal turn at every node of an (n, 2) track, degrees (0 at both ends)."""
    d = np.diff(xy, axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    dot = (d[:-1] * d[1:]).sum(axis=1)
    out = np.zeros(xy.shape[0])
    out[1:-1] = np.degrees(np.arctan2(np.abs(cross), dot))
    return out


def climb_angles_deg(rise_m: FloatArray, horizontal_m: FloatArray) -> FloatArray:
    """(L,) flight-path angle of legs rising (or sinking) ``rise_m`` over ``horizontal_m``,
    degrees (90 for a vertical leg)."""
    return np.degrees(np.arctan2(np.abs(rise_m), horizontal_m))


def _kinds(clear: PathClearance, route: NDArray[np.bool_]) -> list[str]:
    n = clear.n_legs
    lead = np.logical_and.accumulate(clear.terminal)
    kinds = []
    for i in range(n):
        if route[i]:
            kinds.append("route")
        elif clear.terminal[i]:
            kinds.append("takeoff" if lead[i] else "landing")
        else:
            kinds.append("transit")
    return kinds


def leg_reports(clear: PathClearance, seqs: NDArray[np.intp], alts: FloatArray,
                route: NDArray[np.bool_], turn_deg: FloatArray, climb_deg: FloatArray
                ) -> tuple[SegmentReport, ...]:
    """Reports for L legs whose exact clearance is ``clear``.

    ``seqs`` and ``alts`` (L, 2) give each leg's end vertices (numbers, AMSL metres);
    ``route`` (L,) marks the planned legs, whose turn and climb (``turn_deg``, ``climb_deg``)
    come from the planner's own geometry; other legs report no turn and the climb of their
    ends. Kinds: route, takeoff, landing, transit.
    """
    ends = np.asarray(alts, dtype=np.float64)
    climb = np.where(route, climb_deg,
                     climb_angles_deg(ends[:, 1] - ends[:, 0], clear.horizontal_m))
    top = ends.max(axis=1)
    kinds = _kinds(clear, route)
    return tuple(
        SegmentReport(i, float(clear.length_m[i]), float(clear.horizontal_m[i]),
                      float(clear.min_clearance_m[i]), float(clear.min_lat[i]),
                      float(clear.min_lon[i]), float(clear.min_fraction[i]),
                      float(clear.max_agl_m[i]), float(turn_deg[i] if route[i] else 0.0),
                      float(climb[i]), bool(clear.unknown[i]), kinds[i], int(seqs[i][0]),
                      int(seqs[i][1]), float(top[i]))
        for i in range(clear.n_legs))


def segment_reports(route_xyz: FloatArray, geodetic: FloatArray,
                    terrain: Terrain) -> tuple[tuple[SegmentReport, ...], PathClearance]:
    """Reports for the legs of a planned path given in both frames, (n, 3) each.

    Turn and climb limits are judged on the optimizer's geometry (``route_xyz``: route
    frame, altitudes before rounding; rounding up to the centimetre steepens a 250 m leg by
    at most 0.002 deg); lengths and the exact clearance use the geodetic legs as the vehicle
    flies them (``geodetic``, as the mission stores them). Every leg is a ``route`` leg.
    """
    clear = leg_clearance(geodetic, terrain)
    turns = turn_angles_deg(route_xyz[:, :2])
    leg_turn = np.maximum(turns[:-1], turns[1:])
    step = np.diff(route_xyz, axis=0)
    climb = climb_angles_deg(step[:, 2], np.hypot(step[:, 0], step[:, 1]))
    route = np.ones(clear.n_legs, dtype=bool)
    nodes = np.arange(clear.n_legs + 1)
    seqs = np.column_stack([nodes[:-1], nodes[1:]])
    alts = np.column_stack([geodetic[:-1, 2], geodetic[1:, 2]])
    return leg_reports(clear, seqs, alts, route, leg_turn, climb), clear


def clearance_text(value_m: float) -> str:
    """A clearance for a message, rounded down to the centimetre so that a value below a
    limit never reads as it ("-" when unknown)."""
    return "-" if math.isnan(value_m) else f"{math.floor(value_m * 100.0) / 100.0:.2f}"


def _leg(s: SegmentReport) -> str:
    kind = "" if s.kind == "route" else f"{s.kind} "
    return f"{kind}leg {s.index} (seq {s.from_seq}->{s.to_seq})"


def _where(s: SegmentReport) -> str:
    return f"{_leg(s)} near ({s.min_lat:.7f}, {s.min_lon:.7f})"


_RETURN_NOTE = ("; RTL flies straight home, no lower than where it starts, without avoiding "
                "terrain")


def _clearance_fault(s: SegmentReport, limits: Limits) -> str | None:
    if s.unknown:
        return f"{_leg(s)} crosses a DEM void or leaves the DEM"
    if s.terminal:
        if not s.min_clearance_m >= 0.0:
            return f"{_where(s)}: the {s.kind} leg is {-s.min_clearance_m:.2f} m below ground"
        return None
    if not s.min_clearance_m >= limits.required_m:
        error = (f" ({limits.clearance_m:g} m + {limits.vertical_error_m:g} m DEM error)"
                 if limits.vertical_error_m else "")
        note = _RETURN_NOTE if s.kind == "return" else ""
        return (f"{_where(s)}: clearance {clearance_text(s.min_clearance_m)} m is below the "
                f"required {limits.required_m:g} m{error}{note}")
    return None


def verdict(segments: tuple[SegmentReport, ...], limits: Limits) -> tuple[bool, str]:
    """(feasible, reason): the first limit the legs break, or ``"ok"``.

    Clearance applies to every flown leg (terminal legs: only above ground), the ceilings
    to every leg including the takeoff climb, turn and climb limits to the planned
    (``route``) legs.
    """
    for s in segments:
        fault = _clearance_fault(s, limits)
        if fault is not None:
            return False, fault
    route = [s for s in segments if s.kind == "route"]
    checks = (
        ("turn", route, "turn_deg", limits.max_turn_deg, "deg"),
        ("climb angle", route, "climb_deg", limits.max_climb_deg, "deg"),
        ("height above ground", list(segments), "max_agl_m", limits.ceiling_agl_m, "m"),
    )
    for name, legs, attr, limit, unit in checks:
        values = [getattr(s, attr) for s in legs]
        if limit is not None and values and max(values) > limit + _ANGLE_TOLERANCE_DEG:
            s = legs[int(np.argmax(values))]
            return False, (f"{_leg(s)}: {name} "
                           f"{getattr(s, attr):.1f} {unit} exceeds {limit:g} {unit}")
    if limits.ceiling_amsl_m is not None and segments:
        s = max(segments, key=lambda leg: leg.max_amsl_m)
        if s.max_amsl_m > limits.ceiling_amsl_m:
            return False, (f"{_leg(s)}: {s.max_amsl_m:.2f} m "
                           f"AMSL is above the ceiling {limits.ceiling_amsl_m:g} m")
    return True, "ok"
