"""The transit: the way from where the vehicle really is to the mission's first item.

The plan proves every leg from the planned start. A vehicle that stands elsewhere (or is
taken over in the air) first flies from where it is: on the ground it climbs where it
stands to the takeoff altitude (as its firmware flies NAV_TAKEOFF) and then flies straight
to the first item it is sent to; in the air it flies straight there at once. That way gets
the same exact clearance verdict as every other leg, with the vehicle's own home for
altitudes relative to home (an error in its home shifts every such altitude).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from gcs_planner.mission.commands import NAV_TAKEOFF, NAV_VTOL_TAKEOFF
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.legs import (
    ClearanceLimit,
    LegKind,
    LegReport,
    Verdict,
    judge,
    reports_from_clearance,
)
from gcs_planner.mission.model import Home
from gcs_planner.mission.track import item_alt_amsl
from gcs_planner.terrain.dem import Terrain, flat_distance_m

__all__ = ["Transit", "judge_transit", "CLIMB_OUT_M"]

Position = tuple[float, float, float]  # lat deg, lon deg, alt AMSL m

_TAKEOFFS = frozenset({NAV_TAKEOFF, NAV_VTOL_TAKEOFF})
CLIMB_OUT_M = 10.0
"""A transit leg shorter than this horizontally is the climb-out over the launch point (a
GPS's few metres from the planned start must not turn the takeoff's top into a leg that
has to keep the en-route clearance)."""


@dataclass(frozen=True, slots=True)
class Transit:
    """The transit's legs (kind ``climb``, vertical over the vehicle, or ``transit``) through
    ``points`` (leg i runs ``points[i]`` to ``points[i + 1]``), judged like every leg:
    ``safe`` when the climb stays above ground and every other leg keeps ``required_m`` over
    known ground."""

    legs: tuple[LegReport, ...]
    points: tuple[Position, ...]
    required_m: float

    @property
    def verdict(self) -> Verdict:
        return judge(self.legs, ClearanceLimit(self.required_m))

    @property
    def safe(self) -> bool:
        return self.verdict.feasible

    @property
    def lowest(self) -> LegReport | None:
        """The transit leg without DEM data, else the one with the lowest clearance."""
        flown = [leg for leg in self.legs if leg.kind is LegKind.TRANSIT]
        return min(flown, key=lambda leg: (not leg.unknown, leg.min_clearance_m), default=None)

    def ends(self, leg: LegReport) -> tuple[Position, Position]:
        """Where ``leg`` starts and ends."""
        return self.points[leg.index], self.points[leg.index + 1]

    def text(self) -> str:
        """One line: the lowest clearance and where, or why it is unknown."""
        low = self.lowest
        if low is None:
            climb = self.legs[0] if self.legs else None
            if climb is not None and not climb.min_clearance_m >= 0:
                return (f"the takeoff climb over the vehicle ends "
                        f"{-climb.min_clearance_m:.1f} m below ground")
            return "no transit: the vehicle climbs to the mission's first item where it stands"
        start, end = self.ends(low)
        if low.unknown:
            return (f"the transit to item {low.to_seq} leaves our DEM (from {start[0]:.6f}, "
                    f"{start[1]:.6f})")
        climb = next((leg for leg in self.legs if leg.kind is LegKind.CLIMB), None)
        below = ""
        if climb is not None and not climb.min_clearance_m >= 0:
            below = f"; the takeoff climb ends {-climb.min_clearance_m:.1f} m below ground"
        length = flat_distance_m(*start[:2], *end[:2])
        return (f"transit of {length:,.0f} m from the vehicle to item {low.to_seq}: lowest "
                f"clearance {low.min_clearance_m:.1f} m at {low.min_lat:.6f}, "
                f"{low.min_lon:.6f} (required {self.required_m:g} m){below}")


def _first_target(items: tuple[MissionItem, ...], start_item: int | None
                  ) -> tuple[MissionItem | None, MissionItem | None]:
    """(takeoff item or None, the first positional item flown to after it)."""
    positional = [i for i in items if i.positional and i.command < 100 and i.seq > 0]
    takeoff = next((i for i in positional if i.command in _TAKEOFFS), None)
    after = [i for i in positional if i.command not in _TAKEOFFS and (i.x or i.y)]
    if start_item is not None:
        after = [i for i in after if i.seq >= start_item]
    return takeoff, (after[0] if after else None)


def _at_top(leg: LegReport, top: Position, terrain: Terrain) -> LegReport:
    """A climb judged at the top it climbs to (vertical from where the vehicle stands)."""
    ground = terrain.height_at(top[0], top[1])
    low = top[2] - ground
    return dataclasses.replace(leg, min_clearance_m=low, min_lat=top[0], min_lon=top[1],
                               min_fraction=1.0, ground_m=ground,
                               unknown=leg.unknown or not math.isfinite(low))


def judge_transit(items: tuple[MissionItem, ...], position: Position, home: Home,
                  terrain: Terrain, *, in_air: bool, required_m: float,
                  start_item: int | None = None) -> Transit:
    """The transit from ``position`` (lat, lon degrees, alt AMSL metres) into ``items`` (the
    wire list, ArduPilot's home row at seq 0 included or not) as the vehicle flies it,
    judged exactly over ``terrain``.

    ``home`` is the vehicle's own home (relative altitudes are above it); on the ground
    (``in_air`` False) a takeoff item is climbed to over ``position`` first; ``start_item``
    is the wire seq the flight starts from (``fly --from-item``), else the first item.
    """
    from gcs_planner.terrain.clearance import segment_clearance

    takeoff, target = _first_target(items, start_item)
    points: list[Position] = [position]
    kinds: list[LegKind] = []
    seqs: list[tuple[int | None, int]] = []
    lat, lon, _ = position
    if not in_air and takeoff is not None:
        points.append((lat, lon, item_alt_amsl(takeoff, home, terrain, lat_deg=lat,
                                               lon_deg=lon)))
        kinds.append(LegKind.CLIMB)
        seqs.append((None, takeoff.seq))
    if target is not None:
        points.append((target.lat_deg, target.lon_deg, item_alt_amsl(target, home, terrain)))
        kinds.append(LegKind.TRANSIT)
        seqs.append((seqs[-1][1] if seqs else None, target.seq))
    if len(points) < 2:
        return Transit((), tuple(points), required_m)
    p = np.array(points, dtype=np.float64)
    horizontal = [flat_distance_m(*a[:2], *b[:2])
                  for a, b in zip(points[:-1], points[1:], strict=True)]
    # a leg that stays over the launch point is part of the climb-out, which (as the plan's
    # takeoff legs) must only stay above ground
    kinds = [LegKind.CLIMB if h < CLIMB_OUT_M else k
             for k, h in zip(kinds, horizontal, strict=True)]
    clear = segment_clearance(p[:-1], p[1:], terrain,
                              terminal=np.array([k.terminal for k in kinds]))
    legs = reports_from_clearance(clear, seqs, np.column_stack([p[:-1, 2], p[1:, 2]]), kinds)
    legs = tuple(_at_top(leg, points[i + 1], terrain) if leg.kind is LegKind.CLIMB else
                 dataclasses.replace(leg, unknown=leg.unknown
                                     or not math.isfinite(leg.min_clearance_m))
                 for i, leg in enumerate(legs))
    return Transit(legs, tuple(points), required_m)
