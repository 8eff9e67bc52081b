"""The one registry of optimizers by name, for the planner and the Table 1 experiment."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType

from gcs_planner.planning.engine import Algorithm
from gcs_planner.planning.gsa import Gsa, GsaConfig
from gcs_planner.planning.mfo import Mfo, MfoConfig
from gcs_planner.planning.options import Optimizer

__all__ = ["ALGORITHMS"]

ALGORITHMS: Mapping[Optimizer, Callable[[], Algorithm]] = MappingProxyType({
    Optimizer.CGSA: lambda: Gsa(GsaConfig(chaos="sine")),
    Optimizer.GSA: lambda: Gsa(GsaConfig()),
    Optimizer.MFO: lambda: Mfo(MfoConfig()),
})
"""Each optimizer with the paper's settings (CGSA: GSA with the sine-map Kbest)."""
