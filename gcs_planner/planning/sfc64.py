"""Uniform draws inside compiled loops: numpy's SFC64 generator, stepped in registers.

GSA needs a fresh uniform number per (agent, Kbest member, dimension) every iteration, about
11,000 at the paper's sizes. Drawn through numpy they cost more than the physics they feed
(numpy calls the bit generator through a function pointer per number and the kernel then
reads them back from memory). ``sfc64_next`` is the same SFC64 step numpy uses
(Doty-Humphrey's Small Fast Counting generator), written so a numba loop keeps its state in
registers. Each run's stream starts from an SFC64 state that numpy seeds from that run's
``Generator``, so runs stay reproducible and independent, and a batch equals a loop of runs.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["new_streams", "as_generator", "sfc64_next", "sfc64_fill"]

StreamArray = NDArray[np.uint64]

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


@njit(inline="always")
def sfc64_next(a: np.uint64, b: np.uint64, c: np.uint64,
               w: np.uint64) -> tuple[float, np.uint64, np.uint64, np.uint64, np.uint64]:
    """One SFC64 step: a uniform number in [0, 1) and the next state (a, b, c, counter).

    Bit for bit numpy's ``Generator(SFC64).random()`` from the same state.
    """
    out = a + b + w
    return ((out >> _S11) * _TO_UNIT, b ^ (b >> _S11), c + (c << _S3),
            ((c << _S24) | (c >> _S40)) + out, w + _ONE)


@njit(inline="always")
def sfc64_fill(out: NDArray[np.float64], each: bool, a: np.uint64, b: np.uint64, c: np.uint64,
               w: np.uint64) -> tuple[np.uint64, np.uint64, np.uint64, np.uint64]:
    """Fill ``out`` with fresh uniforms (``each``) or with one uniform; the next state."""
    for k in range(out.size if each else 1):
        out[k], a, b, c, w = sfc64_next(a, b, c, w)
    if not each:
        out[:] = out[0]
    return a, b, c, w
