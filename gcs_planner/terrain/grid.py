"""A regular height grid in local metres with vectorized bilinear ``ground(x, y)``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gcs_planner.terrain.interp import bilinear

__all__ = ["HeightGrid"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class HeightGrid:
    """Heights ``z[j, i]`` (metres) at ``x = x0 + i*dx``, ``y = y0 + j*dy`` (grid posts).

    Rows run along +y, columns along +x. ``ground`` interpolates bilinearly between posts and
    clamps queries outside the grid to its edge (the planner's bounds keep queries inside; the
    clamp only guards round-off at the border). NaN posts (voids) propagate as NaN. The edge
    rule and formula are ``terrain.interp``'s, shared with ``Dem.height``.
    """

    z: FloatArray
    x0: float = 0.0
    y0: float = 0.0
    dx: float = 1.0
    dy: float = 1.0

    def __post_init__(self) -> None:
        z = np.array(self.z, dtype=np.float64)
        if z.ndim != 2 or min(z.shape) < 2:
            raise ValueError(f"height grid must be 2-D with at least 2x2 posts, got {z.shape}")
        if not (self.dx > 0 and self.dy > 0):
            raise ValueError(f"grid spacing must be > 0, got dx={self.dx}, dy={self.dy}")
        z.setflags(write=False)
        object.__setattr__(self, "z", z)

    @property
    def shape(self) -> tuple[int, int]:
        """(rows along y, columns along x)."""
        return self.z.shape

    @property
    def x1(self) -> float:
        return self.x0 + (self.z.shape[1] - 1) * self.dx

    @property
    def y1(self) -> float:
        return self.y0 + (self.z.shape[0] - 1) * self.dy

    def ground(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Bilinear height at (x, y) metres; any broadcastable shapes, result in metres."""
        fx = (np.asarray(x, dtype=np.float64) - self.x0) / self.dx
        fy = (np.asarray(y, dtype=np.float64) - self.y0) / self.dy
        return bilinear(self.z, fy, fx)

    @classmethod
    def from_function(cls, func, x0: float, x1: float, y0: float, y1: float,
                      spacing: float) -> HeightGrid:
        """Sample ``func(x, y)`` (vectorized) on posts ``spacing`` metres apart."""
        nx = int(round((x1 - x0) / spacing)) + 1
        ny = int(round((y1 - y0) / spacing)) + 1
        xs = x0 + spacing * np.arange(nx)
        ys = y0 + spacing * np.arange(ny)
        gx, gy = np.meshgrid(xs, ys)
        return cls(np.asarray(func(gx, gy), dtype=np.float64), x0, y0, spacing, spacing)
