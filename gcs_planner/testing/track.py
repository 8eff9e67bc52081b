"""A flown track as a second connection heard it: positions and items reached, in order."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["FlownTrack", "ItemReached", "TrackEvent", "TrackPoint", "TrackLike", "track_array"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class TrackPoint:
    """One GLOBAL_POSITION_INT: where the vehicle said it was, and when we heard it."""

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    t_s: float
    """Our receive time (``time.monotonic()``), seconds."""


@dataclass(frozen=True, slots=True)
class ItemReached:
    """One MISSION_ITEM_REACHED (wire ``seq``), and when we heard it."""

    seq: int
    t_s: float


TrackEvent = TrackPoint | ItemReached


@dataclass(frozen=True, slots=True)
class FlownTrack:
    """Everything recorded, in the order it was heard."""

    events: tuple[TrackEvent, ...] = ()

    @property
    def points(self) -> tuple[TrackPoint, ...]:
        return tuple(e for e in self.events if isinstance(e, TrackPoint))

    @property
    def reached(self) -> tuple[int, ...]:
        """Wire seqs reached, in order (repeats as the vehicle sent them)."""
        return tuple(e.seq for e in self.events if isinstance(e, ItemReached))

    def __len__(self) -> int:
        return len(self.points)

    def between(self, first_seq: int, last_seq: int) -> FlownTrack:
        """The positions after ``first_seq`` was reached and before ``last_seq`` was: the
        en-route part of a flight, without takeoff and landing."""
        kept: list[TrackEvent] = []
        flying = False
        for event in self.events:
            if isinstance(event, ItemReached):
                if event.seq == last_seq:
                    break
                flying = flying or event.seq == first_seq
            elif flying:
                kept.append(event)
        return FlownTrack(tuple(kept))

    def as_array(self) -> FloatArray:
        """``(N, 3)`` float64: lat (deg), lon (deg), altitude AMSL (m) per position."""
        rows = [(p.lat_deg, p.lon_deg, p.alt_amsl_m) for p in self.points]
        return np.array(rows, dtype=np.float64).reshape(-1, 3)


TrackLike = FlownTrack | Sequence[tuple[float, float, float]] | FloatArray
"""A ``FlownTrack``, or positions as (lat deg, lon deg, alt AMSL m) rows."""


def track_array(track: TrackLike) -> FloatArray:
    """``(N, 3)`` lat, lon, alt AMSL of any ``TrackLike``; ValueError for another shape."""
    if isinstance(track, FlownTrack):
        return track.as_array()
    points = np.asarray(track, dtype=np.float64)
    if points.size == 0:
        return points.reshape(0, 3)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"a track is (N, 3) lat, lon, alt AMSL rows, got shape {points.shape}")
    return points
