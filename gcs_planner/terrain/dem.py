"""Georeferenced DEM tiles: a height grid on a lat/lon lattice and a set of tiles over a route."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gcs_planner.terrain.interp import bilinear

__all__ = ["Bounds", "Dem", "HeightSource", "Terrain", "TileSet", "datum_is_amsl", "datum_warning",
           "local_radii_m", "flat_distance_m", "tile_key", "tile_name", "on_lattice",
           "lattice_height"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

# Queries this close to the outermost posts (in post units, ~1 cm at 3") count as inside, so
# georeferences rounded to 9 decimals (as GeoTIFF writers do) still reach their own edges.
EDGE_TOLERANCE = 1e-4

_SNAP = 1e-9  # post units

# WGS84, for the local radii that turn degrees of post spacing into metres.
_WGS84_A = 6378137.0
_WGS84_E2 = 6.69437999014e-3

# Gravity-related (geoid / mean sea level) vertical CRS codes: EGM96, EGM2008, MSL height, EGM84.
_AMSL_EPSG = frozenset({5773, 3855, 5714, 5798})
_STATED_END = re.compile(r", converted from | \(per \[terrain\] vertical")


@dataclass(frozen=True, slots=True)
class Bounds:
    """Extent of the outermost post centres, degrees (not the pixel edges)."""

    south: float
    west: float
    north: float
    east: float

    def contains(self, lat: ArrayLike, lon: ArrayLike) -> BoolArray:
        """True where (lat, lon) lies within the bounds, edges included."""
        lat_a, lon_a = np.asarray(lat, dtype=np.float64), np.asarray(lon, dtype=np.float64)
        return (lat_a >= self.south) & (lat_a <= self.north) & (lon_a >= self.west) & (
            lon_a <= self.east
        )


class HeightSource(Protocol):
    """Ground heights, vectorized and for one point: what a mission's altitudes need (``Dem``,
    ``TileSet``, or a test's flat ground)."""

    def height(self, lat: ArrayLike, lon: ArrayLike) -> FloatArray:
        """Ground height in metres AMSL at degrees lat/lon; NaN for voids or outside."""
        ...

    def height_at(self, lat: float, lon: float) -> float:
        """Ground height in metres AMSL at one point; NaN for a void or outside."""
        ...


class Terrain(HeightSource, Protocol):
    """What clearance checks and the planner need from one tile or a set of tiles."""

    @property
    def bounds(self) -> Bounds: ...

    @property
    def min_spacing_m(self) -> float: ...

    def contains(self, lat: ArrayLike, lon: ArrayLike) -> BoolArray: ...


def datum_is_amsl(label: str) -> bool:
    """True when a DEM's ``vertical_datum`` label names a geoid or mean-sea-level datum.

    Heights on such a datum are AMSL to within a metre or so, which is what AGL and clearance
    assume (EGM2008 and EGM84 differ from ArduPilot's EGM96 by up to metres where gravity
    data were sparse; a request converts them, ``vertical.to_amsl``). Only the datum the
    heights are on counts, not one a label says they were converted from. False for an
    unknown/assumed label, an ellipsoidal or unrecognised EPSG code
    (e.g. ``"EPSG:4979"``), or an empty label.
    """
    # a converted DEM's label states its datum first, then what it was converted from, and a
    # request's datum first, then what the file said (``vertical.to_amsl``)
    text = _STATED_END.split(label.lower(), maxsplit=1)[0]
    if not text.strip() or "unknown" in text or "assumed" in text:
        return False
    codes = [int(code) for code in re.findall(r"epsg:\s*(\d+)", text)]
    if codes:
        return all(code in _AMSL_EPSG for code in codes)
    return re.search(r"\b(geoid|msl|amsl|egm\d*)\b", text) is not None


def local_radii_m(lat_deg: float) -> tuple[float, float]:
    """WGS84 (meridian, parallel) radii at ``lat_deg``: metres per radian north and east."""
    s = math.sin(math.radians(lat_deg))
    w = math.sqrt(1.0 - _WGS84_E2 * s * s)
    meridian = _WGS84_A * (1.0 - _WGS84_E2) / w**3
    parallel = _WGS84_A / w * math.cos(math.radians(lat_deg))
    return meridian, parallel


def flat_distance_m(lat_deg: float, lon_deg: float, to_lat_deg: float, to_lon_deg: float
                    ) -> float:
    """Ground distance (metres) from the first point to the second in the local flat frame
    at the first (``local_radii_m``): short legs, as the flight watch and checks measure them."""
    north, east = local_radii_m(lat_deg)
    return math.hypot(math.radians(to_lat_deg - lat_deg) * north,
                      math.radians(to_lon_deg - lon_deg) * east)


def on_lattice(shape: tuple[int, int], r: FloatArray, c: FloatArray) -> BoolArray:
    """True where fractional post indices (r, c) lie on a lattice of ``shape`` posts (edges
    included, within ``EDGE_TOLERANCE``)."""
    rows, cols = shape
    tol = EDGE_TOLERANCE
    return (r >= -tol) & (r <= rows - 1 + tol) & (c >= -tol) & (c <= cols - 1 + tol)


def lattice_height(heights: FloatArray, r: FloatArray, c: FloatArray) -> FloatArray:
    """Bilinear height at fractional post indices (r, c); NaN off the lattice or where a
    post around the point is void. Round-off (a post's own position recomputed in floats)
    is snapped onto the post."""
    r = np.where(np.abs(r - np.rint(r)) < _SNAP, np.rint(r), r)
    c = np.where(np.abs(c - np.rint(c)) < _SNAP, np.rint(c), c)
    return np.where(on_lattice(heights.shape, r, c), bilinear(heights, r, c), np.nan)


@dataclass(frozen=True, slots=True, eq=False)
class Dem:
    """One DEM tile: heights on posts ``lat0 - r*dlat``, ``lon0 + c*dlon`` (rows north to south).

    Parameters
    ----------
    heights : (rows, cols) float64, metres above the vertical datum; NaN marks a void.
        Stored as a read-only copy.
    lat0, lon0 : degrees of the centre of post (0, 0), the north-west post. Readers resolve
        the file's pixel convention (PixelIsArea/PixelIsPoint) to this post position.
    dlat, dlon : post spacing, degrees, both > 0.
    source, resolution, vertical_datum : labels carried into reports (the planner never
        converts datums; see NOTES 4.3).
    """

    heights: FloatArray
    lat0: float
    lon0: float
    dlat: float
    dlon: float
    source: str = ""
    resolution: str = ""
    vertical_datum: str = "unknown (assumed AMSL)"

    def __post_init__(self) -> None:
        h = np.array(self.heights, dtype=np.float64)
        if h.ndim != 2 or min(h.shape) < 2:
            raise ValueError(f"DEM heights must be 2-D with at least 2x2 posts, got {h.shape}")
        if not (self.dlat > 0 and self.dlon > 0):
            raise ValueError(f"post spacing must be > 0, got dlat={self.dlat}, dlon={self.dlon}")
        if not (math.isfinite(self.lat0) and math.isfinite(self.lon0)):
            raise ValueError(f"origin must be finite, got lat0={self.lat0}, lon0={self.lon0}")
        h.setflags(write=False)
        object.__setattr__(self, "heights", h)
        for name in ("lat0", "lon0", "dlat", "dlon"):
            object.__setattr__(self, name, float(getattr(self, name)))

    @property
    def shape(self) -> tuple[int, int]:
        """(rows north to south, columns west to east)."""
        return self.heights.shape

    @property
    def bounds(self) -> Bounds:
        """Extent of the post centres."""
        rows, cols = self.shape
        return Bounds(
            south=self.lat0 - (rows - 1) * self.dlat,
            west=self.lon0,
            north=self.lat0,
            east=self.lon0 + (cols - 1) * self.dlon,
        )

    @property
    def spacing_m(self) -> tuple[float, float]:
        """(north-south, east-west) post spacing in metres at the tile's centre latitude."""
        b = self.bounds
        meridian, parallel = local_radii_m(0.5 * (b.south + b.north))
        return meridian * math.radians(self.dlat), parallel * math.radians(self.dlon)

    @property
    def min_spacing_m(self) -> float:
        """The finer of the two post spacings, metres; clearance sampling is based on it."""
        return min(self.spacing_m)

    @property
    def void_count(self) -> int:
        """Number of void posts."""
        return int(np.count_nonzero(np.isnan(self.heights)))

    def _fractional_index(self, lat: ArrayLike, lon: ArrayLike) -> tuple[FloatArray, FloatArray]:
        lat_a, lon_a = np.broadcast_arrays(
            np.asarray(lat, dtype=np.float64), np.asarray(lon, dtype=np.float64)
        )
        return (self.lat0 - lat_a) / self.dlat, (lon_a - self.lon0) / self.dlon

    def contains(self, lat: ArrayLike, lon: ArrayLike) -> BoolArray:
        """True where (lat, lon) lies inside the lattice of posts (edges included)."""
        return on_lattice(self.shape, *self._fractional_index(lat, lon))

    def height(self, lat: ArrayLike, lon: ArrayLike) -> FloatArray:
        """Bilinear height (metres) at (lat, lon) degrees, any broadcastable shapes.

        NaN where the query is outside the posts or where any of the four posts around it is
        void: an unknown height must never become a number (NOTES 1.3). Inside the
        ``EDGE_TOLERANCE`` band the query is clamped onto the posts (``terrain.interp``).
        """
        return lattice_height(self.heights, *self._fractional_index(lat, lon))

    def height_at(self, lat: float, lon: float) -> float:
        """Bilinear height (metres) at one point, degrees; NaN where void or outside."""
        return float(self.height(lat, lon))

    def post_lat_lon(self, row: ArrayLike, col: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Degrees (lat, lon) of the centre of post (row, col)."""
        r, c = np.asarray(row, dtype=np.float64), np.asarray(col, dtype=np.float64)
        return self.lat0 - r * self.dlat, self.lon0 + c * self.dlon


def tile_key(lat: ArrayLike, lon: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The 1-degree cell of each point: (floor(lat), floor(lon)), as SRTM names its tiles."""
    return (
        np.floor(np.asarray(lat, dtype=np.float64)).astype(np.int64),
        np.floor(np.asarray(lon, dtype=np.float64)).astype(np.int64),
    )


def tile_name(lat_floor: int, lon_floor: int) -> str:
    """SRTM-style name of a 1-degree cell, e.g. ``N44W072`` for (44, -72)."""
    ns = "N" if lat_floor >= 0 else "S"
    ew = "E" if lon_floor >= 0 else "W"
    return f"{ns}{abs(lat_floor):02d}{ew}{abs(lon_floor):03d}"


def _dem_key(dem: Dem) -> tuple[int, int]:
    b = dem.bounds
    lat_k, lon_k = tile_key(0.5 * (b.south + b.north), 0.5 * (b.west + b.east))
    return int(lat_k), int(lon_k)


@dataclass(frozen=True, slots=True, eq=False)
class TileSet:
    """Several DEM tiles answering ``height(lat, lon)`` as one terrain, without blending seams.

    Each query goes to the tile of its 1-degree cell, ``(floor(lat), floor(lon))`` (a tile's
    cell is the one holding its centre). Only when that cell has no tile, or the tile does not
    reach the point (e.g. a query exactly on the outer north/east edge of the set), is the
    first other tile that contains the point used. Heights of two tiles are never averaged:
    real neighbours disagree on their shared edge by up to 174 m (NOTES 1.1).

    Seam rule: inside its cell each tile's own bilinear surface is the ground; on a line where
    the answering tile's posts end and another tile's reach (the shared edge row or column of
    SRTM neighbours) the higher of the two is. The exact clearance proof does the same: a
    leg is cut at every tile edge and each stretch walked on its own tile up to the seam, so
    the seam point is judged on both tiles' posts and the lower clearance kept. A clearance
    proven over a set thus holds over each tile's own ground, whichever tile is right.

    Raises ``ValueError`` if two tiles share a cell; ``io.load_dem`` turns that into an
    ``InputError`` naming both files.
    """

    tiles: tuple[Dem, ...]

    def __post_init__(self) -> None:
        tiles = tuple(self.tiles)
        if not tiles:
            raise ValueError("a tile set needs at least one tile")
        seen: dict[tuple[int, int], str] = {}
        for dem in tiles:
            key = _dem_key(dem)
            if key in seen:
                raise ValueError(
                    f"tiles {seen[key]!r} and {dem.source!r} both cover {tile_name(*key)}"
                )
            seen[key] = dem.source
        object.__setattr__(self, "tiles", tiles)

    @property
    def keys(self) -> tuple[tuple[int, int], ...]:
        """The (floor lat, floor lon) cell of each tile, in tile order."""
        return tuple(_dem_key(t) for t in self.tiles)

    @property
    def bounds(self) -> Bounds:
        """Smallest box holding every tile's posts (cells inside it may still be missing)."""
        bs = [t.bounds for t in self.tiles]
        return Bounds(
            south=min(b.south for b in bs),
            west=min(b.west for b in bs),
            north=max(b.north for b in bs),
            east=max(b.east for b in bs),
        )

    @property
    def min_spacing_m(self) -> float:
        """The finest post spacing of any tile, metres."""
        return min(t.min_spacing_m for t in self.tiles)

    def contains(self, lat: ArrayLike, lon: ArrayLike) -> BoolArray:
        """True where some tile's posts reach (lat, lon)."""
        lat_a, lon_a = np.broadcast_arrays(np.asarray(lat, float), np.asarray(lon, float))
        out = np.zeros(lat_a.shape, dtype=bool)
        for dem in self.tiles:
            out |= dem.contains(lat_a, lon_a)
        return out

    def owner(self, lat: ArrayLike, lon: ArrayLike) -> NDArray[np.intp]:
        """Index into ``tiles`` of the tile that answers each query; -1 where none reaches it."""
        lat_a, lon_a = np.broadcast_arrays(np.asarray(lat, float), np.asarray(lon, float))
        lat_k, lon_k = tile_key(lat_a, lon_a)
        owner = np.full(lat_a.shape, -1, dtype=np.intp)
        for i, dem in enumerate(self.tiles):
            klat, klon = _dem_key(dem)
            mine = (lat_k == klat) & (lon_k == klon) & dem.contains(lat_a, lon_a)
            owner[mine] = i
        for i, dem in enumerate(self.tiles):
            fallback = (owner == -1) & dem.contains(lat_a, lon_a)
            owner[fallback] = i
        return owner

    def height(self, lat: ArrayLike, lon: ArrayLike) -> FloatArray:
        """Bilinear height (metres) from the one tile that owns each query, the higher of two
        on a seam (class docstring); NaN if void/outside."""
        lat_a, lon_a = np.broadcast_arrays(np.asarray(lat, float), np.asarray(lon, float))
        owner = self.owner(lat_a, lon_a)
        out = np.full(lat_a.shape, np.nan)
        for i in np.unique(owner[owner >= 0]):
            sel = owner == i
            out[sel] = self.tiles[i].height(lat_a[sel], lon_a[sel])
        if len(self.tiles) > 1:  # on a seam line, the other tile's edge too: the higher
            near = self._on_some_edge(lat_a, lon_a) & (owner >= 0)
            for i in np.unique(owner[near]):
                sel = np.flatnonzero(near & (owner == i))
                mine = _edges(self.tiles[i], lat_a.flat[sel], lon_a.flat[sel])
                edge = mine.any(axis=1)  # few: the rest is read from its tile alone
                if not edge.any():
                    continue
                sel, mine = sel[edge], mine[edge]
                for j, dem in enumerate(self.tiles):
                    if j == i:
                        continue
                    theirs = _edges(dem, lat_a.flat[sel], lon_a.flat[sel])
                    # facing edges: my north and their south, my east and their west, ...
                    meet = (mine & theirs[:, [1, 0, 3, 2]]).any(axis=1)
                    if meet.any():
                        at = sel[meet]
                        # NaN from either stays NaN: the proof finds that side unknown too
                        out.flat[at] = np.maximum(out.flat[at], dem.height(lat_a.flat[at],
                                                                           lon_a.flat[at]))
        return out

    def _on_some_edge(self, lat: FloatArray, lon: FloatArray) -> BoolArray:
        """A cheap first pass of ``_edges``: True where a point lies on the latitude or the
        longitude of some tile's outer post line (whole degrees for SRTM: a few compares)."""
        lines: dict[tuple[int, float], float] = {}
        for dem in self.tiles:
            b = dem.bounds
            for axis, value, step in ((0, b.north, dem.dlat), (0, b.south, dem.dlat),
                                      (1, b.west, dem.dlon), (1, b.east, dem.dlon)):
                key = (axis, value)
                lines[key] = max(lines.get(key, 0.0), 2.0 * _SNAP * step)
        out = np.zeros(lat.shape, dtype=bool)
        for (axis, value), tol in lines.items():
            out |= np.abs((lat if axis == 0 else lon) - value) <= tol
        return out

    def height_at(self, lat: float, lon: float) -> float:
        """Height (metres) at one point from the tile that owns it; NaN if void/outside."""
        return float(self.height(lat, lon))

def _edges(dem: Dem, lat: FloatArray, lon: FloatArray) -> BoolArray:
    """(K, 4): whether each point lies on the north, south, west, east outer post line of
    ``dem`` (to round-off, not the whole ``EDGE_TOLERANCE`` band, inside which the proof too
    reads one tile) and within the tile along it: where a neighbour's posts take over."""
    r, c = dem._fractional_index(lat, lon)
    rows, cols = dem.shape
    inside = on_lattice(dem.shape, r, c)
    return np.column_stack([np.abs(r) <= _SNAP, np.abs(r - (rows - 1)) <= _SNAP,
                            np.abs(c) <= _SNAP, np.abs(c - (cols - 1)) <= _SNAP]) & inside[:, None]


def datum_warning(terrain: Dem | TileSet | None) -> str | None:
    """One line when a DEM's vertical datum is not a geoid/MSL one (AGL assumes AMSL)."""
    if terrain is None:
        return None
    tiles = terrain.tiles if isinstance(terrain, TileSet) else (terrain,)
    kept = list(dict.fromkeys(t.vertical_datum for t in tiles
                              if "taken as EGM96" in t.vertical_datum))
    if kept:  # another geoid model, unconverted for want of its grids (vertical.to_amsl)
        return (f"DEM heights {', '.join(repr(k) for k in kept)}: used as ArduPilot's AMSL "
                "(EGM96) unconverted; the geoid models differ by decimetres to metres")
    labels = list(dict.fromkeys(t.vertical_datum for t in tiles
                                if not datum_is_amsl(t.vertical_datum)))
    if not labels:
        return None
    named = ", ".join(repr(label) for label in labels)
    return (f"DEM vertical datum {named} is not a geoid/MSL datum: AGL and clearance assume "
            "its heights are AMSL (an ellipsoidal height differs by the geoid offset, tens "
            "of metres)")
