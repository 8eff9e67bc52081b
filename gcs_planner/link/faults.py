"""A seeded, bounded lossy-link shim: drop, duplicate, reorder and delay whatever passes."""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np

__all__ = ["FaultConfig", "FaultShim"]

T = TypeVar("T")


@dataclass(frozen=True, slots=True)
class FaultConfig:
    """Fault probabilities per packet and the bounds that make every test end by itself.

    Attributes
    ----------
    loss, duplicate, reorder : probabilities in [0, 1).
    delay_s : every packet is held this long (seconds).
    reorder_hold_s : a reordered packet is held this much longer, so later ones overtake it.
    max_consecutive_losses : never drop more packets than this in a row (bounded loss).
    """

    loss: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    delay_s: float = 0.0
    reorder_hold_s: float = 0.01
    max_consecutive_losses: int = 4

    def __post_init__(self) -> None:
        for name in ("loss", "duplicate", "reorder"):
            value = getattr(self, name)
            if not 0.0 <= value < 1.0:
                raise ValueError(f"{name} must be a probability in [0, 1), got {value}")
        for name in ("delay_s", "reorder_hold_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be >= 0 seconds, got {value}")
        if self.max_consecutive_losses < 1:
            raise ValueError("max_consecutive_losses must be >= 1, got "
                             f"{self.max_consecutive_losses}")

    @property
    def clean(self) -> bool:
        """True when the shim passes everything straight through."""
        return not (self.loss or self.duplicate or self.reorder or self.delay_s)


class FaultShim(Generic[T]):
    """One direction of a link: ``push`` packets in, ``pop_due`` them out at their time.

    Deterministic for a given ``rng`` and push/pop sequence; time comes from the caller.
    """

    def __init__(self, config: FaultConfig, *, rng: np.random.Generator) -> None:
        self.config = config
        self._rng = rng
        self._queue: list[tuple[float, int, T]] = []
        self._order = itertools.count()
        self._lost_in_row = 0
        self.dropped = self.duplicated = self.reordered = 0

    def push(self, packet: T, now: float) -> None:
        """Offer ``packet`` to the link at time ``now`` (seconds)."""
        c = self.config
        if c.clean:
            heapq.heappush(self._queue, (now, next(self._order), packet))
            return
        loss, dup, reorder = self._rng.random(3)
        if loss < c.loss and self._lost_in_row < c.max_consecutive_losses:
            self._lost_in_row += 1
            self.dropped += 1
            return
        self._lost_in_row = 0
        due = now + c.delay_s
        if reorder < c.reorder:
            due += c.reorder_hold_s
            self.reordered += 1
        heapq.heappush(self._queue, (due, next(self._order), packet))
        if dup < c.duplicate:
            self.duplicated += 1
            heapq.heappush(self._queue, (due, next(self._order), packet))

    def pop_due(self, now: float) -> list[T]:
        """Packets whose time has come, in delivery order."""
        out: list[T] = []
        while self._queue and self._queue[0][0] <= now:
            out.append(heapq.heappop(self._queue)[2])
        return out
