"""The optimizer interface's values: the budget going in, the immutable result coming out."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal

import numpy as np
from numpy.typing import NDArray

__all__ = ["Budget", "RunResult", "StopReason"]

StopReason = Literal["max_iter", "max_evals", "callback"]


@dataclass(frozen=True, slots=True)
class Budget:
    """Stop after ``iterations`` generations, or earlier at ``max_evals`` cost evaluations."""

    iterations: int = 3000
    agents: int = 50
    max_evals: int | None = None

    def __post_init__(self) -> None:
        if self.iterations < 1:
            raise ValueError(f"iterations must be >= 1, got {self.iterations}")
        if self.agents < 2:
            raise ValueError(f"agents must be >= 2, got {self.agents}")
        if self.max_evals is not None and self.max_evals < self.agents:
            raise ValueError(f"max_evals must be >= agents ({self.agents}), got {self.max_evals}")

    @property
    def planned_iterations(self) -> int:
        """Generations actually run: the evaluation cap may cut the iteration count."""
        if self.max_evals is None:
            return self.iterations
        return min(self.iterations, self.max_evals // self.agents)


@dataclass(frozen=True, slots=True)
class RunResult:
    """One optimizer run. Arrays are read-only copies.

    x : (D,) best decision vector found; cost : its cost; breakdown : F1..F4 and F for path
    problems (just F otherwise); history : (n_iter,) best-so-far cost after each iteration.
    """

    algorithm: str
    x: NDArray[np.float64]
    cost: float
    breakdown: Mapping[str, float]
    history: NDArray[np.float64]
    n_evals: int
    n_iter: int
    elapsed_s: float
    stop_reason: StopReason

    def __post_init__(self) -> None:
        for name in ("x", "history"):
            array = np.array(getattr(self, name), dtype=np.float64)
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        object.__setattr__(self, "breakdown", MappingProxyType(dict(self.breakdown)))

    @property
    def feasible(self) -> bool:
        """All penalties zero (path problems); plain problems are always feasible."""
        return all(self.breakdown.get(k, 0.0) == 0.0 for k in ("F2", "F3", "F4"))
