"""The one bilinear interpolator of a post grid, used by ``Dem``, ``HeightGrid`` and clearance.

Edge rule: fractional post indices are clamped onto the posts, ``[0, rows-1] x [0, cols-1]``;
a query on the last post row (column) is taken from the cell before it, and a post returns its
own height exactly. NaN in any of the cell's four posts, or a NaN index, gives NaN (so a post
beside a void is NaN, as an unknown height must be). What
lies beyond the posts is the caller's rule: ``Dem`` answers NaN past ``EDGE_TOLERANCE`` (an
unknown height never becomes a number), ``HeightGrid`` the clamped edge value (its planner
bounds keep queries inside; the clamp only absorbs round-off).
"""

from __future__ import annotations

from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["bilinear", "cell_bilinear"]

FloatArray = NDArray[np.float64]
H = TypeVar("H", float, FloatArray)


def cell_bilinear(h00: H, h01: H, h10: H, h11: H, fr: H, fc: H) -> H:
    """Height inside one cell at fractions ``fr`` (down the rows), ``fc`` (along the columns).

    Written as two weighted sums rather than ``a + t (b - a)`` so that ``fr, fc`` of 0 or 1
    return a post exactly. Plain arithmetic, so it takes numpy arrays as well as floats, and
    the compiled clearance walk uses the very same formula (``compiled(cell_bilinear)``).
    """
    top = (1.0 - fc) * h00 + fc * h01
    return (1.0 - fr) * top + fr * ((1.0 - fc) * h10 + fc * h11)


def bilinear(heights: FloatArray, r: ArrayLike, c: ArrayLike) -> FloatArray:
    """Bilinear value of ``heights`` (rows, cols) at fractional indices ``r``, ``c``.

    ``r``, ``c`` broadcast to the result's shape; the edge rule is the module's.
    """
    rows, cols = heights.shape
    r = np.clip(np.asarray(r, dtype=np.float64), 0.0, rows - 1.0)
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, cols - 1.0)
    # a NaN index must not index: any cell will do, its NaN fraction gives NaN
    r0 = np.minimum(np.nan_to_num(r).astype(np.intp), rows - 2)
    c0 = np.minimum(np.nan_to_num(c).astype(np.intp), cols - 2)
    return cell_bilinear(heights[r0, c0], heights[r0, c0 + 1], heights[r0 + 1, c0],
                         heights[r0 + 1, c0 + 1], r - r0, c - c0)
