"""GeoTIFF GeoKeys (OGC 19-008r4) to a pyproj CRS: EPSG codes, user-defined projections from
their parameters (as libgeotiff's geo_normalize.c reads them), or GDAL's/ESRI's WKT. The keys
themselves are read by ``geokey_directory``.

pyproj is imported only by the functions that build a CRS, so reading a geographic
(EPSG:4326) GeoTIFF never loads it.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any

from gcs_planner.errors import InputError
from gcs_planner.terrain.geokey_directory import (
    MODEL_PROJECTED,
    USER_DEFINED,
    GeoKeys,
    key_name,
    model_type,
    parse_geokeys,
    wkt_in_tags,
)

# with the CRS, the directory's names that geotiff.py reads through this module
__all__ = ["projected_crs", "vertical_datum", "vertical_unit_m",
           "MODEL_PROJECTED", "model_type", "parse_geokeys", "wkt_in_tags"]

# Parameter keys, in libgeotiff's order of fallbacks (GTIFFetchProjParms).
_LAT, _LON = (3081, 3085, 3089), (3080, 3084, 3088)  # natural, false, centre origin
_LAT_FO, _LON_FO = (3085, 3081, 3089), (3084, 3080, 3088)  # false origin first (LCC 2SP)
_LAT_C, _LON_C = (3089, 3081, 3085), (3088, 3080, 3084)  # centre first
_K, _K_C = (3092, 3093), (3093, 3092)  # scale at natural origin / at centre
_SP1, _SP2, _AZIMUTH, _GAMMA = (3078,), (3079,), (3094,), (3096,)
_POLE_LON = (3095, 3080, 3084, 3088)
_FE, _FN = (3082, 3090, 3086), (3083, 3091, 3087)
_Param = tuple[str, tuple[int, ...]]
# ProjCoordTransGeoKey -> PROJ operator and its parameters (angles; "k*" are scales).
_METHODS: dict[int, tuple[str, tuple[_Param, ...]]] = {
    1: ("tmerc", (("lat_0", _LAT), ("lon_0", _LON), ("k_0", _K))),
    3: ("omerc +no_uoff", (("lat_0", _LAT_C), ("lonc", _LON_C), ("alpha", _AZIMUTH),
                           ("gamma", _GAMMA), ("k_0", _K_C))),
    8: ("lcc", (("lat_1", _SP1), ("lat_2", _SP2), ("lat_0", _LAT_FO), ("lon_0", _LON_FO))),
    9: ("lcc", (("lat_1", _LAT), ("lat_0", _LAT), ("lon_0", _LON), ("k_0", _K))),
    10: ("laea", (("lat_0", _LAT_C), ("lon_0", _LON_C))),
    11: ("aea", (("lat_1", _SP1), ("lat_2", _SP2), ("lat_0", _LAT), ("lon_0", _LON))),
    12: ("aeqd", (("lat_0", _LAT_C), ("lon_0", _LON_C))),
    13: ("eqdc", (("lat_1", _SP1), ("lat_2", _SP2), ("lat_0", _LAT), ("lon_0", _LON))),
    14: ("stere", (("lat_0", _LAT), ("lon_0", _LON), ("k_0", _K))),
    16: ("sterea", (("lat_0", _LAT), ("lon_0", _LON), ("k_0", _K))),
    17: ("eqc", (("lat_ts", _SP1), ("lat_0", _LAT), ("lon_0", _LON))),
    18: ("cass", (("lat_0", _LAT), ("lon_0", _LON))),
    19: ("gnom", (("lat_0", _LAT_C), ("lon_0", _LON_C))),
    20: ("mill", (("lon_0", _LON),)),
    21: ("ortho", (("lat_0", _LAT_C), ("lon_0", _LON_C))),
    22: ("poly", (("lat_0", _LAT), ("lon_0", _LON))),
    23: ("robin", (("lon_0", _LON),)),
    24: ("sinu", (("lon_0", _LON),)),
    25: ("vandg", (("lon_0", _LON),)),
    26: ("nzmg", (("lat_0", _LAT), ("lon_0", _LON))),
    28: ("cea", (("lat_ts", _SP1), ("lon_0", _LON))),
    9815: ("omerc", (("lat_0", _LAT_C), ("lonc", _LON_C), ("alpha", _AZIMUTH),
                     ("gamma", _GAMMA), ("k_0", _K_C))),
}
# Angular units (EPSG UOM code) in degrees; 9110 (sexagesimal DDD.MMSSsss) is converted apart.
_DEGREES = {9101: 180.0 / math.pi, 9102: 1.0, 9103: 1 / 60, 9104: 1 / 3600, 9105: 0.9,
            9106: 0.9, 9109: 180e-6 / math.pi, 9122: 1.0}
_SEXAGESIMAL = 9110


def _value_name(key: int, value: int) -> str:
    from tifffile import TIFF

    codes = TIFF.GEO_CODES.get(key)
    try:
        return f"{value} ({codes(value).name})" if codes is not None else str(value)
    except ValueError:
        return str(value)


def _crs_from_wkt(found: tuple[str, str], path: Path) -> Any:
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    text, where = found
    try:
        crs = CRS.from_wkt(text)
    except CRSError as err:
        first = str(err).splitlines()[0] if str(err) else "not understood"
        raise InputError(f"{where} is not WKT that PROJ reads: {first[:160]}",
                         path=path) from None
    horizontal = crs.sub_crs_list[0] if crs.is_compound else crs
    if not horizontal.is_projected:
        raise InputError(f"{where} is {horizontal.name}, not a projected CRS", path=path)
    return horizontal


def _epsg(code: int, key: int, keys: GeoKeys) -> Any:
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        return CRS.from_epsg(code)
    except CRSError:
        raise keys.error(f"{key_name(key)} = {code}: not an EPSG code in PROJ's database "
                         "(user-defined CRSs use 32767 with their parameters)") from None


def _degrees_per_unit(keys: GeoKeys, key: int) -> float | None:
    """Degrees per unit of the angular-units key ``key`` (None: sexagesimal DDD.MMSSsss)."""
    code = keys.code(key)
    if code is None and key == 2060:  # azimuths default to the angular units
        return _degrees_per_unit(keys, 2054)
    if code is None:
        return 1.0
    if code == _SEXAGESIMAL:
        return None
    if code == USER_DEFINED:
        size = keys.number(2055)
        if size is None or not size > 0:
            raise keys.error(f"{key_name(key)} is user-defined (32767) without "
                             f"{key_name(2055)} (radians per unit)")
        return math.degrees(size)
    if code not in _DEGREES:
        raise keys.error(f"{key_name(key)} = {code}: not an angular unit this reader knows "
                         f"(EPSG {', '.join(str(c) for c in sorted(_DEGREES))}, 9110)")
    return _DEGREES[code]


def _angle(value: float, per_unit: float | None) -> float:
    if per_unit is not None:
        return value * per_unit
    sign, text = (-1.0 if value < 0 else 1.0), f"{abs(value):.7f}"  # DDD.MMSSsss
    whole, frac = text.split(".")
    return sign * (int(whole) + int(frac[:2]) / 60 + float(frac[2:4] + "." + frac[4:]) / 3600)


@functools.lru_cache(maxsize=1)
def _linear_units() -> dict[int, tuple[str, float]]:
    from pyproj.database import get_units_map

    units = get_units_map(auth_name="EPSG", category="linear").values()
    return {int(u.code): (u.name, float(u.conv_factor)) for u in units if u.code.isdigit()}


def linear_unit(keys: GeoKeys, key: int, size_key: int) -> tuple[int | None, str, float]:
    """(EPSG code or None, name, metres per unit) of a linear-units key; metres when absent."""
    code = keys.code(key)
    if code is None:
        return 9001, "metre", 1.0
    if code == USER_DEFINED:
        size = keys.number(size_key)
        if size is None or not size > 0:
            raise keys.error(f"{key_name(key)} is user-defined (32767) without "
                             f"{key_name(size_key)} (metres per unit)")
        return None, f"unit of {size:g} m", size
    if code not in _linear_units():
        raise keys.error(f"{key_name(key)} = {code}: not an EPSG linear unit")
    return (code, *_linear_units()[code])


def _geodetic_crs(keys: GeoKeys) -> Any:
    """The geographic CRS under a user-defined projection: EPSG code, datum or ellipsoid."""
    from pyproj.crs import Datum, GeographicCRS
    from pyproj.crs.datum import CustomDatum, CustomEllipsoid, Ellipsoid, PrimeMeridian
    from pyproj.exceptions import CRSError

    code = keys.code(2048)
    if code is not None and code != USER_DEFINED:
        crs = _epsg(code, 2048, keys)
        if not crs.is_geographic:
            raise keys.error(f"{key_name(2048)} = {code} is {crs.name}, not a geographic CRS")
        return crs
    name = keys.text(2049) or "user-defined geographic CRS"
    try:
        datum_code = keys.code(2050)
        if datum_code is not None and datum_code != USER_DEFINED:
            return GeographicCRS(name=name, datum=Datum.from_epsg(datum_code))
        ellipsoid = _ellipsoid(keys, Ellipsoid, CustomEllipsoid)
        pm_code, pm_lon = keys.code(2051), keys.number(2061)
        meridian: Any = "Greenwich"
        if pm_code is not None and pm_code != USER_DEFINED:
            meridian = PrimeMeridian.from_epsg(pm_code)
        elif pm_lon is not None:
            meridian = PrimeMeridian.from_json_dict(
                {"name": "user-defined", "longitude": _angle(pm_lon, _degrees_per_unit(keys,
                                                                                      2054))})
        datum = CustomDatum(name=keys.text(2049) or "user-defined datum", ellipsoid=ellipsoid,
                            prime_meridian=meridian)
        return GeographicCRS(name=name, datum=datum)
    except CRSError as err:
        raise keys.error(f"geographic GeoKeys not understood by PROJ: {err}") from None


def _ellipsoid(keys: GeoKeys, ellipsoid: Any, custom: Any) -> Any:
    code = keys.code(2056)
    if code is not None and code != USER_DEFINED:
        return ellipsoid.from_epsg(code)
    a = keys.number(2057)
    if a is None:
        raise keys.error(f"{key_name(2048)} is user-defined or missing, and neither "
                         f"{key_name(2050)}, {key_name(2056)} nor {key_name(2057)} says which "
                         "datum or ellipsoid")
    unit = linear_unit(keys, 2052, 2053)[2]
    b, rf = keys.number(2058), keys.number(2059)
    if rf is not None and rf > 0:
        return custom(semi_major_axis=a * unit, inverse_flattening=rf)
    if b is None:  # a sphere, unless a key says otherwise
        b = a
    return custom(semi_major_axis=a * unit, semi_minor_axis=b * unit)


def _proj_string(keys: GeoKeys, unit_m: float) -> str:
    """'+proj=... +x_0=... +y_0=...' of ProjCoordTransGeoKey and its parameter keys."""
    ct = keys.code(3075)
    if ct is None or ct == USER_DEFINED:
        raise keys.error("no ProjectedCSTypeGeoKey (3072), ProjectionGeoKey (3074) or "
                         f"ProjCoordTransGeoKey (3075) says which projection (found "
                         f"{_value_name(3075, ct) if ct is not None else 'none of them'})")
    angle, azimuth = _degrees_per_unit(keys, 2054), _degrees_per_unit(keys, 2060)
    if ct == 7:  # Mercator: a standard parallel makes it variant B
        params: tuple[_Param, ...] = ((("lat_ts", _SP1), ("lon_0", _LON)) if 3078 in keys.values
                                      else (("lon_0", _LON), ("k_0", _K)))
        proj = "merc"
    elif ct == 15:
        proj, params = _polar_stereographic(keys, angle)
    elif ct in _METHODS:
        proj, params = _METHODS[ct]
    else:
        raise keys.error(f"{key_name(3075)} = {_value_name(3075, ct)}: a projection method "
                         "this reader does not support")
    values: dict[str, float] = {}
    for name, chain in params:
        found = keys.first(chain)
        if name.startswith("k"):
            values[name] = 1.0 if found is None else found[1]
        elif name == "gamma" and found is None:
            values[name] = values["alpha"]  # the rectified grid angle defaults to the azimuth
        else:
            per_unit = azimuth if name == "alpha" else angle
            values[name] = 0.0 if found is None else _angle(found[1], per_unit)
    fe, fn = keys.first(_FE), keys.first(_FN)
    values["x_0"] = 0.0 if fe is None else fe[1] * unit_m  # PROJ's false origin is in metres
    values["y_0"] = 0.0 if fn is None else fn[1] * unit_m
    return f"+proj={proj} " + " ".join(f"+{k}={v!r}" for k, v in values.items())


def _polar_stereographic(keys: GeoKeys, angle: float | None) -> tuple[str, tuple[_Param, ...]]:
    """Variant A at a pole with a scale, else variant B with a latitude of true scale (as
    GDAL's SetPS reads the keys)."""
    found = keys.first(_LAT)
    lat = 90.0 if found is None else _angle(found[1], angle)
    pole = "+lat_0=90" if lat > 0 else "+lat_0=-90"
    if abs(lat) == 90.0:
        return f"stere {pole}", (("lon_0", _POLE_LON), ("k_0", _K))
    return f"stere {pole}", (("lat_ts", _LAT), ("lon_0", _POLE_LON))


def _cartesian_cs(code: int | None, name: str, metres: float) -> dict[str, Any]:
    unit: Any = ("metre" if code == 9001 else
                 {"type": "LinearUnit", "name": name, "conversion_factor": metres,
                  **({"id": {"authority": "EPSG", "code": code}} if code else {})})
    return {"subtype": "Cartesian", "axis": [
        {"name": "Easting", "abbreviation": "E", "direction": "east", "unit": unit},
        {"name": "Northing", "abbreviation": "N", "direction": "north", "unit": unit}]}


def _from_parameters(keys: GeoKeys) -> Any:
    """A projected CRS built from ProjectionGeoKey or ProjCoordTransGeoKey and its parameters,
    on the geographic CRS the keys name, in ProjLinearUnits."""
    from pyproj import CRS
    from pyproj.crs import CoordinateOperation
    from pyproj.exceptions import CRSError

    geodetic = _geodetic_crs(keys)
    code, unit_name, unit_m = linear_unit(keys, 3076, 3077)
    operation = keys.code(3074)
    try:
        if operation is not None and operation != USER_DEFINED:
            conversion = CoordinateOperation.from_epsg(operation).to_json_dict()
        else:
            text = _proj_string(keys, unit_m)
            operator = CRS.from_proj4(f"{text} +ellps=WGS84 +type=crs").coordinate_operation
            conversion = {} if operator is None else operator.to_json_dict()
    except CRSError as err:
        what = (f"{key_name(3074)} = {operation}" if operation not in (None, USER_DEFINED)
                else f"{key_name(3075)} = {_value_name(3075, keys.code(3075) or 0)}")
        raise keys.error(f"{what}: PROJ cannot build the projection: "
                         f"{str(err).splitlines()[0][:160]}") from None
    name = keys.text(3073) or keys.text(1026) or (
        f"user-defined {conversion.get('method', {}).get('name', 'projection')} on "
        f"{geodetic.name}")
    return CRS.from_json_dict({
        "$schema": "https://proj.org/schemas/v0.7/projjson.schema.json",
        "type": "ProjectedCRS", "name": name, "base_crs": geodetic.to_json_dict(),
        "conversion": conversion, "coordinate_system": _cartesian_cs(code, unit_name, unit_m),
    })


def _check_usable(crs: Any, keys: GeoKeys, source: str) -> None:
    """PROJ refuses some parameter values only when asked to transform (a scale of 0)."""
    from pyproj import Transformer
    from pyproj.exceptions import ProjError

    try:
        Transformer.from_crs(crs.geodetic_crs, crs, always_xy=True)
    except ProjError as err:
        reason = str(err).split("(Internal Proj Error: ")[-1].rstrip(")")
        raise keys.error(f"{crs.name}: PROJ cannot use the projection from {source}: "
                         f"{reason[:160]}") from None


def projected_crs(keys: GeoKeys, wkt: tuple[str, str] | None = None) -> Any:
    """The horizontal ``pyproj.CRS`` of a projected GeoTIFF.

    ProjectedCSTypeGeoKey's EPSG code wins; a user-defined (32767) or missing one is taken
    from GDAL's/ESRI's WKT when the file has it, else built from the GeoKeys: ProjectionGeoKey
    (an EPSG conversion) or ProjCoordTransGeoKey with its parameters, the geographic, datum
    and ellipsoid keys, and ProjLinearUnits (metres when absent; false easting and northing
    are in these units, angles in GeogAngularUnits, as the spec says).

    Raises
    ------
    InputError
        Naming the GeoKey (name and number) and value that was not understood.
    """
    code = keys.code(3072)
    if code is not None and code not in (0, USER_DEFINED):
        crs = _epsg(code, 3072, keys)
        if not crs.is_projected:
            raise keys.error(f"{key_name(3072)} = {code} is {crs.name}, not a projected CRS")
    elif wkt is not None:
        crs = _crs_from_wkt(wkt, keys.path)
    else:
        crs = _from_parameters(keys)
    _check_usable(crs, keys, source="the file's EPSG code" if code not in (None, 0, USER_DEFINED)
                  else wkt[1] if wkt is not None else "the projection GeoKeys")
    directions = [axis.direction for axis in crs.axis_info[:2]]
    if "west" in directions:  # south-oriented grids; polar ones say north/south, and are fine
        raise keys.error(f"{crs.name} has axes pointing {' and '.join(directions)}; only grids "
                         "with x east and y north are supported (reproject it)")
    return crs


def vertical_unit_m(keys: GeoKeys) -> float | None:
    """Metres per height unit from VerticalUnitsGeoKey (4099); None when not stated."""
    if keys.code(4099) is None:
        return None
    return linear_unit(keys, 4099, 0)[2]


def vertical_datum(keys: GeoKeys, wkt: tuple[str, str] | None = None) -> str:
    """What the heights are measured from: VerticalCSTypeGeoKey (4096), VerticalDatumGeoKey
    (4098), VerticalCitationGeoKey (4097) or a compound WKT's vertical CRS, else
    'unknown (assumed EGM96 AMSL)'."""
    from pyproj import CRS
    from pyproj.crs import Datum
    from pyproj.exceptions import CRSError

    code, datum, citation = keys.code(4096), keys.code(4098), keys.text(4097)
    try:
        if code is not None and code not in (0, USER_DEFINED):
            return f"{CRS.from_epsg(code).name} (EPSG:{code})"
        if datum is not None and datum not in (0, USER_DEFINED):
            return f"{Datum.from_epsg(datum).name} (VerticalDatumGeoKey {datum})"
    except CRSError:
        raise keys.error(f"{key_name(4096 if code not in (None, 0, USER_DEFINED) else 4098)}"
                         f" = {code if code not in (None, 0, USER_DEFINED) else datum}: "
                         "not an EPSG vertical code in PROJ's database") from None
    if citation:
        return f"{citation} (VerticalCitationGeoKey)"
    if wkt is not None:
        try:
            crs = CRS.from_wkt(wkt[0])
        except CRSError:
            crs = None
        if crs is not None and crs.is_compound and len(crs.sub_crs_list) > 1:
            vertical = crs.sub_crs_list[1]
            code_v = vertical.to_epsg(min_confidence=100)
            return f"{vertical.name} (EPSG:{code_v})" if code_v else f"{vertical.name} (WKT)"
    return "unknown (assumed EGM96 AMSL)"
