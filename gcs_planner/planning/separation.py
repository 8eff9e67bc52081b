"""Exact separation of two vehicles flying piecewise-linear trajectories, in closed form.

Both vehicles move linearly between their samples, so after merging the two time grids the
relative position is linear on each common interval and every distance question reduces to a
quadratic (horizontal, 3D) or a linear function (vertical) of time. Answering it in closed
form per interval, vectorized over intervals, is exact where sampling could step over a
conflict that lasts less than one sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Trajectory", "Encounter", "Approach", "Conflict",
    "trajectory_from_path", "closest_approach", "first_conflict", "separation_ok",
    "vertical_within",
]

FloatArray = NDArray[np.float64]


def _frozen(values: ArrayLike) -> FloatArray:
    out = np.array(values, dtype=np.float64)  # always a copy: never alias the caller's array
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True)
class Trajectory:
    """Positions over time, moving linearly between samples.

    Parameters
    ----------
    t : (n,) float64, seconds, strictly increasing, n >= 1
    positions : (n, 3) float64, metres in one local frame (east, north, up)

    Raises
    ------
    ValueError
        For a wrong shape, a non-finite value or times that do not strictly increase.
    """

    t: FloatArray
    positions: FloatArray

    def __post_init__(self) -> None:
        t, p = _frozen(self.t), _frozen(self.positions)
        if t.ndim != 1 or t.size < 1 or p.shape != (t.size, 3):
            raise ValueError(f"need t (n,) with n >= 1 and positions (n, 3), got t {t.shape} "
                             f"and positions {p.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(p))):
            raise ValueError("t and positions must be finite")
        if np.any(np.diff(t) <= 0):
            raise ValueError(f"t must strictly increase, first fails at index "
                             f"{int(np.argmax(np.diff(t) <= 0)) + 1}")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "positions", p)

    def at(self, times_s: ArrayLike) -> FloatArray:
        """Positions (m, 3) at times (m,) inside [t[0], t[-1]], interpolated linearly."""
        times = np.asarray(times_s, dtype=np.float64)
        if self.t.size == 1:
            return np.broadcast_to(self.positions[0], (*times.shape, 3)).copy()
        i = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, self.t.size - 2)
        u = (times - self.t[i]) / (self.t[i + 1] - self.t[i])
        p0, p1 = self.positions[i], self.positions[i + 1]
        return p0 + u[..., None] * (p1 - p0)


def trajectory_from_path(enu: ArrayLike, speeds_m_s: ArrayLike, start_s: float = 0.0,
                         max_climb_m_s: ArrayLike | None = None,
                         max_descent_m_s: ArrayLike | None = None) -> Trajectory:
    """Time a path so that every leg is flyable: horizontal speed, climb and descent limited.

    A leg takes its horizontal length over its speed, or longer when its height change at the
    allowed vertical rate needs longer; the vehicle then slows horizontally rather than
    climbing faster than it can, so the time stamps are ones it can actually keep.

    Parameters
    ----------
    enu : (n, 3) metres, east/north/up waypoints, n >= 1
    speeds_m_s : scalar or (n-1,), horizontal ground speed per leg, > 0
    start_s : time at the first waypoint, seconds
    max_climb_m_s, max_descent_m_s : vertical rate limits (> 0), scalar or (n-1,) per leg
        (a takeoff climbs and a landing descends at rates of their own); None for unlimited

    Returns
    -------
    Trajectory

    Raises
    ------
    ValueError
        For a non-positive speed or rate, or a leg of zero duration (a repeated waypoint, or
        a vertical leg with no vertical rate limit to time it).
    """
    p = np.array(enu, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 1:
        raise ValueError(f"enu must be (n, 3) with n >= 1, got {p.shape}")
    legs = np.diff(p, axis=0)
    speeds = np.broadcast_to(np.asarray(speeds_m_s, dtype=np.float64), (legs.shape[0],))
    if not np.all(np.isfinite(speeds) & (speeds > 0)):
        raise ValueError(f"speeds_m_s must be finite and > 0, got {speeds_m_s!r}")
    duration = np.hypot(legs[:, 0], legs[:, 1]) / speeds
    dz = legs[:, 2]
    for rate, sign, name in ((max_climb_m_s, 1.0, "max_climb_m_s"),
                             (max_descent_m_s, -1.0, "max_descent_m_s")):
        if rate is None:
            continue
        rates = np.broadcast_to(np.asarray(rate, dtype=np.float64), (legs.shape[0],))
        if not np.all(np.isfinite(rates) & (rates > 0)):
            raise ValueError(f"{name} must be finite and > 0 or None, got {rate!r}")
        duration = np.maximum(duration, np.maximum(sign * dz, 0.0) / rates)
    if np.any(duration <= 0):
        leg = int(np.argmax(duration <= 0))
        raise ValueError(f"leg {leg} (waypoint {leg} to {leg + 1}) has zero duration: a repeated "
                         f"waypoint, or a vertical leg without a rate limit to time it")
    t = start_s + np.concatenate(([0.0], np.cumsum(duration)))
    return Trajectory(t, p)


@dataclass(frozen=True, slots=True)
class Encounter:
    """One distance at one instant: ``distance_m`` at ``time_s`` with both (3,) positions."""

    distance_m: float
    time_s: float
    position_a: FloatArray
    position_b: FloatArray


@dataclass(frozen=True, slots=True)
class Approach:
    """Closest approach of a pair over their common time span ``start_s`` .. ``end_s``.

    ``horizontal`` is the minimum east/north distance and ``slant`` the minimum 3D distance;
    they are generally reached at different instants.
    """

    horizontal: Encounter
    slant: Encounter
    start_s: float
    end_s: float


@dataclass(frozen=True, slots=True)
class Conflict:
    """The first instant ``time_s`` where a pair is both horizontally and vertically too close.

    At ``time_s`` the pair is on the boundary of the conflict (or at the start of the common
    span); distances are those at that instant.
    """

    time_s: float
    position_a: FloatArray
    position_b: FloatArray
    horizontal_m: float
    vertical_m: float


@dataclass(frozen=True, slots=True)
class _Intervals:
    """Common intervals of a pair: relative position d(u) = d0 + u * delta for u in [0, 1]."""

    t0: FloatArray        # (k,) s, interval starts
    t1: FloatArray        # (k,) s, interval ends (t1 == t0 only for a single common instant)
    a0: FloatArray        # (k, 3) m, a at t0
    a1: FloatArray        # (k, 3) m, a at t1
    b0: FloatArray        # (k, 3) m, b at t0
    b1: FloatArray        # (k, 3) m, b at t1

    @property
    def d0(self) -> FloatArray:
        return self.b0 - self.a0

    @property
    def delta(self) -> FloatArray:
        return (self.b1 - self.a1) - (self.b0 - self.a0)


def _common_intervals(a: Trajectory, b: Trajectory) -> _Intervals | None:
    """Merge both time grids over the common span; None when the spans do not overlap."""
    lo, hi = max(a.t[0], b.t[0]), min(a.t[-1], b.t[-1])
    if lo > hi:
        return None
    inner = np.concatenate((a.t, b.t))
    grid = np.unique(np.concatenate(([lo, hi], inner[(inner > lo) & (inner < hi)])))
    t0, t1 = (grid, grid) if grid.size == 1 else (grid[:-1], grid[1:])
    return _Intervals(t0, t1, a.at(t0), a.at(t1), b.at(t0), b.at(t1))


def _minimum_on_unit(d0: FloatArray, delta: FloatArray) -> FloatArray:
    """(k,) parameter u in [0, 1] minimizing |d0 + u delta|^2 (a quadratic) on each interval."""
    dd = np.einsum("kj,kj->k", delta, delta)
    dot = np.einsum("kj,kj->k", d0, delta)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(dd > 0, -dot / dd, 0.0)
    return np.clip(u, 0.0, 1.0)


def _encounter(iv: _Intervals, axes: slice) -> Encounter:
    u = _minimum_on_unit(iv.d0[:, axes], iv.delta[:, axes])
    dist = np.linalg.norm(iv.d0[:, axes] + u[:, None] * iv.delta[:, axes], axis=1)
    k = int(np.argmin(dist))
    pa = iv.a0[k] + u[k] * (iv.a1[k] - iv.a0[k])
    pb = iv.b0[k] + u[k] * (iv.b1[k] - iv.b0[k])
    time_s = float(iv.t0[k] + u[k] * (iv.t1[k] - iv.t0[k]))
    return Encounter(float(dist[k]), time_s, _frozen(pa), _frozen(pb))


def closest_approach(a: Trajectory, b: Trajectory) -> Approach | None:
    """Exact minimum horizontal and 3D distance of a pair over their common time span.

    Parameters
    ----------
    a, b : Trajectory, in the same local frame

    Returns
    -------
    Approach, or None when the time spans do not overlap (the two are never airborne at the
    same time, so no distance between them is defined).
    """
    iv = _common_intervals(a, b)
    if iv is None:
        return None
    return Approach(_encounter(iv, slice(0, 2)), _encounter(iv, slice(0, 3)),
                    float(iv.t0[0]), float(iv.t1[-1]))


def _horizontal_window(d0: FloatArray, delta: FloatArray,
                       separation_m: float) -> tuple[FloatArray, FloatArray]:
    """Open (lo, hi) in u where |d0 + u delta| < separation_m; empty as lo >= hi."""
    u_min = -np.einsum("kj,kj->k", d0, delta)
    dd = np.einsum("kj,kj->k", delta, delta)
    moving = dd > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        u_min = np.where(moving, u_min / dd, 0.0)
        # centre and half-width rather than the root formula: no cancellation near tangency
        h2_min = np.sum((d0 + u_min[:, None] * delta) ** 2, axis=1)
        inside = h2_min < separation_m**2
        half = np.where(moving, np.sqrt(np.maximum(separation_m**2 - h2_min, 0.0) / dd), np.inf)
    lo = np.where(inside, u_min - half, np.inf)
    hi = np.where(inside, u_min + half, -np.inf)
    return lo, hi


def _vertical_window(dz0: FloatArray, dz_delta: FloatArray,
                     vertical_m: float) -> tuple[FloatArray, FloatArray]:
    """Open (lo, hi) in u where |dz0 + u dz_delta| < vertical_m; empty as lo >= hi."""
    moving = dz_delta != 0
    with np.errstate(divide="ignore", invalid="ignore"):
        r1 = (-vertical_m - dz0) / dz_delta
        r2 = (vertical_m - dz0) / dz_delta
    level_inside = np.abs(dz0) < vertical_m
    lo = np.where(moving, np.minimum(r1, r2), np.where(level_inside, -np.inf, np.inf))
    hi = np.where(moving, np.maximum(r1, r2), np.where(level_inside, np.inf, -np.inf))
    return lo, hi


def first_conflict(a: Trajectory, b: Trajectory, separation_m: float,
                   vertical_separation_m: float) -> Conflict | None:
    """Earliest instant where the pair is closer than both minima at once, exactly.

    The pair is separated when at every instant it is horizontally at least ``separation_m``
    apart or vertically at least ``vertical_separation_m`` apart. The two minima of an
    ``Approach`` cannot decide this (the closest horizontal instant may be vertically clear
    while a later one is not), so per interval the set where the horizontal distance is too
    small (a quadratic: one open interval) is intersected with the set where the height
    difference is too small (linear: one open interval) and with the interval itself.

    Parameters
    ----------
    a, b : Trajectory, in the same local frame
    separation_m, vertical_separation_m : minima, metres, >= 0

    Returns
    -------
    Conflict, or None when separated throughout the common span (or it is empty).

    Raises
    ------
    ValueError
        For a negative or non-finite minimum.
    """
    for name, value in (("separation_m", separation_m),
                        ("vertical_separation_m", vertical_separation_m)):
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be finite and >= 0, got {value}")
    iv = _common_intervals(a, b)
    if iv is None:
        return None
    d0, delta = iv.d0, iv.delta
    h_lo, h_hi = _horizontal_window(d0[:, :2], delta[:, :2], separation_m)
    v_lo, v_hi = _vertical_window(d0[:, 2], delta[:, 2], vertical_separation_m)
    lo = np.maximum(np.maximum(h_lo, v_lo), 0.0)
    hi = np.minimum(np.minimum(h_hi, v_hi), 1.0)
    # a single common instant (t1 == t0) has u-range [0, 1] too, so lo < hi still decides it
    hits = np.flatnonzero(lo < hi)
    if hits.size == 0:
        return None
    k, u = int(hits[0]), float(lo[hits[0]])
    pa = iv.a0[k] + u * (iv.a1[k] - iv.a0[k])
    pb = iv.b0[k] + u * (iv.b1[k] - iv.b0[k])
    rel = pb - pa
    return Conflict(float(iv.t0[k] + u * (iv.t1[k] - iv.t0[k])), _frozen(pa), _frozen(pb),
                    float(np.hypot(rel[0], rel[1])), float(abs(rel[2])))


def separation_ok(a: Trajectory, b: Trajectory, separation_m: float,
                  vertical_separation_m: float) -> bool:
    """True when the pair is never both horizontally and vertically too close (exact).

    Takes the trajectories, not an ``Approach``: the two minima alone cannot decide it.
    """
    return first_conflict(a, b, separation_m, vertical_separation_m) is None


def vertical_within(a: Trajectory, b: Trajectory, separation_m: float) -> Encounter | None:
    """Exact least height difference of a pair while horizontally closer than
    ``separation_m``: how the pair is kept apart where the horizontal minimum is not met.

    Returns None when the pair is never horizontally that close over the common span.
    Inside each interval's horizontal window the height difference is linear, so its least
    absolute value lies at a window end or where it crosses zero. The window is open, so the
    value is an infimum: at a window end the pair is exactly ``separation_m`` apart.
    """
    iv = _common_intervals(a, b)
    if iv is None:
        return None
    d0, delta = iv.d0, iv.delta
    lo, hi = _horizontal_window(d0[:, :2], delta[:, :2], separation_m)
    lo, hi = np.maximum(lo, 0.0), np.minimum(hi, 1.0)
    inside = np.flatnonzero(lo < hi)
    if inside.size == 0:
        return None
    dz0, dzd = d0[inside, 2], delta[inside, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = np.where(dzd != 0, -dz0 / dzd, lo[inside])
    candidates = np.stack((lo[inside], hi[inside],
                           np.clip(cross, lo[inside], hi[inside])), axis=1)
    heights = np.abs(dz0[:, None] + candidates * dzd[:, None])
    flat = int(np.argmin(heights))
    row, k = divmod(flat, 3)
    i, u = int(inside[row]), float(candidates[row, k])
    pa = iv.a0[i] + u * (iv.a1[i] - iv.a0[i])
    pb = iv.b0[i] + u * (iv.b1[i] - iv.b0[i])
    return Encounter(float(heights[row, k]), float(iv.t0[i] + u * (iv.t1[i] - iv.t0[i])),
                     _frozen(pa), _frozen(pb))
