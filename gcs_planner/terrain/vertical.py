"""Vertical datums: what a DEM's heights are measured from, and their conversion to EGM96.

ArduPilot's "AMSL" (a mission item's absolute altitude, home's altitude, the terrain
server's heights) is the GPS receiver's height above mean sea level: u-blox's ``hMSL`` (the
receiver's own geoid, EGM96 on u-blox and most GNSS modules), DroneCAN's ``height_msl_mm``;
``GPS_DRV_OPTIONS`` bit 4 makes the u-blox driver use ellipsoid heights instead. Its terrain
data (SRTM) is EGM96 too. So a DEM's heights are converted to EGM96 height (EPSG:5773),
once per post, through PROJ's best transformation, from the datum the file states (or, when
it states none, the request's ``[terrain] vertical``). PROJ's grids are used only where
installed: network access stays off, and a missing grid is refused naming it.
"""

from __future__ import annotations

import re
import sqlite3
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from gcs_planner.errors import InputError
from gcs_planner.terrain.dem import Dem
from gcs_planner.terrain.projected import ProjectedDem

__all__ = ["VerticalRef", "NAMES", "TARGET", "parse_vertical", "stated_vertical", "to_amsl",
           "missing_grids"]

D = TypeVar("D", Dem, ProjectedDem)

TARGET_EPSG = 5773  # EGM96 height
_TARGET_COMPOUND = "EPSG:9707"  # WGS 84 + EGM96 height
_MSL_GENERIC = 5714  # "MSL height": mean sea level with no model named, taken as it is
_ELLIPSOID_3D = 4979  # WGS 84 (3D): ellipsoidal heights of lat/lon posts
_CHUNK = 1 << 20  # posts per PROJ call (bounded memory for large grids)
_OTHER_GEOIDS = frozenset({3855, 5798})
"""EGM2008 and EGM84 height: global geoid models like EGM96, kept unconverted (with a warning
on every plan) when the grids to convert them are not installed."""

NAMES: dict[str, int | None] = {
    "egm96": 5773, "egm2008": 3855, "egm84": 5798, "msl": 5714, "ellipsoid": None,
    "navd88": 5703, "ngvd29": 7968, "cgvd2013": 6647, "ahd": 5711, "nzvd2016": 7839,
    "evrf2007": 5621, "evrf2019": 9389, "dhhn2016": 7837, "odn": 5701,
}
"""``[terrain] vertical`` names -> EPSG vertical CRS (None: ellipsoidal heights)."""


@dataclass(frozen=True, slots=True)
class VerticalRef:
    """A height reference: an EPSG vertical CRS (``code``), or ellipsoidal heights
    (``ellipsoid``; ``code`` is then a geographic 3D CRS, or None for the grid's own)."""

    code: int | None
    name: str
    ellipsoid: bool = False

    @property
    def is_target(self) -> bool:
        """Already what ArduPilot's AMSL means (EGM96, or a generic MSL taken as it is)."""
        return not self.ellipsoid and self.code is not None and (
            self.code == _MSL_GENERIC or _datum_code(self.code) == _datum_code(TARGET_EPSG))

    def same_datum(self, other: VerticalRef) -> bool:
        """True when both measure from the same surface (units may differ)."""
        if self.ellipsoid or other.ellipsoid:
            return self.ellipsoid and other.ellipsoid
        assert self.code is not None and other.code is not None
        return self.code == other.code or _datum_code(self.code) == _datum_code(other.code)


TARGET = VerticalRef(TARGET_EPSG, "EGM96 height (EPSG:5773)")


def _crs(code: int) -> Any:
    from pyproj import CRS

    return CRS.from_epsg(code)


def _datum_code(code: int) -> str | None:
    crs = _crs(code)
    ident = (crs.datum.to_json_dict().get("id") or {}) if crs.datum is not None else {}
    return str(ident.get("code")) if ident else (crs.datum.name if crs.datum else None)


def _ref_of_code(code: int) -> VerticalRef:
    """The reference of an EPSG code: a vertical CRS, or a geographic 3D CRS (ellipsoid)."""
    from pyproj.exceptions import CRSError

    try:
        crs = _crs(code)
    except CRSError:
        raise ValueError(f"EPSG:{code} is not in PROJ's database") from None
    if crs.is_vertical:
        return VerticalRef(code, f"{crs.name} (EPSG:{code})")
    if crs.is_geographic and len(crs.axis_info) == 3:
        return VerticalRef(code, f"ellipsoidal heights of {crs.name} (EPSG:{code})", True)
    raise ValueError(f"EPSG:{code} ({crs.name}) is neither a vertical CRS nor a geographic "
                     "3D CRS (ellipsoidal heights)")


def parse_vertical(text: str) -> VerticalRef:
    """``[terrain] vertical``: a name of :data:`NAMES` or ``EPSG:nnnn`` (a vertical CRS, or a
    geographic 3D CRS for ellipsoidal heights). ValueError saying what is allowed."""
    key = text.strip().lower()
    if key in NAMES:
        code = NAMES[key]
        if code is None:
            return VerticalRef(None, "ellipsoidal heights", True)
        return _ref_of_code(code)
    m = re.fullmatch(r"epsg:(\d+)", key)
    if m is None:
        raise ValueError(f"must be one of {', '.join(NAMES)} or 'EPSG:nnnn', got {text!r}")
    return _ref_of_code(int(m.group(1)))


_UNSTATED = re.compile(r"unknown|assumed|synthetic", re.IGNORECASE)
_DTED = {"E96": 5773, "E08": 3855, "MSL": _MSL_GENERIC}


def stated_vertical(label: str) -> VerticalRef | None:
    """The reference a reader's ``vertical_datum`` label states, None when it states none
    (``unknown``/``assumed``; synthetic maps are AMSL by construction) or states it only in
    words no EPSG code can be found for (a free VerticalCitationGeoKey)."""
    if _UNSTATED.search(label):
        return None
    m = re.search(r"\(EPSG:(\d+)\)|^EPSG:(\d+)\b", label)
    if m:
        return _ref_of_code(int(m.group(1) or m.group(2)))
    m = re.search(r"\(VerticalDatumGeoKey (\d+)\)", label)
    if m:
        code = _vertical_crs_of_datum(int(m.group(1)))
        return None if code is None else _ref_of_code(code)
    m = re.search(r"\(DTED (\w+)\)", label)
    if m and m.group(1).upper() in _DTED:
        return _ref_of_code(_DTED[m.group(1).upper()])
    if re.search(r"\(SRTM\)|\begm96\b", label, re.IGNORECASE):
        return TARGET
    if re.search(r"\begm2008\b|\begm08\b", label, re.IGNORECASE):
        return _ref_of_code(3855)
    return None


def _vertical_crs_of_datum(datum: int) -> int | None:
    """The EPSG vertical CRS in metres on vertical datum ``datum`` (PROJ's database)."""
    import pyproj.datadir

    db = Path(pyproj.datadir.get_data_dir()) / "proj.db"
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as con:
        rows = con.execute(
            "SELECT code FROM vertical_crs WHERE auth_name = 'EPSG' AND datum_auth_name = "
            "'EPSG' AND datum_code = ? AND deprecated = 0 AND coordinate_system_code = '6499'"
            " ORDER BY CAST(code AS INTEGER)", (str(datum),)).fetchall()
    return int(rows[0][0]) if rows else None


def _source_crs(dem: Dem | ProjectedDem, ref: VerticalRef) -> Any:
    from pyproj import CRS
    from pyproj.crs import CompoundCRS

    horizontal = dem.crs if isinstance(dem, ProjectedDem) else CRS.from_epsg(4326)
    if ref.ellipsoid:
        if isinstance(dem, ProjectedDem):
            return horizontal.to_3d()  # the ellipsoid of the grid's own datum
        return CRS.from_epsg(ref.code or _ELLIPSOID_3D)
    assert ref.code is not None
    return CompoundCRS(f"{horizontal.name} + {ref.name}", [horizontal, _crs(ref.code)])


def _group(dem: Dem | ProjectedDem, source: Any) -> Any:
    from pyproj import CRS
    from pyproj.transformer import AreaOfInterest, TransformerGroup

    b = dem.bounds
    area = AreaOfInterest(west_lon_degree=b.west, south_lat_degree=b.south,
                          east_lon_degree=b.east, north_lat_degree=b.north)
    with warnings.catch_warnings():  # pyproj warns of a missing grid: we refuse, naming it
        warnings.simplefilter("ignore", UserWarning)
        return TransformerGroup(source, CRS.from_user_input(_TARGET_COMPOUND), always_xy=True,
                                allow_ballpark=False, area_of_interest=area)


def missing_grids(group: Any) -> list[str]:
    """Short names of the grids the best (first) unavailable operation needs."""
    if not group.unavailable_operations:
        return []
    return [g.short_name for g in group.unavailable_operations[0].grids if not g.available]


def _install_hint(grids: list[str]) -> str:
    import pyproj.datadir

    sync = " and ".join(f"`projsync --file {g}`" for g in grids)
    return (f"install with {sync} (or the proj-data package, e.g. apt install proj-data, or "
            f"copy the file into {pyproj.datadir.get_user_data_dir()} or a folder named by "
            "PROJ_DATA); nothing is downloaded at run time")


def _transformer(dem: Dem | ProjectedDem, ref: VerticalRef, field: str | None) -> Any:
    import pyproj.network

    was_on = pyproj.network.is_network_enabled()
    pyproj.network.set_network_enabled(False)  # never a download at run time
    try:
        group = _group(dem, _source_crs(dem, ref))
    finally:
        pyproj.network.set_network_enabled(was_on)
    what = f"converting {ref.name} to EGM96 height (ArduPilot's AMSL)"
    if not group.best_available or not group.transformers:
        grids = missing_grids(group)
        if grids:
            named = (f"grid {grids[0]}, which is" if len(grids) == 1 else
                     f"grids {', '.join(grids)}, which are")
            raise InputError(f"{what} needs the PROJ {named} not installed: "
                             f"{_install_hint(grids)}", path=dem.source or None, field=field)
        b = dem.bounds
        raise InputError(f"{what}: PROJ knows no transformation for this DEM's area "
                         f"(lat {b.south:.4f}..{b.north:.4f}, lon {b.west:.4f}..{b.east:.4f})",
                         path=dem.source or None, field=field)
    return group.transformers[0]


def _post_xy(dem: Dem | ProjectedDem, rows: np.ndarray, cols: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
    """Post positions in the source CRS's horizontal axes (x east / lon, y north / lat)."""
    if isinstance(dem, ProjectedDem):
        return dem.x0 + cols * dem.dx, dem.y0 - rows * dem.dy
    return dem.lon0 + cols * dem.dlon, dem.lat0 - rows * dem.dlat


def _converted(dem: Dem | ProjectedDem, ref: VerticalRef, transformer: Any) -> np.ndarray:
    """Every known post's height in EGM96 metres (NODATA stays NaN)."""
    unit = 1.0
    if not ref.ellipsoid and ref.code is not None:  # heights are metres; PROJ wants its unit
        unit = float(_crs(ref.code).axis_info[0].unit_conversion_factor)
    out = np.array(dem.heights, dtype=np.float64)
    flat = out.reshape(-1)
    known = np.flatnonzero(np.isfinite(flat))
    cols_n = dem.shape[1]
    for start in range(0, known.size, _CHUNK):
        idx = known[start:start + _CHUNK]
        x, y = _post_xy(dem, (idx // cols_n).astype(np.float64), (idx % cols_n).astype(float))
        _, _, z = transformer.transform(x, y, flat[idx] / unit, errcheck=False)
        z = np.asarray(z, dtype=np.float64)
        bad = ~np.isfinite(z)
        if bad.any():
            r, c = divmod(int(idx[int(np.argmax(bad))]), cols_n)
            lat, lon = dem.post_lat_lon(r, c)
            raise InputError(f"PROJ cannot convert {ref.name} to EGM96 height at post ({r}, "
                             f"{c}) ({float(lat):.6f}, {float(lon):.6f}): outside the area of "
                             f"its grid ({transformer.description})", path=dem.source or None)
        flat[idx] = z
    return out


def to_amsl(dem: D, requested: VerticalRef | None = None) -> D:
    """``dem`` with heights in EGM96 metres (ArduPilot's AMSL), relabelled to say so.

    The file's own statement wins; ``requested`` (``[terrain] vertical``) says what the
    heights are when the file does not. A DEM stating none and given none is returned as it
    is (its label says EGM96 is assumed; ``dem.datum_warning`` says so on every plan).
    EGM96 heights (and a generic "MSL height") are not converted. A file on EGM2008 or
    EGM84 is converted when PROJ has both geoids' grids, else kept and relabelled "taken as
    EGM96 height (grid ... not installed)", which ``dem.datum_warning`` repeats on every plan;
    any other datum without its grids is refused.

    Raises
    ------
    InputError
        If the request contradicts the file (naming both), the file's datum is not an EPSG
        vertical CRS PROJ knows, a grid the conversion needs is not installed (naming it
        and how to install it), or a post lies outside the grid.
    """
    field = "terrain.vertical"
    try:
        stated = stated_vertical(dem.vertical_datum)
    except ValueError as err:
        raise InputError(f"the DEM's vertical datum {dem.vertical_datum!r}: {err}",
                         path=dem.source or None) from None
    if stated is not None and requested is not None and not stated.same_datum(requested):
        raise InputError(f"the DEM says its heights are {stated.name}, [terrain] vertical "
                         f"says {requested.name}; remove the key or correct it",
                         path=dem.source or None, field=field)
    ref = stated or requested
    if ref is None:
        return dem
    if stated is None and requested is not None:
        label = f"{ref.name} (per [terrain] vertical; the file states {dem.vertical_datum!r})"
    else:
        label = dem.vertical_datum
    if ref.is_target:
        return dem if label == dem.vertical_datum else replace(dem, vertical_datum=label)
    try:
        transformer = _transformer(dem, ref, field if stated is None else None)
    except InputError as err:
        if stated is None or ref.code not in _OTHER_GEOIDS or "not installed" not in str(err):
            raise
        # A file on another global geoid model (Copernicus: EGM2008) without the grids to
        # convert it: its heights are mean-sea-level heights too, kept, and said so on every
        # plan (``geoid_warning``): never silently.
        grids = err.message.split("needs the PROJ ", 1)[1].split(", which", 1)[0]
        return replace(dem, vertical_datum=f"{label}, taken as EGM96 height ({grids} to "
                                           f"convert it not installed)")
    heights = _converted(dem, ref, transformer)
    heights = _converted(dem, ref, transformer)
    return replace(dem, heights=heights,
                   vertical_datum=f"{TARGET.name}, converted from {label} by PROJ "
                                  f"({transformer.description})")
