"""Progress events: how long library operations report without printing."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["ProgressEvent", "ProgressFn", "report"]


@dataclass(frozen=True, slots=True)
class ProgressEvent:
    """One step of a long operation.

    ``stage`` names the operation ("optimize", "upload", ...); ``done`` of ``total`` steps are
    finished. ``best_cost`` (optimizers), ``seq`` (mission transfers) and ``info`` (a short
    note: what the vehicle says while it refuses to arm, the AGL in flight) are set where
    they apply.
    """

    stage: str
    done: int
    total: int
    best_cost: float | None = None
    seq: int | None = None
    info: str | None = None


ProgressFn = Callable[[ProgressEvent], "bool | None"]
"""A progress callback; returning True asks the operation to stop early."""


def report(progress: ProgressFn | None, event: ProgressEvent) -> bool:
    """Send ``event`` to ``progress`` if there is one; True means the callback asked to stop."""
    return bool(progress(event)) if progress is not None else False
