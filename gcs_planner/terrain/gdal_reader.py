"""DEMs in the raster formats GDAL reads (.asc, .img, DTED, .bil, ...), through the optional
``gdal`` extra (rasterio, whose wheels bundle GDAL).

The default install reads SRTM ``.hgt`` and GeoTIFF (COG included) with its own readers and
needs no GDAL; survey and national mapping DEMs also come as Arc/Info ASCII grids, Erdas
Imagine, DTED, ESRI BIL/FLT, SAGA or netCDF, which only GDAL reads well. Posts and NODATA
come out exactly as ``geotiff.read_geotiff`` gives them: GDAL's geotransform is always the
pixel-area one (it shifts PixelIsPoint and DTED's edge posts by half a pixel itself), so the
posts are the pixel centres; NODATA (in the raster's own type) and NaN samples are NaN.
Lat/lon rasters on WGS 84 become a :class:`Dem`, projected ones a :class:`ProjectedDem` on
the grid's own posts (never resampled).
"""

from __future__ import annotations

import importlib.util
import math
import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from gcs_planner.errors import InputError
from gcs_planner.terrain.dem import Dem
from gcs_planner.terrain.geotiff import _DTED_DATUM, MAX_POSTS, _heights, read_geotiff
from gcs_planner.terrain.projected import ProjectedDem

__all__ = ["GDAL_SUFFIXES", "read_gdal", "read_tiff"]

GDAL_SUFFIXES = (".asc", ".img", ".dt0", ".dt1", ".dt2", ".bil", ".flt", ".sdat", ".nc")
"""File endings read by :func:`read_gdal` (GDAL drivers AAIGrid, HFA, DTED, EHdr, SAGA,
netCDF). Not ``.tif``/``.hgt`` (our own readers, no GDAL needed) nor ``.vrt`` (``terrain``'s
own VRT reader)."""

_EXTRA_HINT = "needs the optional 'gdal' extra: pip install 'gcs-planner[gdal]'"
_UNSTATED_GEOGRAPHIC = "unknown (assumed AMSL)"  # as geotiff.read_geotiff labels them
_UNSTATED_PROJECTED = "unknown (assumed EGM96 AMSL)"  # as geokeys.vertical_datum does
_WGS84_DATUM_PREFIX = "world geodetic system 1984"
_HEIGHT_UNITS = {"m": 1.0, "metre": 1.0, "meter": 1.0, "metres": 1.0, "meters": 1.0,
                 "ft": 0.3048, "foot": 0.3048, "feet": 0.3048, "us survey foot": 1200 / 3937,
                 "ftus": 1200 / 3937, "us_survey_foot": 1200 / 3937, "us-ft": 1200 / 3937}
"""Band unit labels (GDAL's GetUnitType, lower case) -> metres; any other is refused."""


def read_tiff(path: str | os.PathLike[str]) -> Dem | ProjectedDem:
    """A GeoTIFF (COG included) by our own reader; only when that refuses it for want of
    imagecodecs (LZW, ZSTD, JPEG... codecs) and rasterio is installed, by GDAL instead, so
    that either extra reads such a tile. Every other refusal stands (GDAL would read a
    damaged or mis-georeferenced file with less scrutiny)."""
    try:
        return read_geotiff(path)
    except InputError as err:
        if "needs imagecodecs" not in err.message or importlib.util.find_spec("rasterio") is None:
            raise
    return read_gdal(path)


def _rasterio(path: Path) -> Any:
    """rasterio, imported only when a GDAL format is read (the default install lacks it)."""
    try:  # by name: rasterio ships no type hints, and mypy runs with and without it
        rasterio = importlib.import_module("rasterio")
    except ImportError:
        suffix = "".join(path.suffixes[-1:]).lower() or "this file"
        raise InputError(f"reading {suffix} {_EXTRA_HINT}", path=path) from None
    return rasterio


def _first_line(err: BaseException) -> str:
    cause = err.__cause__ or err.__context__
    if cause is not None and "previous exception" in str(err):  # rasterio's wrapper of GDAL's
        err = cause
    text = str(err).strip()
    return (text.splitlines()[0] if text else type(err).__name__)[:160]


def _horizontal_and_vertical(ds: Any, path: Path) -> tuple[Any, Any]:
    """(horizontal pyproj CRS, vertical sub-CRS or None) of the dataset's CRS."""
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    if ds.crs is None:
        raise InputError(f"no CRS in the {ds.driver} file (an .asc/.bil needs its .prj "
                         "beside it); add one, e.g. gdal_edit -a_srs EPSG:nnnn", path=path)
    try:
        crs = CRS.from_wkt(ds.crs.to_wkt(version="WKT2_2019"))
    except CRSError as err:
        raise InputError(f"its CRS is not one PROJ reads: {_first_line(err)}",
                         path=path) from None
    if crs.is_compound and len(crs.sub_crs_list) > 1:
        return crs.sub_crs_list[0], crs.sub_crs_list[1]
    return crs, None


def _require_wgs84(crs: Any, path: Path) -> None:
    datum = crs.datum.name if crs.datum is not None else ""
    if not datum.lower().startswith(_WGS84_DATUM_PREFIX) and crs.to_epsg() != 4326:
        raise InputError(f"geographic CRS must be on WGS 84 (EPSG:4326), got {crs.name} "
                         f"(datum {datum or 'not stated'}); reproject it, e.g. gdalwarp "
                         "-t_srs EPSG:4326", path=path)
    axis = crs.axis_info[0] if crs.axis_info else None
    if axis is not None and not math.isclose(axis.unit_conversion_factor, math.pi / 180):
        raise InputError(f"geographic units must be degrees, got {axis.unit_name}", path=path)


def _require_east_north(crs: Any, path: Path) -> None:
    directions = [axis.direction for axis in crs.axis_info[:2]]
    if "west" in directions:  # as geokeys: polar grids say north/south, and are fine
        raise InputError(f"{crs.name} has axes pointing {' and '.join(directions)}; only "
                         "grids with x east and y north are supported (reproject it)",
                         path=path)


def _vertical_label(vertical: Any, ds: Any, projected: bool) -> str:
    """As geokeys.vertical_datum / geotiff._vertical_datum word it, so that
    ``vertical.stated_vertical`` reads it back."""
    if vertical is not None:
        code = vertical.to_epsg(min_confidence=100)
        return f"{vertical.name} (EPSG:{code})" if code else f"{vertical.name} (WKT)"
    dted = str(ds.tags().get("DTED_VerticalDatum", "")).strip().upper()
    if dted in _DTED_DATUM:
        return f"{_DTED_DATUM[dted]} (DTED {dted})"
    return _UNSTATED_PROJECTED if projected else _UNSTATED_GEOGRAPHIC


def _height_unit_m(ds: Any, vertical: Any, path: Path) -> float | None:
    """Metres per stored height unit: the vertical CRS's axis, else the band's unit; None
    when neither states one."""
    if vertical is not None and vertical.axis_info:
        return float(vertical.axis_info[0].unit_conversion_factor)
    unit = str((ds.units or ("",))[0] or "").strip()
    if not unit:
        return None
    # the whole label, else its first word ("m a.s.l.", "meters above sea level")
    factor = _HEIGHT_UNITS.get(unit.lower(), _HEIGHT_UNITS.get(unit.lower().split()[0]))
    if factor is None:
        raise InputError(f"band unit {unit!r} is not a length unit understood here "
                         "(m, ft, US survey foot)", path=path)
    return factor


def _check_shape(ds: Any, path: Path) -> None:
    if ds.count != 1:
        more = f" (subdatasets: {', '.join(ds.subdatasets[:4])})" if ds.subdatasets else ""
        raise InputError(f"expected one band of heights, got {ds.count}{more}", path=path)
    rows, cols = ds.height, ds.width
    if rows < 2 or cols < 2:
        raise InputError(f"raster is {rows} x {cols} posts; a DEM needs at least 2 x 2",
                         path=path)
    if rows * cols > MAX_POSTS:
        raise InputError(f"raster is {rows} x {cols} posts, more than the {MAX_POSTS:,} this "
                         "reader loads; crop it to the area flown (e.g. gdal_translate "
                         "-projwin)", path=path)
    if np.dtype(ds.dtypes[0]).kind not in "iuf":
        raise InputError(f"heights of type {ds.dtypes[0]} are not numbers", path=path)


def _posts(ds: Any, path: Path) -> tuple[float, float, float, float, bool]:
    """(x0, y0 of row 0 as stored, dx, dy, south_up) of the pixel centres."""
    t = ds.transform
    if t.is_identity:  # what GDAL gives a raster without one
        raise InputError(f"no georeference (geotransform) in the {ds.driver} file", path=path)
    if t.b != 0 or t.d != 0:
        raise InputError("rotated/sheared raster (geotransform) not supported; warp it "
                         "north-up, e.g. gdalwarp", path=path)
    if not (t.a > 0 and t.e != 0 and math.isfinite(t.a) and math.isfinite(t.e)):
        raise InputError(f"bad pixel size ({t.a}, {t.e}) in the geotransform (no "
                         "georeference?)", path=path)
    return t.c + 0.5 * t.a, t.f + 0.5 * t.e, t.a, abs(t.e), t.e > 0


def _read(ds: Any, path: Path) -> np.ndarray:
    """Band 1 as float64 metres-or-stored-units, NODATA -> NaN, GDAL's scale/offset applied."""
    raw = ds.read(1)
    nodata = ds.nodatavals[0]
    heights = _heights(raw, None if nodata is None else float(nodata))
    scale, offset = ds.scales[0], ds.offsets[0]
    if scale not in (None, 1.0) or offset not in (None, 0.0):
        heights = heights * (1.0 if scale is None else scale) + (offset or 0.0)
    return heights


def read_gdal(path: str | os.PathLike[str]) -> Dem | ProjectedDem:
    """Load a one-band DEM in any raster format GDAL reads (:data:`GDAL_SUFFIXES`).

    A geographic CRS on WGS 84 gives a :class:`Dem` on lat/lon posts, a projected one a
    :class:`ProjectedDem` on its own posts; posts at pixel centres, NODATA NaN, heights in
    metres (a vertical CRS's or the band's unit). The vertical datum is the compound CRS's
    vertical part, DTED's stated datum, else unknown (worded as the GeoTIFF reader does).
    Nothing is written beside the file (GDAL's .aux.xml is off).

    Raises
    ------
    InputError
        If rasterio is not installed (naming the extra), GDAL cannot open or decode the
        file, it has no CRS, a geographic CRS not on WGS 84, a rotated geotransform, not
        exactly one band, or is too large.
    """
    p = Path(path)
    rasterio = _rasterio(p)
    errors: Any = importlib.import_module("rasterio.errors")

    if not p.is_file():
        raise InputError("no such file", path=p)
    try:
        with warnings.catch_warnings(), rasterio.Env(GDAL_PAM_ENABLED="NO"), \
                rasterio.open(p) as ds:
            warnings.simplefilter("ignore", errors.NotGeoreferencedWarning)  # refused below
            _check_shape(ds, p)
            horizontal, vertical = _horizontal_and_vertical(ds, p)
            x0, y0, dx, dy, south_up = _posts(ds, p)
            heights = _read(ds, p)
            driver = str(ds.driver)
            datum = _vertical_label(vertical, ds, horizontal.is_projected)
            unit_m = _height_unit_m(ds, vertical, p)
    except InputError:
        raise
    except (errors.RasterioError, OSError, ValueError) as err:
        raise InputError(f"GDAL cannot read it: {_first_line(err)}", path=p) from None
    if south_up:  # row 0 is the south edge: rows north to south, as Dem/ProjectedDem hold them
        heights = heights[::-1]
        y0 += (heights.shape[0] - 1) * dy
    return _build(p, heights, horizontal, (x0, y0, dx, dy), datum, unit_m, driver)


def _build(p: Path, heights: np.ndarray, crs: Any, grid: tuple[float, float, float, float],
           datum: str, unit_m: float | None, driver: str) -> Dem | ProjectedDem:
    x0, y0, dx, dy = grid
    if unit_m is not None and unit_m != 1.0:
        heights = heights * unit_m
    heights = np.ascontiguousarray(heights)
    try:
        if crs.is_geographic:
            _require_wgs84(crs, p)
            arcsec = f'{dy * 3600:.4g}" x {dx * 3600:.4g}"'
            return Dem(heights, lat0=y0, lon0=x0, dlat=dy, dlon=dx, source=str(p),
                       resolution=f"{arcsec} {driver}", vertical_datum=datum)
        if not crs.is_projected:
            raise InputError(f"CRS {crs.name} is neither geographic nor projected", path=p)
        _require_east_north(crs, p)
        axis_m = float(crs.axis_info[0].unit_conversion_factor)
        if unit_m is None and axis_m != 1.0:
            datum += "; height unit not stated: metres assumed"
        unit = crs.axis_info[0].unit_name
        size = (f"{dx:g} m x {dy:g} m" if axis_m == 1.0 else
                f"{dx:g} x {dy:g} {unit} ({dx * axis_m:.4g} m x {dy * axis_m:.4g} m)")
        heights.setflags(write=False)  # ours alone: ProjectedDem keeps it without a copy
        return ProjectedDem(heights, x0=x0, y0=y0, dx=dx, dy=dy, crs=crs, source=str(p),
                            resolution=f"{size} {driver}", vertical_datum=datum)
    except (ValueError, RuntimeError) as err:  # a post off the globe; pyproj's errors
        raise InputError(f"not a usable DEM: {_first_line(err)}", path=p) from None
