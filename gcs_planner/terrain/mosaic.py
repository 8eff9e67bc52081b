"""Several DEM tiles on one lattice of posts as one DEM, with exact seams.

Projected survey tiles (a folder or a list of GeoTIFFs) and GDAL VRT mosaics (``vrt``) are
assembled into one array on their common lattice, so the exact clearance proof walks one
grid and a leg across a seam is proven on the very posts of both tiles: no resampling, no
hand-over between grids. Tiles must share the CRS and the post spacing, and their origins
must differ by whole posts; anything else is refused naming both files and what differs.

Seam rule (a post two tiles both give, e.g. a shared edge row, or any overlap): the higher
known height is taken (NODATA in one tile takes the other's height). The mosaic's bilinear
ground is then, everywhere, at least the ground of every tile that reaches there (bilinear
weights are non-negative), so a clearance proven over the mosaic holds over each tile: a
safety proof needs no claim about which tile is right. GDAL's own rule (the last source
wins) is not used for that reason.

Posts no tile gives are NaN and *outside* the mosaic (``contains`` is False there), so a
route through a hole between tiles is refused as leaving the DEM, named by place, not
called a NODATA void.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gcs_planner.errors import InputError
from gcs_planner.terrain.dem import Bounds, Dem, on_lattice
from gcs_planner.terrain.projected import ProjectedDem

__all__ = ["LatLonMosaic", "ProjectedMosaic", "Lattice", "Piece", "Extent", "lattice_of",
           "mosaic", "assemble", "build", "check_on_lattice", "covered_at", "union_of",
           "window_of", "LATTICE_TOLERANCE"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

LATTICE_TOLERANCE = 1e-4
"""Posts of two tiles this close (in posts; 0.1 mm at 1 m) count as the same post, as
``dem.EDGE_TOLERANCE``: writers round georeferences to 9 decimals."""


def covered_at(covered: BoolArray, r: FloatArray, c: FloatArray) -> BoolArray:
    """True where the cell ``bilinear`` reads at fractional posts (r, c) has all four posts
    given by some tile (the same cell choice as ``terrain.interp.bilinear``)."""
    rows, cols = covered.shape
    rc = np.clip(np.nan_to_num(r), 0.0, rows - 1.0)
    cc = np.clip(np.nan_to_num(c), 0.0, cols - 1.0)
    r0 = np.minimum(rc.astype(np.intp), rows - 2)
    c0 = np.minimum(cc.astype(np.intp), cols - 2)
    return (covered[r0, c0] & covered[r0, c0 + 1] & covered[r0 + 1, c0]
            & covered[r0 + 1, c0 + 1])


def _frozen_mask(covered: Any, shape: tuple[int, int]) -> BoolArray:
    mask = np.array(covered, dtype=bool)
    if mask.shape != shape:
        raise ValueError(f"covered mask {mask.shape} does not match the heights {shape}")
    mask.setflags(write=False)
    return mask


@dataclass(frozen=True, slots=True, eq=False)
class ProjectedMosaic(ProjectedDem):
    """A ``ProjectedDem`` assembled from tiles; ``covered`` (rows, cols) marks the posts some
    tile gives. Outside them the ground is unknown and not on the DEM (``contains``)."""

    covered: BoolArray = field(default_factory=lambda: np.ones((2, 2), bool))
    tiles: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        ProjectedDem.__post_init__(self)
        object.__setattr__(self, "covered", _frozen_mask(self.covered, self.shape))

    def contains(self, lat: ArrayLike, lon: ArrayLike) -> BoolArray:
        """True where (lat, lon) lies on the lattice in a cell some tile gives."""
        r, c = self.grid_index(lat, lon)
        return on_lattice(self.shape, r, c) & covered_at(self.covered, r, c)


@dataclass(frozen=True, slots=True, eq=False)
class LatLonMosaic(Dem):
    """A lat/lon ``Dem`` assembled from tiles (a VRT in EPSG:4326); ``covered`` as
    ``ProjectedMosaic``'s."""

    covered: BoolArray = field(default_factory=lambda: np.ones((2, 2), bool))
    tiles: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        Dem.__post_init__(self)
        object.__setattr__(self, "covered", _frozen_mask(self.covered, self.shape))

    def contains(self, lat: ArrayLike, lon: ArrayLike) -> BoolArray:
        """True where (lat, lon) lies on the lattice in a cell some tile gives."""
        lat_a, lon_a = np.broadcast_arrays(np.asarray(lat, dtype=np.float64),
                                           np.asarray(lon, dtype=np.float64))
        r, c = (self.lat0 - lat_a) / self.dlat, (lon_a - self.lon0) / self.dlon
        return on_lattice(self.shape, r, c) & covered_at(self.covered, r, c)


@dataclass(frozen=True, slots=True)
class Lattice:
    """Posts ``x0 + c dx`` east, ``y0 - r dy`` north (rows north to south) in ``crs`` (a
    projected ``pyproj.CRS``; None: EPSG:4326, x longitude, y latitude)."""

    x0: float
    y0: float
    dx: float
    dy: float
    crs: Any = None

    def describe(self) -> str:
        if self.crs is None:
            return "EPSG:4326"
        code = self.crs.to_epsg(min_confidence=90)
        return f"EPSG:{code} {self.crs.name}" if code else self.crs.name

    def same_crs(self, other: Lattice) -> bool:
        if (self.crs is None) != (other.crs is None):
            return False
        return self.crs is None or bool(self.crs.equals(other.crs, ignore_axis_order=True))

    def offset(self, other: Lattice) -> tuple[float, float]:
        """(rows, cols) of ``other``'s post (0, 0) on this lattice (fractional)."""
        return (self.y0 - other.y0) / self.dy, (other.x0 - self.x0) / self.dx


def lattice_of(dem: Dem | ProjectedDem) -> Lattice:
    """The lattice of one tile's posts."""
    if isinstance(dem, ProjectedDem):
        return Lattice(dem.x0, dem.y0, dem.dx, dem.dy, dem.crs)
    return Lattice(dem.lon0, dem.lat0, dem.dlon, dem.dlat, None)


def _spacing(lat: Lattice) -> str:
    return f"{lat.dx:.10g} x {lat.dy:.10g}"


def check_on_lattice(ref: Lattice, ref_name: str, other: Lattice, name: str) -> tuple[int, int]:
    """Whole-post (row, col) offset of ``other`` on ``ref``.

    Raises
    ------
    InputError
        Naming both files, if the CRSs, the post spacings or the post positions differ.
    """
    if not ref.same_crs(other):
        raise InputError(f"tile is in {other.describe()}, {ref_name} in {ref.describe()}: "
                         "tiles of one mosaic must share one CRS (reproject one of them)",
                         path=name)
    if (abs(other.dx - ref.dx) > LATTICE_TOLERANCE * 1e-2 * ref.dx
            or abs(other.dy - ref.dy) > LATTICE_TOLERANCE * 1e-2 * ref.dy):
        raise InputError(f"post spacing {_spacing(other)} differs from {ref_name}'s "
                         f"{_spacing(ref)}: tiles of one mosaic must share one resolution",
                         path=name)
    rows, cols = ref.offset(other)
    if (abs(rows - round(rows)) > LATTICE_TOLERANCE
            or abs(cols - round(cols)) > LATTICE_TOLERANCE):
        raise InputError(f"posts are off the lattice of {ref_name} by {rows - round(rows):+.4f}"
                         f" rows, {cols - round(cols):+.4f} columns: tiles of one mosaic must "
                         "lie on one grid (origins differing by whole posts)", path=name)
    return round(rows), round(cols)


@dataclass(frozen=True, slots=True)
class Piece:
    """Posts a tile gives the mosaic: ``heights`` (north-up, NaN for NODATA) whose post
    (0, 0) is the mosaic's post (``row``, ``col``) on the lattice of the first piece."""

    heights: FloatArray
    row: int
    col: int
    name: str


def _max_posts() -> int:
    from gcs_planner.terrain.geotiff import MAX_POSTS

    return MAX_POSTS


Extent = tuple[int, int, int, int]
"""(row0, col0, rows, cols): posts of a lattice, from its post (row0, col0)."""


def window_of(extent: Extent, lattice: Lattice, box: Bounds | None) -> Extent:
    """The posts of ``extent`` covering the lat/lon ``box`` (and two around it, as
    ``window.raster_window``); all of ``extent`` for no box."""
    if box is None:
        return extent
    from gcs_planner.terrain.window import raster_window

    top, left, rows, cols = extent
    win = raster_window(box, (rows, cols), x0=lattice.x0 + left * lattice.dx,
                        y0=lattice.y0 - top * lattice.dy, dx=lattice.dx, dy=lattice.dy,
                        flip_rows=False, crs=lattice.crs)
    return top + win.row0, left + win.col0, win.shape[0], win.shape[1]


def union_of(pieces: Sequence[Piece]) -> Extent:
    """The smallest extent holding every piece."""
    top = min(p.row for p in pieces)
    left = min(p.col for p in pieces)
    bottom = max(p.row + p.heights.shape[0] for p in pieces)
    right = max(p.col + p.heights.shape[1] for p in pieces)
    return top, left, bottom - top, right - left


def assemble(pieces: Sequence[Piece], extent: Extent, *, where: str = "mosaic"
             ) -> tuple[FloatArray, BoolArray]:
    """(heights, covered) of the posts of ``extent``: the pieces on one array (the seam rule
    of the module docstring), NaN and not covered where no piece reaches.

    Raises
    ------
    InputError
        Naming ``where``, if the assembled array would exceed ``geotiff.MAX_POSTS``.
    """
    row0, col0, rows, cols = extent
    limit = _max_posts()
    if rows * cols > limit:
        raise InputError(f"the mosaic is {rows} x {cols} posts, more than the {limit:,} this "
                         "reader loads; give only the tiles under the route", path=where)
    heights = np.full((rows, cols), np.nan)
    covered = np.zeros((rows, cols), dtype=bool)
    for p in pieces:
        r0, c0 = max(p.row, row0), max(p.col, col0)
        r1 = min(p.row + p.heights.shape[0], row0 + rows)
        c1 = min(p.col + p.heights.shape[1], col0 + cols)
        if r1 <= r0 or c1 <= c0:
            continue
        dst = (slice(r0 - row0, r1 - row0), slice(c0 - col0, c1 - col0))
        src = (slice(r0 - p.row, r1 - p.row), slice(c0 - p.col, c1 - p.col))
        heights[dst] = np.fmax(heights[dst], p.heights[src])  # NaN only where both are
        covered[dst] = True
    return heights, covered


def build(heights: FloatArray, covered: BoolArray, lattice: Lattice, row0: int, col0: int, *,
          template: Dem | ProjectedDem, source: str, names: Sequence[str], note: str = ""
          ) -> LatLonMosaic | ProjectedMosaic:
    """The mosaic DEM of assembled posts (labels from ``template``, one of its tiles)."""
    x0, y0 = lattice.x0 + col0 * lattice.dx, lattice.y0 - row0 * lattice.dy
    rows, cols = heights.shape
    label = f"mosaic of {len(names)} tile{'s' if len(names) != 1 else ''}{note}"
    heights.setflags(write=False)
    if isinstance(template, ProjectedDem):
        size = template.resolution.split(" GeoTIFF")[0]
        return ProjectedMosaic(heights, x0=x0, y0=y0, dx=lattice.dx, dy=lattice.dy,
                               crs=lattice.crs, source=source,
                               resolution=f"{size} {label}, {rows} x {cols} posts",
                               vertical_datum=template.vertical_datum, covered=covered,
                               tiles=tuple(names))
    arcsec = f'{lattice.dy * 3600:.4g}" x {lattice.dx * 3600:.4g}"'
    return LatLonMosaic(heights, lat0=y0, lon0=x0, dlat=lattice.dy, dlon=lattice.dx,
                        source=source, resolution=f"{arcsec} {label}, {rows} x {cols} posts",
                        vertical_datum=template.vertical_datum, covered=covered,
                        tiles=tuple(names))


def mosaic(dems: Sequence[Dem | ProjectedDem], names: Sequence[str], *,
           box: Bounds | None = None, source: str | None = None
           ) -> LatLonMosaic | ProjectedMosaic:
    """Tiles on one lattice (same CRS, same spacing, whole-post offsets) as one DEM; only
    the posts covering ``box`` (each tile read in that window already) when given.

    Raises
    ------
    InputError
        Naming both files: tiles in different CRSs, of different spacing, off one lattice,
        or of different vertical datums; or the mosaic is too big to load.
    """
    if not dems:
        raise InputError("no DEM tiles given")
    ref, ref_name = lattice_of(dems[0]), names[0]
    pieces = []
    for dem, name in zip(dems, names, strict=True):
        if dem.vertical_datum != dems[0].vertical_datum:
            raise InputError(f"vertical datum {dem.vertical_datum!r} differs from {ref_name}'s "
                             f"{dems[0].vertical_datum!r}: tiles of one mosaic must share "
                             "one datum", path=name)
        row, col = check_on_lattice(ref, ref_name, lattice_of(dem), name)
        pieces.append(Piece(np.asarray(dem.heights, dtype=np.float64), row, col, name))
    where = source or ref_name
    extent = window_of(union_of(pieces), ref, box)
    heights, covered = assemble(pieces, extent, where=where)
    row0, col0 = extent[0], extent[1]
    return build(heights, covered, ref, row0, col0, template=dems[0],
                 source=source or ", ".join(names), names=names)
