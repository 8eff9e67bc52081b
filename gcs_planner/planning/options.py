"""The planner's options as enums.

Requests and the CLI parse their strings into these at the door (``request.py``), so nothing
below compares option strings. Each member's text is its lower-case name (``"cgsa"``).
"""

from __future__ import annotations

from enum import StrEnum

from gcs_planner.toml_keys import option_names, parse_option

__all__ = ["Optimizer", "PAPER_ORDER", "MfoVariant", "DEFAULT_MFO_VARIANT", "Seeding", "Check",
           "Units", "AltRef", "option_names", "parse_option"]


class Optimizer(StrEnum):
    """A request's ``planner.algorithm``; ``name`` is how the paper writes it (``CGSA``)."""

    CGSA = "cgsa"
    GSA = "gsa"
    MFO = "mfo"


PAPER_ORDER = (Optimizer.MFO, Optimizer.GSA, Optimizer.CGSA)
"""Table 1's columns; the experiment spawns its seeds in this order."""


class MfoVariant(StrEnum):
    """A request's ``planner.mfo_variant`` (``planning.mfo``): Mirjalili's reference MFO, or
    the variant (mealpy's ``OriginalMFO``) that reproduces the paper's Table 1."""

    PAPER = "paper"
    REFERENCE = "reference"


DEFAULT_MFO_VARIANT = MfoVariant.PAPER
"""The MFO that reproduces Table 1 (docs/benchmarks.md, "MFO variants")."""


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
