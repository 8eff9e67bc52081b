"""The planner's options as enums.

Requests and the CLI parse their strings into these at the door (``request.py``), so nothing
below compares option strings. Each member's text is its lower-case name (``"cgsa"``).
"""

from __future__ import annotations

from enum import Enum, StrEnum
from typing import TypeVar

__all__ = ["Optimizer", "PAPER_ORDER", "Seeding", "Check", "Units", "AltRef", "option_names",
           "parse_option"]

E = TypeVar("E", bound=Enum)


def option_names(kind: type[Enum]) -> tuple[str, ...]:
    """The texts of an option enum as requests and the CLI spell them: lower-case names
    (also for the mission's ``AltitudeFrame``, ``Finish`` and ``Firmware``)."""
    return tuple(member.name.lower() for member in kind)


def parse_option(kind: type[E], value: object, field: str | None = None) -> E:
    """The member of ``kind`` spelt ``value`` (or ``value`` if it is one).

    Raises ValueError listing the choices (after ``field``, if given) otherwise.
    """
    if isinstance(value, kind):
        return value
    if isinstance(value, str) and value in option_names(kind):
        return kind[value.upper()]
    name = f"{field} " if field else ""
    raise ValueError(f"{name}must be one of {', '.join(option_names(kind))}, got {value!r}")


class Optimizer(StrEnum):
    """A request's ``planner.algorithm``; ``name`` is how the paper writes it (``CGSA``)."""

    CGSA = "cgsa"
    GSA = "gsa"
    MFO = "mfo"


PAPER_ORDER = (Optimizer.MFO, Optimizer.GSA, Optimizer.CGSA)
"""Table 1's columns; the experiment spawns its seeds in this order."""


class Seeding(StrEnum):
    """The initial population: around terrain-following paths, or uniform (the paper)."""

    TERRAIN = "terrain"
    UNIFORM = "uniform"


class Check(StrEnum):
    """Where the cost tests h_min: along every segment, or at the waypoints (the paper)."""

    SEGMENTS = "segments"
    WAYPOINTS = "waypoints"


class Units(StrEnum):
    """The unit of the turn and climb penalties ``k * angle``."""

    DEG = "deg"
    RAD = "rad"


class AltRef(StrEnum):
    """What an endpoint's altitude is measured from: the ground or sea level."""

    AGL = "agl"
    AMSL = "amsl"
