"""The one registry of optimizers by name, for the planner and the Table 1 experiment."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType

from gcs_planner.planning.engine import Algorithm
from gcs_planner.planning.gsa import Gsa, GsaConfig
from gcs_planner.planning.mfo import MFO_VARIANTS, Mfo
from gcs_planner.planning.options import DEFAULT_MFO_VARIANT, MfoVariant, Optimizer

__all__ = ["ALGORITHMS", "DEFAULT_MFO_VARIANT", "algorithm"]

ALGORITHMS: Mapping[Optimizer, Callable[[], Algorithm]] = MappingProxyType({
    Optimizer.CGSA: lambda: Gsa(GsaConfig(chaos="sine")),
    Optimizer.GSA: lambda: Gsa(GsaConfig()),
    Optimizer.MFO: lambda: Mfo(MFO_VARIANTS[DEFAULT_MFO_VARIANT]),
})
"""Each optimizer with the paper's settings (CGSA: GSA with the sine-map Kbest)."""


def algorithm(optimizer: Optimizer, mfo_variant: MfoVariant = DEFAULT_MFO_VARIANT) -> Algorithm:
    """A fresh ``optimizer``; MFO in its named variant (the others have one)."""
    if optimizer is Optimizer.MFO:
        return Mfo(MFO_VARIANTS[mfo_variant])
    return ALGORITHMS[optimizer]()
