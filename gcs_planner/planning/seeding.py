"""Feasible starting paths for real terrain: terrain-following heights and a lane graph search.

The paper's uniform initialisation stops reaching feasibility once n grows (ALGORITHMS.md
4.5): a random point on each of 20 planes is almost never a legal path. Here the initial
population is built around paths that are feasible by construction: a horizontal track
(the straight line, or the cheapest track through a few lateral lanes found by dynamic
programming over the planes) lifted so every segment clears the ground, within the climb
limit. Uniform mode stays available and is what the paper's experiment uses.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from gcs_planner.planning.engine import Draws, Sampler
from gcs_planner.planning.problem import PathProblem

__all__ = ["terrain_following_z", "lane_search_y", "seeded_sampler", "seed_paths"]

FloatArray = NDArray[np.float64]
_CLIMB_SAFETY = 0.98  # stay just inside the climb limit so round-off cannot trip it
_LANE_PENALTY = 1e6


def _edge_ground_max(problem: PathProblem, ya: FloatArray, yb: FloatArray) -> FloatArray:
    """Highest ground the cost checks along each edge, (..., n-1)."""
    return problem.edge_ground(ya, yb).max(axis=-1)


def _end_requirement(need: FloatArray, z_end: float) -> FloatArray:
    """Lowest height of a node joined to a fixed end at ``z_end`` so the leg clears ``need``.

    ``need`` (..., S+2) is ground + clearance from the fixed end (fraction 0) to the node
    (fraction 1); the leg ``z_end + f (z - z_end)`` must stay above it at every f > 0.
    """
    f = np.linspace(0.0, 1.0, need.shape[-1])[1:]
    return z_end + np.maximum(((need[..., 1:] - z_end) / f).max(axis=-1), 0.0)


def terrain_following_z(problem: PathProblem, y: FloatArray) -> FloatArray:
    """Node heights (..., n) that clear every segment of tracks ``y`` (..., n), metres AMSL.

    Each interior node sits at the higher of its two segments' requirement (highest ground
    along the segment plus ``config.clearance_m``), so both segments clear the ground; nodes
    are then raised (never lowered) until no climb between any two nodes exceeds the limit.
    Start and goal keep their heights; the result is clipped to the problem's z bounds.
    """
    y = np.asarray(y, dtype=np.float64)
    ground = problem.edge_ground(y[..., :-1], y[..., 1:]) + problem.config.clearance_m
    need = ground.max(axis=-1)
    z_s, z_t = problem.start[2], problem.goal[2]
    # The first and last legs hang from fixed ends, so their far node must lift the whole leg.
    need[..., 0] = np.maximum(need[..., 0], _end_requirement(ground[..., 0, :], z_s))
    need[..., -1] = np.maximum(need[..., -1],
                               _end_requirement(ground[..., -1, ::-1], z_t))
    z = np.empty(y.shape)
    z[..., 0], z[..., -1] = z_s, z_t
    z[..., 1:-1] = np.maximum(need[..., :-1], need[..., 1:])
    x = problem.plane_x
    slope = math.tan(math.radians(problem.config.max_climb_deg)) * _CLIMB_SAFETY
    reach = np.abs(x[:, None] - x[None, :]) * slope  # (n, n)
    lifted = (z[..., None, :] - reach).max(axis=-1)  # z_i >= z_j - |x_i - x_j| tan(theta)
    z[..., 1:-1] = np.maximum(z[..., 1:-1], lifted[..., 1:-1])
    lo, hi = problem.lower[1::2], problem.upper[1::2]
    z[..., 1:-1] = np.clip(z[..., 1:-1], lo, hi)
    return z


def _lane_costs(problem: PathProblem, lanes: FloatArray) -> FloatArray:
    """(n-1, K, K) proxy cost of flying from lane a on plane i to lane b on plane i+1."""
    c = problem.config
    n = problem.n_planes
    Y = np.broadcast_to(lanes, (n, lanes.size)).copy()
    Y[0], Y[-1] = problem.start[1], problem.goal[1]
    x = problem.plane_x
    node = np.empty(Y.shape)
    node[1:-1] = problem.plane_ground(Y[1:-1]) + c.clearance_m
    node[0], node[-1] = problem.start[2], problem.goal[2]
    ya, yb = Y[:-1, :, None], Y[1:, None, :]
    need = _edge_ground_max(problem, np.swapaxes(ya, 0, -1), np.swapaxes(yb, 0, -1))
    need = np.swapaxes(need, 0, -1)  # (n-1, K, K)
    horizontal = np.hypot(np.diff(x)[:, None, None], yb - ya)
    za, zb = node[:-1, :, None], node[1:, None, :]
    rise = np.abs(zb - za)
    cost = np.hypot(horizontal, rise) + 2.0 * np.maximum(need - np.maximum(za, zb), 0.0)
    too_steep = np.maximum(rise - horizontal * math.tan(c.max_climb_rad), 0.0)
    over = np.maximum(np.maximum(need, np.maximum(za, zb)) - c.ceiling_m, 0.0)
    zone = problem.edge_zone_excess(np.swapaxes(ya, 0, -1), np.swapaxes(yb, 0, -1))
    intrudes = np.maximum(np.swapaxes(zone.max(axis=-1), 0, -1), 0.0)  # (n-1, K, K)
    return cost + _LANE_PENALTY * (too_steep + over + intrudes)


def lane_search_y(problem: PathProblem, lanes: int = 31) -> FloatArray:
    """(n,) the cheapest track over ``lanes`` lateral positions per plane (dynamic programming).

    A cheap graph search on the corridor: one node per (plane, lane), edges between adjacent
    planes costed by 3-D length, the bump over the highest ground along the edge, and large
    penalties for climbs past the limit, heights over the ceiling or a zone's margin broken
    (every zone taken as filling its column).
    """
    ylo, yhi = problem.lower[0], problem.upper[0]
    grid = np.linspace(ylo, yhi, lanes)
    costs = _lane_costs(problem, grid)
    total = costs[0, 0].copy()  # from the start (all lanes of plane 0 are the start)
    back = np.zeros((problem.n_planes - 1, lanes), dtype=np.intp)
    for i in range(1, problem.n_planes - 1):  # a recursion over planes, not over agents
        step = total[:, None] + costs[i]
        back[i] = np.argmin(step, axis=0)
        total = step[back[i], np.arange(lanes)]
    track = np.zeros(problem.n_planes, dtype=np.intp)  # ends: lane 0 stands for S and T
    for i in range(problem.n_planes - 2, 0, -1):
        track[i] = back[i][track[i + 1]]
    y = grid[track]
    y[0], y[-1] = problem.start[1], problem.goal[1]
    return y


def seed_paths(problem: PathProblem, lanes: int = 31) -> FloatArray:
    """(m, D) decision vectors: the terrain-following straight line and lane-search track,
    and the problem's guide track when it has one (the shortest way round its zones)."""
    straight = problem.straight_line()
    y_line, _ = problem.node_yz(straight)
    found = [y_line, lane_search_y(problem, lanes)]
    if problem.guide_y is not None:
        found.append(np.clip(problem.guide_y, problem.lower[0], problem.upper[0]))
    tracks = np.stack(found)
    z = terrain_following_z(problem, tracks)
    X = np.empty((len(found), problem.dimension))
    X[:, 0::2], X[:, 1::2] = tracks[:, 1:-1], z[:, 1:-1]
    return X


def seeded_sampler(seeds: FloatArray, spread: FloatArray, *,
                   uniform_fraction: float = 0.2) -> Sampler:
    """An initial-population sampler around ``seeds`` (m, D).

    The first m agents are the seeds themselves, then ``1 - uniform_fraction`` of the
    population are seeds plus uniform noise of half-width ``spread`` (D,), clipped to the
    box; the rest are uniform in the box, for diversity.
    """
    seeds = np.array(seeds, dtype=np.float64)
    spread = np.asarray(spread, dtype=np.float64)
    if not 0.0 <= uniform_fraction < 1.0:
        raise ValueError(f"uniform_fraction must be in [0, 1), got {uniform_fraction}")

    def sample(draws: Draws, agents: int, lower: FloatArray, upper: FloatArray) -> FloatArray:
        X = lower + (upper - lower) * draws.random((agents, lower.size))
        near = max(seeds.shape[0], agents - int(round(agents * uniform_fraction)))
        near = min(near, agents)
        which = np.arange(near) % seeds.shape[0]
        noise = (2.0 * draws.random((near, lower.size)) - 1.0) * spread
        noise[:, : seeds.shape[0]] = 0.0  # the seeds themselves, unperturbed
        X[:, :near] = np.clip(seeds[which] + noise, lower, upper)
        return X

    return sample
