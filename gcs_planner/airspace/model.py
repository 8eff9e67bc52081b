"""A zone: a named circle or polygon on the ground, kept out of (or, one at most, kept
inside), between an optional floor and ceiling, plus the margin every leg keeps from it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

__all__ = ["Keep", "AltRef", "Circle", "Polygon", "Zone", "Airspace"]


class Keep(StrEnum):
    """Which side of a zone's edge a route must stay on."""

    OUT = "out"
    IN = "in"


class AltRef(StrEnum):
    """What a zone's floor and ceiling are measured from."""

    AMSL = "amsl"
    AGL = "agl"


@dataclass(frozen=True, slots=True)
class Circle:
    """A circle on the ground: centre degrees, radius metres (> 0)."""

    lat: float
    lon: float
    radius_m: float


@dataclass(frozen=True, slots=True)
class Polygon:
    """A simple polygon on the ground: (lat, lon) vertices in degrees, at least 3, not
    closed (the last vertex is not the first), not self-intersecting."""

    vertices: tuple[tuple[float, float], ...]


@dataclass(frozen=True, slots=True)
class Zone:
    """One zone. ``floor_m``/``ceiling_m`` None: from the ground / without top; a leg above
    the ceiling or below the floor of a keep-out zone passes over or under it."""

    name: str
    keep: Keep
    shape: Circle | Polygon
    floor_m: float | None = None
    ceiling_m: float | None = None
    alt_ref: AltRef = AltRef.AMSL

    @property
    def vertical(self) -> bool:
        """True if the zone has a floor or a ceiling (else it is the whole column)."""
        return self.floor_m is not None or self.ceiling_m is not None


@dataclass(frozen=True, slots=True)
class Airspace:
    """The zones a request keeps to, and ``margin_m``, the least horizontal distance from any
    leg to a zone's edge (metres, >= 0)."""

    zones: tuple[Zone, ...] = ()
    margin_m: float = 25.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.margin_m) and self.margin_m >= 0):
            raise ValueError(f"margin_m must be >= 0, got {self.margin_m}")

    @property
    def keep_in(self) -> Zone | None:
        return next((z for z in self.zones if z.keep is Keep.IN), None)
