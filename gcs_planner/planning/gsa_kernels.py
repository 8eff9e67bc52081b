"""GSA's compiled loops, and the SFC64 streams they draw their uniform numbers from.

Why compiled: numpy needs (B, P, K, D) temporaries and about twenty calls per iteration for
the GSA move, which were most of the optimizer's time at the paper's sizes. Why one module:
numba's on-disk cache only watches the file of the function it compiles, so a helper inlined
from another file could change without the kernels being recompiled.

GSA needs a fresh uniform number per (agent, Kbest member, dimension) every iteration, about
11,000 for CGSA at the paper's sizes. Drawn through numpy they cost more than the physics they
feed (numpy calls the bit generator through a function pointer per number, and the kernel
then reads them back from memory). ``_sfc64_next`` is the same SFC64 step numpy uses
(Doty-Humphrey's Small Fast Counting generator), written so a numba loop keeps its state in
registers. Each run's stream starts from an SFC64 state that numpy seeds from that run's
``Generator``, so runs stay reproducible and independent, and a batch equals a loop of runs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from gcs_planner.jit import compiled, inlined

__all__ = ["new_streams", "as_generator", "gsa_move", "redraw_outside"]

FloatArray = NDArray[np.float64]
StreamArray = NDArray[np.uint64]
EPS = float(np.finfo(float).eps)

_S11, _S3, _S24, _S40 = np.uint64(11), np.uint64(3), np.uint64(24), np.uint64(40)
_ONE = np.uint64(1)
_TO_UNIT = 1.0 / 9007199254740992.0  # 2**-53: numpy's next_double for 64-bit generators


def new_streams(rngs: Sequence[np.random.Generator]) -> StreamArray:
    """(B, 4) SFC64 states (a, b, c, counter), one per run, each seeded from its generator."""
    streams = np.empty((len(rngs), 4), dtype=np.uint64)
    for row, rng in zip(streams, rngs, strict=True):
        row[:] = np.random.SFC64(rng.integers(0, 2**63)).state["state"]["state"]
    return streams


def as_generator(stream: StreamArray) -> np.random.Generator:
    """A numpy ``Generator`` at the state of ``stream`` (4,): it draws what the kernels would."""
    bit_generator = np.random.SFC64()
    state = bit_generator.state
    state["state"]["state"] = np.array(stream, dtype=np.uint64)
    bit_generator.state = state
    return np.random.Generator(bit_generator)


@inlined
def _sfc64_next(a: np.uint64, b: np.uint64, c: np.uint64,
                w: np.uint64) -> tuple[float, np.uint64, np.uint64, np.uint64, np.uint64]:
    """One SFC64 step: a uniform number in [0, 1) and the next state (a, b, c, counter).

    Bit for bit numpy's ``Generator(SFC64).random()`` from the same state.
    """
    out = a + b + w
    return ((out >> _S11) * _TO_UNIT, b ^ (b >> _S11), c + (c << _S3),
            ((c << _S24) | (c >> _S40)) + out, w + _ONE)


@inlined
def _sfc64_fill(out: FloatArray, per_element: bool, a: np.uint64, b: np.uint64,
                c: np.uint64, w: np.uint64) -> tuple[np.uint64, np.uint64, np.uint64, np.uint64]:
    """Fill ``out`` with fresh uniforms (``per_element``) or with one; the next state."""
    for k in range(out.size if per_element else 1):
        out[k], a, b, c, w = _sfc64_next(a, b, c, w)
    if not per_element:
        out[:] = out[0]
    return a, b, c, w


@compiled
def gsa_move(X: FloatArray, V: FloatArray, M: FloatArray, heaviest: NDArray[np.intp],
             G: float, streams: StreamArray, force_per_dim: bool,
             velocity_per_dim: bool) -> tuple[FloatArray, FloatArray]:  # pragma: no cover
    """Next positions and velocities (eqs. 5, 7-10), in one compiled pass over the agents.

    Parameters
    ----------
    X, V : (B, P, D) positions and velocities.  M : (B, P) normalized masses.
    heaviest : (B, K) indices of the Kbest agents.  G : gravitational constant.
    streams : (B, 4) SFC64 states, advanced in place.
    force_per_dim, velocity_per_dim : a fresh uniform per dimension (the reference code) or
        one per pair (i, j) and per agent i (the paper's ``rand_j``, ``rand_i``).

    Returns
    -------
    ``X + v`` and ``v = rand * V + a`` with ``a_i = G sum_j rand M_j (x_j - x_i)/(R_ij + eps)``;
    an agent's pull on itself is zero because ``x_j - x_i`` is.
    """
    runs, agents, dim = X.shape
    X_next, V_next = np.empty_like(X), np.empty_like(V)
    a, u = np.empty(dim), np.empty(dim)
    for b in range(runs):
        s0, s1, s2, s3 = streams[b, 0], streams[b, 1], streams[b, 2], streams[b, 3]
        for i in range(agents):
            a[:] = 0.0
            for j in heaviest[b]:
                # the draws first, so that the arithmetic below runs as plain vector loops
                s0, s1, s2, s3 = _sfc64_fill(u, force_per_dim, s0, s1, s2, s3)
                squared = 0.0
                for d in range(dim):
                    diff = X[b, j, d] - X[b, i, d]
                    squared += diff * diff
                weight = G * M[b, j] / (math.sqrt(squared) + EPS)  # eqs. (5), (7)-(8)
                for d in range(dim):
                    a[d] += u[d] * (X[b, j, d] - X[b, i, d]) * weight
            s0, s1, s2, s3 = _sfc64_fill(u, velocity_per_dim, s0, s1, s2, s3)
            for d in range(dim):  # eqs. (9)-(10)
                v = u[d] * V[b, i, d] + a[d]
                V_next[b, i, d] = v
                X_next[b, i, d] = X[b, i, d] + v
        streams[b, 0], streams[b, 1], streams[b, 2], streams[b, 3] = s0, s1, s2, s3
    return X_next, V_next


@compiled
def redraw_outside(X: FloatArray, lower: FloatArray, upper: FloatArray,
                   streams: StreamArray) -> FloatArray:  # pragma: no cover - compiled
    """X (B, P, D) with every coordinate outside [lower, upper] re-drawn uniformly inside.

    The reference code's bound handling, with one uniform from the run's stream per
    coordinate re-drawn.
    """
    runs, agents, dim = X.shape
    out = X.copy()
    for b in range(runs):
        s0, s1, s2, s3 = streams[b, 0], streams[b, 1], streams[b, 2], streams[b, 3]
        for i in range(agents):
            for d in range(dim):
                if lower[d] <= X[b, i, d] <= upper[d]:
                    continue
                u, s0, s1, s2, s3 = _sfc64_next(s0, s1, s2, s3)
                out[b, i, d] = lower[d] + (upper[d] - lower[d]) * u
        streams[b, 0], streams[b, 1], streams[b, 2], streams[b, 3] = s0, s1, s2, s3
    return out
