"""Optimization problems: the paper's plane-decomposed path (section 2.1) and plain boxes.

Every problem offers ``lower`` and ``upper`` bounds of shape ``(D,)`` and a vectorized
``cost(X)`` that maps ``(..., P, D)`` to ``(..., P)``: one call per population, or per batch
of populations.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gcs_planner.jit import compiled
from gcs_planner.planning.cost import (
    CostBreakdown,
    CostConfig,
    height_excess,
    sample_excess,
    segment_cost,
)
from gcs_planner.terrain.grid import HeightGrid

__all__ = ["Problem", "BoxProblem", "PathProblem", "ColumnProfiles"]

FloatArray = NDArray[np.float64]


class PointExcess(Protocol):
    """A term checked at fixed x columns like the ground (``planning.zones.ZoneTerm``)."""

    def select(self, index: NDArray[np.intp]) -> PointExcess: ...

    def excess(self, y: FloatArray, z: FloatArray | None = None,
               ground: FloatArray | None = None) -> FloatArray: ...


class Problem(Protocol):
    """What an optimizer needs: box bounds and a vectorized cost."""

    @property
    def lower(self) -> FloatArray: ...

    @property
    def upper(self) -> FloatArray: ...

    def cost(self, X: FloatArray) -> FloatArray: ...


@dataclass(frozen=True, slots=True)
class BoxProblem:
    """A vectorized function ``func((..., P, D)) -> (..., P)`` on a box (benchmarks, tests)."""

    func: Callable[[FloatArray], FloatArray]
    lower: FloatArray
    upper: FloatArray

    def __post_init__(self) -> None:
        lo, hi = _bounds(self.lower, self.upper)
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)

    def cost(self, X: FloatArray) -> FloatArray:
        return self.func(np.asarray(X, dtype=np.float64))


class ColumnProfiles:
    """Ground along y at a fixed set of x positions, for fast bilinear lookups.

    The planes (and the segment samples) of a path problem sit at fixed x, so bilinear
    interpolation in x is done once here; a query is then linear in y only. The result equals
    ``grid.ground(x[k], y)``, or, given ``columns`` (xs -> (k, rows) heights on the grid's
    rows), the linear interpolation of those (e.g. ``Corridor.upper_columns``).
    """

    def __init__(self, grid: HeightGrid, xs: FloatArray,
                 columns: Callable[[FloatArray], FloatArray] | None = None) -> None:
        xs = np.asarray(xs, dtype=np.float64)
        if columns is None:
            ys = grid.y0 + grid.dy * np.arange(grid.shape[0])
            heights = grid.ground(xs[:, None], ys[None, :])
        else:
            heights = columns(xs)
        self._columns = np.ascontiguousarray(heights, dtype=np.float64)
        self._y0, self._dy = float(grid.y0), float(grid.dy)

    @classmethod
    def of(cls, columns: FloatArray, y0: float, dy: float) -> ColumnProfiles:
        """Profiles from (k, rows) values on rows ``y0 + j dy`` (e.g. ``planning.zones``)."""
        out = object.__new__(cls)
        out._columns = np.ascontiguousarray(columns, dtype=np.float64)
        out._y0, out._dy = float(y0), float(dy)
        return out

    def select(self, index: ArrayLike) -> ColumnProfiles:
        """The profiles of columns ``index`` (in that order), without recomputing them."""
        out = object.__new__(ColumnProfiles)
        out._columns = np.ascontiguousarray(self._columns[np.asarray(index, dtype=np.intp)])
        out._y0, out._dy = self._y0, self._dy
        return out

    def ground(self, y: FloatArray) -> FloatArray:
        """Ground at ``(xs[k], y[k, ...])`` for ``y`` of shape ``(len(xs), ...)``."""
        y = np.asarray(y, dtype=np.float64)
        flat = y.reshape(self._columns.shape[0], -1)
        return _column_ground(self._columns, self._y0, self._dy, flat).reshape(y.shape)


@compiled
def _column_ground(columns: FloatArray, y0: float, dy: float,
                   y: FloatArray) -> FloatArray:  # pragma: no cover - compiled
    """(k, M) heights at ``y[k, m]`` on column k: linear between posts, clamped to the ends.

    Compiled: it runs on every cost evaluation, where numpy took nine calls.
    """
    count, rows = columns.shape
    out = np.empty(y.shape)
    for k in range(count):
        for m in range(y.shape[1]):
            f = (y[k, m] - y0) / dy
            if not f > 0.0:  # below the first post, or NaN
                f = 0.0
            elif f > rows - 1.0:
                f = rows - 1.0
            j = min(int(f), rows - 2)
            out[k, m] = columns[k, j] + (f - j) * (columns[k, j + 1] - columns[k, j])
    return out


@dataclass(frozen=True, slots=True, eq=False)
class PathProblem:
    """The path from ``start`` to ``goal`` through one waypoint on each of ``n`` planes.

    Plane i sits at ``x_i = x_1 + (i - 1)(x_n - x_1)/(n - 1)``. The decision vector is
    ``(y_2, z_2, ..., y_{n-1}, z_{n-1})`` (D = 2(n - 2)), bounded by ``y_bounds`` and
    ``z_bounds``; coordinates are metres in the terrain grid's frame, z AMSL.
    ``plane_z_bounds`` (None in the paper) narrows z per interior plane: two (n-2,) arrays,
    e.g. from the ground under each plane, so real-terrain searches skip hopeless heights.
    ``columns`` (None: the grid's own bilinear ground) gives the ground the cost checks at
    the planes and samples, as (k, rows) heights on the grid's rows for k fixed x positions.
    ``zones`` (None: none) gives, for the same x positions, a term whose excess at the nodes
    and samples is added to their height excess (``planning.zones``: airspace); ``guide_y``
    (n,) a track the seeds also follow (the shortest way round the zones).
    """

    terrain: HeightGrid
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    n_planes: int = 11
    y_bounds: tuple[float, float] = (0.0, 200.0)
    z_bounds: tuple[float, float] = (0.0, 200.0)
    config: CostConfig = field(default_factory=CostConfig)
    plane_z_bounds: tuple[FloatArray, FloatArray] | None = None
    columns: Callable[[FloatArray], FloatArray] | None = field(default=None, repr=False)
    zones: Callable[[FloatArray], PointExcess] | None = field(default=None, repr=False)
    guide_y: FloatArray | None = field(default=None, repr=False)
    _zone_inner: PointExcess | None = field(init=False, repr=False)
    _zone_samples: PointExcess | None = field(init=False, repr=False)
    _zone_edges: PointExcess | None = field(init=False, repr=False)
    _x: FloatArray = field(init=False, repr=False)
    _inner: ColumnProfiles = field(init=False, repr=False)
    _end_excess: float = field(init=False, repr=False)
    _dx: FloatArray = field(init=False, repr=False)
    _ends: FloatArray = field(init=False, repr=False)
    _samples: ColumnProfiles | None = field(init=False, repr=False)
    _edges: ColumnProfiles = field(init=False, repr=False)
    _fractions: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.n_planes < 3:
            raise ValueError(f"n_planes must be >= 3, got {self.n_planes}")
        if not self.goal[0] > self.start[0]:
            raise ValueError("goal x must be greater than start x (planes run along +x)")
        if self.plane_z_bounds is not None:
            zlo, zhi = (np.array(b, dtype=np.float64) for b in self.plane_z_bounds)
            if zlo.shape != (self.n_planes - 2,) or zhi.shape != zlo.shape:
                raise ValueError(f"plane_z_bounds must be two ({self.n_planes - 2},) arrays")
            zlo.setflags(write=False)
            zhi.setflags(write=False)
            object.__setattr__(self, "plane_z_bounds", (zlo, zhi))
        _bounds(self.lower, self.upper)
        x = np.linspace(self.start[0], self.goal[0], self.n_planes)
        count = self.config.segment_samples
        fractions = np.arange(1, count + 1) / (count + 1)
        # every plane and segment sample, in flight order: plane i is column i * (count + 1)
        along = np.arange(count + 2) / (count + 1)
        edge_x = x[:-1, None] + np.diff(x)[:, None] * along  # (n-1, count+2)
        all_x = np.append(edge_x[:, :-1].ravel(), x[-1])
        profiles = ColumnProfiles(self.terrain, all_x, self.columns)
        plane = np.arange(self.n_planes) * (count + 1)
        sample = (plane[:-1, None] + np.arange(1, count + 1)).ravel()
        segments = self.config.check == "segments"
        object.__setattr__(self, "_x", x)
        object.__setattr__(self, "_inner", profiles.select(plane[1:-1]))
        object.__setattr__(self, "_edges", profiles.select(
            (plane[:-1, None] + np.arange(count + 2)).ravel()))  # as edges below
        object.__setattr__(self, "_end_excess", self._endpoint_excess(x))
        object.__setattr__(self, "_dx", x[1:] - x[:-1])
        object.__setattr__(self, "_ends", np.array([self.start[1:], self.goal[1:]])[..., None])
        object.__setattr__(self, "_samples", profiles.select(sample) if segments else None)
        object.__setattr__(self, "_fractions", fractions)
        term = None if self.zones is None else self.zones(all_x)
        edges = (plane[:-1, None] + np.arange(count + 2)).ravel()
        for name, index in (("_zone_inner", plane[1:-1]), ("_zone_samples", sample),
                            ("_zone_edges", edges)):
            object.__setattr__(self, name, None if term is None else term.select(index))

    def _endpoint_excess(self, x: FloatArray) -> float:
        """Positive height excess of the fixed start and goal (eq. 22), summed."""
        z = np.array([self.start[2], self.goal[2]])
        ground = self.terrain.ground(x[[0, -1]], np.array([self.start[1], self.goal[1]]))
        return float(np.maximum(height_excess(z, ground, self.config), 0.0).sum())

    @property
    def dimension(self) -> int:
        return 2 * (self.n_planes - 2)

    @property
    def lower(self) -> FloatArray:
        out = np.tile([self.y_bounds[0], self.z_bounds[0]], self.n_planes - 2).astype(float)
        if self.plane_z_bounds is not None:
            out[1::2] = self.plane_z_bounds[0]
        return out

    @property
    def upper(self) -> FloatArray:
        out = np.tile([self.y_bounds[1], self.z_bounds[1]], self.n_planes - 2).astype(float)
        if self.plane_z_bounds is not None:
            out[1::2] = self.plane_z_bounds[1]
        return out

    @property
    def plane_x(self) -> FloatArray:
        """(n,) x of every plane, metres."""
        return self._x.copy()

    def node_yz(self, X: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(..., n) node y and z of decision vectors ``X`` (..., D), start and goal included."""
        X = np.asarray(X, dtype=np.float64)
        lead = X.shape[:-1]
        y = np.empty((*lead, self.n_planes))
        z = np.empty((*lead, self.n_planes))
        y[..., 0], z[..., 0] = self.start[1], self.start[2]
        y[..., -1], z[..., -1] = self.goal[1], self.goal[2]
        y[..., 1:-1] = X[..., 0::2]
        z[..., 1:-1] = X[..., 1::2]
        return y, z

    def waypoints(self, X: ArrayLike) -> FloatArray:
        """(..., n, 3) path nodes (x, y, z) for decision vectors ``X`` (..., D)."""
        y, z = self.node_yz(X)
        x = np.broadcast_to(self._x, y.shape)
        return np.stack([x, y, z], axis=-1)

    def evaluate(self, X: ArrayLike) -> CostBreakdown:
        """F and F1..F4 for decision vectors ``X`` (..., D); arrays of shape (...)."""
        X = np.asarray(X, dtype=np.float64)
        return self._evaluate_columns(X).reshaped(X.shape[:-1])

    def cost(self, X: ArrayLike) -> FloatArray:
        """F for decision vectors ``X`` (..., D) -> (...)."""
        X = np.asarray(X, dtype=np.float64)
        return self._evaluate_columns(X).total.reshape(X.shape[:-1])

    def _evaluate_columns(self, X: FloatArray) -> CostBreakdown:
        """F1..F4 of the M = X.size / D paths of ``X``, as (M,) arrays.

        Works on nodes laid out (2, n, M), one path per column: the numpy steps run on rows
        contiguous over the paths, and the compiled ones get C-contiguous arrays.
        """
        paths = X.size // self.dimension
        nodes = np.empty((2, self.n_planes, paths))
        nodes[:, 0] = self._ends[0]
        nodes[:, -1] = self._ends[1]
        # (M, D) interleaved (y2, z2, y3, ...) -> (2, n-2, M), a view; one strided copy
        nodes[:, 1:-1] = X.reshape(paths, self.n_planes - 2, 2).transpose(2, 1, 0)
        d = nodes[:, 1:] - nodes[:, :-1]
        y, z = nodes[0, 1:-1], nodes[1, 1:-1]
        ground = self._inner.ground(y)
        parts = [height_excess(z, ground, self.config)]
        if self._zone_inner is not None:
            parts.append(self._zone_inner.excess(y, z, ground))
        if self._samples is not None or self._zone_samples is not None:
            f = self._fractions[:, None]
            samples = nodes[:, :-1, None, :] + d[:, :, None, :] * f  # (2, n-1, S, M)
            shape = (-1, nodes.shape[2])
            sy, sz = samples[0].reshape(shape), samples[1].reshape(shape)
            sground = (self._samples or self._inner_samples()).ground(sy)
            if self._samples is not None:  # segments mode: h_min at the samples too
                parts.append(sample_excess(sz, sground, self.config))
            if self._zone_samples is not None:
                parts.append(self._zone_samples.excess(sy, sz, sground))
        excess = parts[0] if len(parts) == 1 else np.concatenate(parts)
        return segment_cost(self._dx, d[0], d[1], excess, self.config, self._end_excess)

    def _inner_samples(self) -> ColumnProfiles:
        """The ground at the segment samples when the cost does not check it there (zones
        with a band above ground still need it)."""
        count = self.config.segment_samples
        plane = np.arange(self.n_planes) * (count + 1)
        sample = (plane[:-1, None] + np.arange(1, count + 1)).ravel()
        edges = (plane[:-1, None] + np.arange(count + 2)).ravel()
        where = np.searchsorted(edges, sample)
        return self._edges.select(where)

    def edge_zone_excess(self, ya: ArrayLike, yb: ArrayLike) -> FloatArray:
        """Zone intrusion along straight edges plane i -> i+1 at the points of
        ``edge_ground`` (..., n-1, S+2), every zone taken as filling its column; zeros
        without zones."""
        ya, yb = np.broadcast_arrays(np.asarray(ya, dtype=np.float64),
                                     np.asarray(yb, dtype=np.float64))
        f = np.arange(self.config.segment_samples + 2) / (self.config.segment_samples + 1)
        y = ya[..., None] + (yb - ya)[..., None] * f  # (..., n-1, S+2)
        if self._zone_edges is None:
            return np.zeros(y.shape)
        lead = y.shape[:-2]
        flat = np.moveaxis(y.reshape(-1, *y.shape[-2:]), 0, -1)  # (n-1, S+2, M)
        value = self._zone_edges.excess(flat.reshape(-1, flat.shape[-1]))
        return np.moveaxis(value.reshape(flat.shape), -1, 0).reshape(*lead, *y.shape[-2:])

    def edge_ground(self, ya: ArrayLike, yb: ArrayLike) -> FloatArray:
        """Ground the cost checks along straight edges plane i -> i+1, (..., n-1, S+2).

        ``ya``, ``yb`` (..., n-1) are the edges' y at both ends; the S+2 points are the
        plane, the S segment samples and the next plane, as the cost sees them.
        """
        ya, yb = np.broadcast_arrays(np.asarray(ya, dtype=np.float64),
                                     np.asarray(yb, dtype=np.float64))
        f = np.arange(self.config.segment_samples + 2) / (self.config.segment_samples + 1)
        y = ya[..., None] + (yb - ya)[..., None] * f  # (..., n-1, S+2)
        lead = y.shape[:-2]
        flat = np.moveaxis(y.reshape(-1, *y.shape[-2:]), 0, -1)  # (n-1, S+2, M)
        ground = self._edges.ground(flat.reshape(-1, flat.shape[-1]))
        return np.moveaxis(ground.reshape(flat.shape), -1, 0).reshape(*lead, *y.shape[-2:])

    def plane_ground(self, y: ArrayLike) -> FloatArray:
        """Ground the cost checks at the interior planes, for y of shape (n-2, ...)."""
        return self._inner.ground(np.asarray(y, dtype=np.float64))

    def straight_line(self) -> FloatArray:
        """(D,) the decision vector of the straight segment from start to goal."""
        t = np.linspace(0.0, 1.0, self.n_planes)[1:-1]
        y = self.start[1] + t * (self.goal[1] - self.start[1])
        z = self.start[2] + t * (self.goal[2] - self.start[2])
        return np.column_stack([y, z]).ravel()


def _bounds(lower: ArrayLike, upper: ArrayLike) -> tuple[FloatArray, FloatArray]:
    lo = np.array(lower, dtype=np.float64)
    hi = np.array(upper, dtype=np.float64)
    if lo.shape != hi.shape or lo.ndim != 1 or not np.all(hi > lo):
        raise ValueError(f"bounds must be two (D,) arrays with upper > lower, got {lo}, {hi}")
    lo.setflags(write=False)
    hi.setflags(write=False)
    return lo, hi
