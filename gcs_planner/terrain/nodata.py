"""NODATA posts (unknown ground): filled from a second DEM, or by a stated rule, on request.

A NODATA post is unknown ground, so by default a leg over one is refused (the planner's
straight-line check and the exact clearance proof name where). ``[terrain] fallback`` takes
the heights of a second DEM at the first's posts; ``[terrain] nodata = "fill"`` fills each
remaining hole as a plateau at the height of the highest known post bordering it plus
``fill_margin_m``.

Why that rule is the safe one: every filled post is at least as high as every known post
around its hole, so the bilinear ground over and next to the hole is never lower than the
ground the DEM does show there; a route over a filled hole clears its highest rim by the
required clearance plus the margin. What the hole hides is still unknown (SRTM voids are
often steep peaks in radar shadow): the margin is the user's stated allowance for it, and
the plan's warnings say how many posts were filled, where and how high.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, replace
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from gcs_planner.terrain.dem import Dem, TileSet
from gcs_planner.terrain.projected import ProjectedDem

__all__ = ["Hole", "fill_holes", "fill_dem", "with_fallback", "terrain_notes",
           "DEFAULT_FILL_MARGIN_M"]

D = TypeVar("D", Dem, ProjectedDem)
FloatArray = NDArray[np.float64]
DEFAULT_FILL_MARGIN_M = 10.0
"""Metres a filled hole is put above its highest bordering post unless the request says."""
_EIGHT = np.ones((3, 3), dtype=bool)  # holes and their rims: posts touching at a corner too
_LISTED = 3  # holes named in a note (the largest)

# Notes on how a DEM's heights were made (fills, fallback), by id of its heights array: the
# frozen DEM classes carry no notes field, and the note lives exactly as long as the array.
_NOTES: dict[int, tuple[str, ...]] = {}


def _remember(dem: D, notes: list[str]) -> D:
    if notes:
        key = id(dem.heights)
        _NOTES[key] = tuple(notes)
        weakref.finalize(dem.heights, _NOTES.pop, key, None)
    return dem


def terrain_notes(terrain: object) -> tuple[str, ...]:
    """What was filled in the heights of ``terrain`` (a DEM or tile set), for the plan's
    warnings; () when nothing was."""
    tiles = terrain.tiles if isinstance(terrain, TileSet) else (terrain,)
    out: list[str] = []
    for tile in tiles:
        heights = getattr(tile, "heights", None)
        if heights is not None:
            out += _NOTES.get(id(heights), ())
    return tuple(out)


@dataclass(frozen=True, slots=True)
class Hole:
    """One connected hole of NODATA posts (8-neighbour), and the height it was given."""

    posts: int
    rows: tuple[int, int]  # first and last row, inclusive
    cols: tuple[int, int]
    centre: tuple[int, int]  # a post of the hole nearest its bounding box's centre
    rim_max_m: float  # highest known post bordering it (NaN: no known post borders it)
    filled_m: float


def fill_holes(heights: FloatArray, margin_m: float) -> tuple[FloatArray, list[Hole]]:
    """``heights`` with each hole (connected NaN posts) set to its rim's highest known post
    + ``margin_m``; a hole with no known post around it (the whole grid) stays NaN."""
    from scipy import ndimage  # here: it takes 0.25 s to import, and most DEMs have no holes

    out = np.array(heights, dtype=np.float64)
    void = np.isnan(out)
    labels, count = ndimage.label(void, structure=_EIGHT)
    holes: list[Hole] = []
    for i, box in enumerate(ndimage.find_objects(labels), start=1):
        if box is None:
            continue
        # the hole's bounding box grown by one post holds its whole rim
        grown = tuple(slice(max(s.start - 1, 0), s.stop + 1) for s in box)
        mine = labels[grown] == i
        rim = ndimage.binary_dilation(mine, structure=_EIGHT) & ~void[grown]
        rim_max = float(out[grown][rim].max()) if rim.any() else float("nan")
        filled = rim_max + margin_m
        out[grown][mine] = filled
        rr, cc = np.nonzero(mine)
        rr, cc = rr + grown[0].start, cc + grown[1].start
        mid_r, mid_c = 0.5 * (rr.min() + rr.max()), 0.5 * (cc.min() + cc.max())
        k = int(np.argmin((rr - mid_r) ** 2 + (cc - mid_c) ** 2))
        holes.append(Hole(int(rr.size), (int(rr.min()), int(rr.max())),
                          (int(cc.min()), int(cc.max())), (int(rr[k]), int(cc[k])),
                          rim_max, filled))
    assert len(holes) == count
    return out, holes


def _where(dem: Dem | ProjectedDem, row: int, col: int) -> str:
    lat, lon = dem.post_lat_lon(row, col)
    return f"({float(lat):.6f}, {float(lon):.6f})"


def fill_dem(dem: D, margin_m: float = DEFAULT_FILL_MARGIN_M) -> D:
    """``dem`` with its NODATA holes filled by :func:`fill_holes` (the rule above); a note
    for the plan's warnings (:func:`terrain_notes`) says how many posts, where and how high."""
    if not np.isnan(dem.heights).any():
        return dem
    heights, holes = fill_holes(dem.heights, margin_m)
    filled = [h for h in holes if not np.isnan(h.filled_m)]
    if not filled:
        return dem  # no known ground at all: nothing to fill from, the legs stay refused
    posts = sum(h.posts for h in filled)
    largest = sorted(filled, key=lambda h: -h.posts)[:_LISTED]
    named = "; ".join(f"{h.posts} at {_where(dem, *h.centre)} set to {h.filled_m:.1f} m "
                      f"(rim {h.rim_max_m:.1f} m + {margin_m:g} m)" for h in largest)
    more = f"; {len(filled) - len(largest)} more" if len(filled) > len(largest) else ""
    note = (f"{dem.source or 'DEM'}: {posts} NODATA post(s) in {len(filled)} hole(s) filled "
            f"([terrain] nodata = \"fill\": highest bordering post + {margin_m:g} m): "
            f"{named}{more}")
    return _remember(replace(dem, heights=heights), [*_notes_of(dem), note])


def _notes_of(dem: Dem | ProjectedDem) -> tuple[str, ...]:
    return _NOTES.get(id(dem.heights), ())


def with_fallback(dem: D, other: Dem | ProjectedDem | TileSet) -> D:
    """``dem`` with each NODATA post given ``other``'s bilinear height at that post's
    position (``other`` already in the same vertical datum); posts ``other`` has no height
    for stay NODATA. A note says how many posts came from ``other``."""
    void = np.isnan(dem.heights)
    if not void.any():
        return dem
    rows, cols = np.nonzero(void)
    lat, lon = dem.post_lat_lon(rows, cols)
    taken = np.asarray(other.height(lat, lon), dtype=np.float64)
    got = np.isfinite(taken)
    if not got.any():
        return dem
    heights = np.array(dem.heights, dtype=np.float64)
    heights[rows[got], cols[got]] = taken[got]
    left = int(void.sum() - got.sum())
    name = other.tiles[0].source if isinstance(other, TileSet) else other.source
    note = (f"{dem.source or 'DEM'}: {int(got.sum())} NODATA post(s) take the heights of "
            f"[terrain] fallback {name} (bilinear at each post)"
            + (f"; {left} it has no height for either" if left else ""))
    return _remember(replace(dem, heights=heights), [*_notes_of(dem), note])
