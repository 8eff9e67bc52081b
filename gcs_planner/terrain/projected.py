"""A DEM on a projected grid (UTM, national grids, LAEA, ...), kept on its own metric posts.

Survey and LiDAR DEMs come on a regular grid in a projected CRS; resampling them to lat/lon
would move the posts, and the exact clearance proof is exact only over the posts it is given.
So a ``ProjectedDem`` keeps the grid as it is: heights on posts ``x0 + c*dx`` east, ``y0 -
r*dy`` north (rows north to south, as ``Dem``), in the CRS's own axis units, and the ground is
the bilinear surface of those posts in (x, y). A query in lat/lon is mapped through the CRS
(pyproj, always_xy) to the grid; ``grid_index`` gives the fractional (row, col) every
consumer of the grid works in (heights here; the clearance proof's cell walk).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gcs_planner.terrain.dem import Bounds, lattice_height, on_lattice

__all__ = ["ProjectedDem"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
_WGS84 = "EPSG:4326"
_EDGE_SAMPLES = 64  # points per grid edge when its outline is mapped to lat/lon


@dataclass(frozen=True, slots=True, eq=False)
class ProjectedDem:
    """One DEM on a projected grid.

    Parameters
    ----------
    heights : (rows, cols) float64 (or float32, kept so: a survey raster's posts as stored,
        half the memory; every height computed from them is float64), metres above the
        vertical datum; NaN marks NODATA. Kept as given when already read-only (a reader's),
        else copied.
    x0, y0 : CRS coordinates of the centre of post (0, 0), the north-west post (readers
        resolve PixelIsArea/PixelIsPoint to post centres).
    dx, dy : post spacing in the CRS's axis units, both > 0 (x east with columns, y north
        against rows).
    crs : the horizontal CRS (``pyproj.CRS``, projected).
    source, resolution, vertical_datum : labels carried into reports, as ``Dem``'s.
    """

    heights: FloatArray
    x0: float
    y0: float
    dx: float
    dy: float
    crs: Any  # pyproj.CRS (pyproj is imported lazily: the default install reads SRTM without)
    source: str = ""
    resolution: str = ""
    vertical_datum: str = "unknown (assumed EGM96 AMSL)"
    _to_grid: Any = field(init=False, repr=False)
    _to_geodetic: Any = field(init=False, repr=False)

    def __post_init__(self) -> None:
        from pyproj import CRS, Transformer

        h = np.asarray(self.heights)
        if h.dtype != np.float32:  # float32 posts (a survey raster's) are kept as stored
            h = np.asarray(h, dtype=np.float64)
        if h.flags.writeable:  # the caller's: a read-only copy (a reader's own is kept)
            h = h.copy()
        if h.ndim != 2 or min(h.shape) < 2:
            raise ValueError(f"DEM heights must be 2-D with at least 2x2 posts, got {h.shape}")
        if not (self.dx > 0 and self.dy > 0):
            raise ValueError(f"post spacing must be > 0, got dx={self.dx}, dy={self.dy}")
        crs = CRS.from_user_input(self.crs)
        if not crs.is_projected:
            raise ValueError(f"a ProjectedDem needs a projected CRS, got {crs.name}")
        h.setflags(write=False)
        object.__setattr__(self, "heights", h)
        object.__setattr__(self, "crs", crs)
        for name in ("x0", "y0", "dx", "dy"):
            object.__setattr__(self, name, float(getattr(self, name)))
        # our lat/lon are WGS 84 (GPS, MAVLink): through PROJ's best transformation to the
        # grid's datum (GDA94, NAD83, ETRS89 differ from it by up to a few metres)
        object.__setattr__(self, "_to_grid",
                           Transformer.from_crs(_WGS84, crs, always_xy=True))
        object.__setattr__(self, "_to_geodetic",
                           Transformer.from_crs(crs, _WGS84, always_xy=True))

    @property
    def shape(self) -> tuple[int, int]:
        """(rows north to south, columns west to east)."""
        return self.heights.shape

    @property
    def unit_m(self) -> float:
        """Metres per CRS axis unit (1 for metres, 0.3048006 for US survey feet)."""
        return float(self.crs.axis_info[0].unit_conversion_factor)

    @property
    def spacing_m(self) -> tuple[float, float]:
        """(north-south, east-west) post spacing in grid metres."""
        return self.dy * self.unit_m, self.dx * self.unit_m

    @property
    def min_spacing_m(self) -> float:
        return min(self.spacing_m)

    @property
    def void_count(self) -> int:
        return int(np.count_nonzero(np.isnan(self.heights)))

    def grid_xy(self, lat: ArrayLike, lon: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """CRS (x, y) of WGS 84 (lat, lon) degrees."""
        lat_a, lon_a = np.broadcast_arrays(np.asarray(lat, dtype=np.float64),
                                           np.asarray(lon, dtype=np.float64))
        x, y = self._to_grid.transform(lon_a, lat_a)
        return np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)

    def grid_index(self, lat: ArrayLike, lon: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Fractional (row, col) of (lat, lon): post (0, 0) is (0, 0)."""
        x, y = self.grid_xy(lat, lon)
        return (self.y0 - y) / self.dy, (x - self.x0) / self.dx

    def post_lat_lon(self, row: ArrayLike, col: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Degrees (lat, lon) of the centre of post (row, col)."""
        r, c = np.asarray(row, dtype=np.float64), np.asarray(col, dtype=np.float64)
        lon, lat = self._to_geodetic.transform(self.x0 + c * self.dx, self.y0 - r * self.dy)
        return np.asarray(lat, dtype=np.float64), np.asarray(lon, dtype=np.float64)

    @property
    def bounds(self) -> Bounds:
        """The lat/lon box around the grid's outline (its edges densely mapped)."""
        rows, cols = self.shape
        t = np.linspace(0.0, 1.0, _EDGE_SAMPLES)
        r = np.concatenate([np.zeros_like(t), t * (rows - 1), np.full_like(t, rows - 1),
                            (1.0 - t) * (rows - 1)])
        c = np.concatenate([t * (cols - 1), np.full_like(t, cols - 1), (1.0 - t) * (cols - 1),
                            np.zeros_like(t)])
        lat, lon = self.post_lat_lon(r, c)
        return Bounds(south=float(lat.min()), west=float(lon.min()), north=float(lat.max()),
                      east=float(lon.max()))

    def contains(self, lat: ArrayLike, lon: ArrayLike) -> BoolArray:
        """True where (lat, lon) lies inside the lattice of posts (edges included)."""
        return on_lattice(self.shape, *self.grid_index(lat, lon))

    def height(self, lat: ArrayLike, lon: ArrayLike) -> FloatArray:
        """Bilinear height (metres) of the grid's posts at (lat, lon) degrees; NaN outside or
        where a post around the point is NODATA."""
        return lattice_height(self.heights, *self.grid_index(lat, lon))

    def height_at(self, lat: float, lon: float) -> float:
        return float(self.height(lat, lon))

    def describe_crs(self) -> str:
        """'EPSG:32633 WGS 84 / UTM zone 33N' when the file states the code, else the CRS's
        name, marked user-defined, with the EPSG code PROJ finds equal to it if any (never
        passed off as the file's own)."""
        ident = self.crs.to_json_dict().get("id") or {}
        code = ident.get("code") if ident.get("authority") == "EPSG" else None
        if code:
            return f"EPSG:{code} {self.crs.name}"
        same = self.crs.to_epsg(min_confidence=90)
        return f"{self.crs.name} (user-defined{f', = EPSG:{same}' if same else ''})"
