"""How a plane flies a survey's lines: in an order whose turns it can fly, entered from far
enough back that it is on the line when the camera starts.

A copter turns where it stands, so it flies the lines side by side. A plane turns on a
circle: between lines closer than its turn's diameter it would swing wide past the next
line and meet it at an angle. So consecutive lines are kept at least ``gap_m`` apart (two
loiter radii by default): lines are taken greedily, each the nearest one not yet flown
that far from the last; when every line left is closer (the last few), the farthest is
taken and the lead-in absorbs the tighter turn (the plane swings wide and settles on the
line before its first photo). Each line is flown the other
way from the one before (the turn is a U-turn either way).

Each line is entered ``lead_m`` before its first photo and left as far after its last,
so the plane has settled on the line, after a turn, before the camera starts.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gcs_planner.survey.lines import Line

__all__ = ["PlanePattern", "plane_order", "lateral_offsets", "pattern_for"]


@dataclass(frozen=True, slots=True)
class PlanePattern:
    """A plane's survey pattern: ``gap_m`` the least distance between consecutive lines,
    ``lead_m`` the straight run before each line's first photo and after its last,
    ``runup_m`` the straight before the first line's (it arrives there from its transit at
    any angle), ``cross_track_m`` how far off its line the plane may be while the camera is
    on (the coverage is proven for every photo anywhere that far from its place and as
    low as the band's bottom),
    ``alt_error_m`` how far from its modelled height it may fly (the band is held that
    much narrower)."""

    gap_m: float
    lead_m: float
    runup_m: float
    cross_track_m: float
    alt_error_m: float = 0.0


def lateral_offsets(lines: Sequence[Line]) -> np.ndarray:
    """Each line's offset across the pattern (metres, along the perpendicular to the first
    line's direction, from the first line's start)."""
    a, b = np.asarray(lines[0].start), np.asarray(lines[0].end)
    u = b - a
    norm = float(np.hypot(*u))
    if norm < 1e-9:  # a one-photo line: take the direction to its turn-out point
        u = np.asarray(lines[0].out_at) - a
        norm = float(np.hypot(*u))
    u = u / norm
    across = np.array([-u[1], u[0]])
    return np.array([float((np.asarray(line.start) - a) @ across) for line in lines])


def plane_order(lines: Sequence[Line], gap_m: float) -> list[Line]:
    """``lines`` (side by side, as ``survey_lines`` gives them) in the order a plane flies
    them from the first: each next the nearest line not yet flown at least ``gap_m`` away
    across (else the farthest left, when all are nearer), each flown against the last."""
    if len(lines) <= 1:
        return list(lines)
    offsets = lateral_offsets(lines)
    forward = [line if k % 2 == 0 else line.reversed() for k, line in enumerate(lines)]
    left = list(range(1, len(lines)))
    order = [0]
    while left:
        here = offsets[order[-1]]
        apart = [abs(offsets[j] - here) for j in left]
        wide = [(d, j) for d, j in zip(apart, left, strict=True) if d >= gap_m - 1e-6]
        _, nxt = min(wide) if wide else max(zip(apart, left, strict=True))
        order.append(nxt)
        left.remove(nxt)
    return [forward[j] if i % 2 == 0 else forward[j].reversed() for i, j in enumerate(order)]


def pattern_for(loiter_radius_m: float, lead_m: float, cross_track_m: float,
                alt_error_m: float) -> PlanePattern:
    """The pattern for a plane circling at ``loiter_radius_m``: lines two radii apart, the
    first entered after a run-up of as much again."""
    return PlanePattern(gap_m=2.0 * loiter_radius_m, lead_m=max(lead_m, 0.0),
                        runup_m=2.0 * loiter_radius_m, cross_track_m=cross_track_m,
                        alt_error_m=alt_error_m)
