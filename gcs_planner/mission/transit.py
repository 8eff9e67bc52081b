"""The transit: the way from where the vehicle really is to the mission's first item.

The plan proves every leg from the planned start. A vehicle that stands elsewhere (or is
taken over in the air) first flies from where it is: on the ground it climbs where it
stands to the takeoff altitude (as its firmware flies NAV_TAKEOFF) and then flies straight
to the first item it is sent to; in the air it flies straight there at once. That way gets
the same exact clearance verdict as every other leg, with the vehicle's own home for
altitudes relative to home (an error in its home shifts every such altitude).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gcs_planner.mission.commands import NAV_TAKEOFF, NAV_VTOL_TAKEOFF
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Home
from gcs_planner.mission.track import item_alt_amsl
from gcs_planner.terrain.dem import Terrain, flat_distance_m

__all__ = ["TransitLeg", "Transit", "judge_transit"]

_TAKEOFFS = frozenset({NAV_TAKEOFF, NAV_VTOL_TAKEOFF})
CLIMB_OUT_M = 10.0
"""A transit leg shorter than this horizontally is the climb-out over the launch point (a
GPS's few metres from the planned start must not turn the takeoff's top into a leg that
has to keep the en-route clearance)."""


@dataclass(frozen=True, slots=True)
class TransitLeg:
    """One leg of the transit with its exact lowest clearance over the DEM and where."""

    kind: str  # "climb" (vertical, over the vehicle) or "transit"
    to_seq: int
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    min_clearance_m: float
    min_lat: float
    min_lon: float
    unknown: bool


@dataclass(frozen=True, slots=True)
class Transit:
    """The transit's legs and the verdict: ``safe`` when the climb stays above ground and
    every other leg keeps ``required_m`` over known ground."""

    legs: tuple[TransitLeg, ...]
    required_m: float

    @property
    def lowest(self) -> TransitLeg | None:
        flown = [leg for leg in self.legs if leg.kind == "transit"]
        return min(flown, key=lambda leg: (not leg.unknown, leg.min_clearance_m), default=None)

    @property
    def safe(self) -> bool:
        for leg in self.legs:
            if leg.unknown:
                return False
            need = 0.0 if leg.kind == "climb" else self.required_m
            if not leg.min_clearance_m >= need:
                return False
        return True

    def text(self) -> str:
        """One line: the lowest clearance and where, or why it is unknown."""
        low = self.lowest
        if low is None:
            climb = self.legs[0] if self.legs else None
            if climb is not None and not climb.min_clearance_m >= 0:
                return (f"the takeoff climb over the vehicle ends "
                        f"{-climb.min_clearance_m:.1f} m below ground")
            return "no transit: the vehicle climbs to the mission's first item where it stands"
        if low.unknown:
            return (f"the transit to item {low.to_seq} leaves our DEM (from {low.start[0]:.6f}, "
                    f"{low.start[1]:.6f})")
        climb = next((leg for leg in self.legs if leg.kind == "climb"), None)
        below = ""
        if climb is not None and not climb.min_clearance_m >= 0:
            below = f"; the takeoff climb ends {-climb.min_clearance_m:.1f} m below ground"
        length = flat_distance_m(*low.start[:2], *low.end[:2])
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


def judge_transit(items: tuple[MissionItem, ...], position: tuple[float, float, float],
                  home: Home, terrain: Terrain, *, in_air: bool, required_m: float,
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
    points: list[tuple[float, float, float]] = [position]
    kinds: list[str] = []
    seqs: list[int] = []
    lat, lon, _ = position
    if not in_air and takeoff is not None:
        points.append((lat, lon, item_alt_amsl(takeoff, home, terrain, lat_deg=lat,
                                               lon_deg=lon)))
        kinds.append("climb")
        seqs.append(takeoff.seq)
    if target is not None:
        points.append((target.lat_deg, target.lon_deg, item_alt_amsl(target, home, terrain)))
        kinds.append("transit")
        seqs.append(target.seq)
    if len(points) < 2:
        return Transit((), required_m)
    p = np.array(points, dtype=np.float64)
    horizontal = [flat_distance_m(*a[:2], *b[:2])
                  for a, b in zip(points[:-1], points[1:], strict=True)]
    # a leg that stays over the launch point is part of the climb-out, which (as the plan's
    # takeoff legs) must only stay above ground
    kinds = [k if k == "climb" or h >= CLIMB_OUT_M else "climb"
             for k, h in zip(kinds, horizontal, strict=True)]
    clear = segment_clearance(p[:-1], p[1:], terrain,
                              terminal=np.array([k == "climb" for k in kinds]))
    low = clear.min_clearance_m.copy()
    for i, kind in enumerate(kinds):
        if kind == "climb":  # vertical from where it stands: judged at the top it climbs to
            low[i] = points[i + 1][2] - terrain.height_at(points[i + 1][0], points[i + 1][1])
    legs = tuple(TransitLeg(kind, seq, points[i], points[i + 1], float(low[i]),
                            float(clear.min_lat[i]), float(clear.min_lon[i]),
                            bool(clear.unknown[i]) or not math.isfinite(low[i]))
                 for i, (kind, seq) in enumerate(zip(kinds, seqs, strict=True)))
    return Transit(legs, required_m)
