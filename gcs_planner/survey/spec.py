"""A request's ``[survey]`` table: what to photograph, from how high, with which camera.

Bad keys are refused in one line naming the key (``survey.front_overlap_pct``); a polygon
that crosses itself is refused naming ``survey.polygon``. ``angle_deg = "auto"`` (the
default) picks the bearing with the fewest lines (``lines.best_angle``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from gcs_planner.errors import InputError
from gcs_planner.survey.camera import Camera, Overlaps

__all__ = ["SurveySpec", "parse_survey", "SURVEY_KEYS"]

SURVEY_KEYS = ("polygon", "corridor", "width_m", "agl_m", "gsd_cm", "camera",
               "front_overlap_pct", "side_overlap_pct", "angle_deg", "agl_tolerance_m",
               "turnaround_m")
_CAMERA_KEYS = ("sensor_w_mm", "sensor_h_mm", "focal_mm", "image_w_px", "image_h_px",
                "landscape")


@dataclass(frozen=True, slots=True)
class SurveySpec:
    """An area (``polygon``) or a corridor (``corridor`` polyline, ``width_m`` wide) of
    (lat, lon) vertices, photographed at ``agl_m`` (or the height ``gsd_cm`` needs)."""

    camera: Camera
    overlaps: Overlaps
    polygon: tuple[tuple[float, float], ...] = ()
    corridor: tuple[tuple[float, float], ...] = ()
    width_m: float | None = None
    agl_m: float | None = None
    gsd_cm: float | None = None
    angle_deg: float | None = None  # None: auto
    agl_tolerance_m: float = 5.0
    turnaround_m: float = 20.0

    def height_m(self) -> float:
        """The height above ground flown: ``agl_m``, else what ``gsd_cm`` needs."""
        if self.agl_m is not None:
            return self.agl_m
        assert self.gsd_cm is not None
        return self.camera.agl_for_gsd(self.gsd_cm)


def _number(table: dict[str, Any], key: str, *, low: float = 0.0, high: float = math.inf,
            default: float | None = None, strict_low: bool = True) -> float | None:
    value = table.get(key, default)
    if value is None:
        return None
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if ok and (value > low if strict_low else value >= low) and value <= high:
        return float(value)
    bound = f"{'>' if strict_low else '>='} {low:g}" + ("" if high == math.inf else
                                                         f" and <= {high:g}")
    raise InputError(f"must be a number {bound}, got {value!r}", field=f"survey.{key}")


def _vertices(value: Any, key: str, least: int) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, list) or len(value) < least:
        raise InputError(f"must be a list of at least {least} [lat, lon] pairs",
                         field=f"survey.{key}")
    out = []
    for i, pair in enumerate(value):
        if (not isinstance(pair, list) or len(pair) != 2
                or not all(isinstance(v, int | float) and not isinstance(v, bool)
                           and math.isfinite(v) for v in pair)
                or not (-90 <= pair[0] <= 90 and -180 <= pair[1] <= 180)):
            raise InputError(f"vertex {i} must be [lat, lon] in degrees, got {pair!r}",
                             field=f"survey.{key}")
        out.append((float(pair[0]), float(pair[1])))
    if len(out) > least - 1 and out[0] == out[-1] and key == "polygon":
        out.pop()  # a closed ring: the last vertex repeats the first
        if len(out) < least:
            raise InputError(f"needs at least {least} distinct vertices", field="survey.polygon")
    return tuple(out)


def _camera(value: Any) -> Camera:
    if not isinstance(value, dict):
        raise InputError("must be a table { sensor_w_mm, sensor_h_mm, focal_mm, image_w_px, "
                         "image_h_px }", field="survey.camera")
    for key in value:
        if key not in _CAMERA_KEYS:
            raise InputError(f"unknown key (expected one of {', '.join(_CAMERA_KEYS)})",
                             field=f"survey.camera.{key}")
    args: dict[str, Any] = {}
    for key in _CAMERA_KEYS[:5]:
        if key not in value:
            raise InputError("missing", field=f"survey.camera.{key}")
        v = value[key]
        whole = key.endswith("_px")
        if (isinstance(v, bool) or not isinstance(v, int | float) or not v > 0
                or (whole and not float(v).is_integer()) or not math.isfinite(v)):
            kind = "a whole number of pixels" if whole else "a number"
            raise InputError(f"must be {kind} > 0, got {v!r}", field=f"survey.camera.{key}")
        args[key] = int(v) if whole else float(v)
    landscape = value.get("landscape", True)
    if not isinstance(landscape, bool):
        raise InputError("must be true or false", field="survey.camera.landscape")
    return Camera(**args, landscape=landscape)


def parse_survey(table: Any) -> SurveySpec:
    """The ``[survey]`` table as a checked ``SurveySpec`` (InputError naming the key)."""
    if not isinstance(table, dict):
        raise InputError("must be a table", field="survey")
    for key in table:
        if key not in SURVEY_KEYS:
            raise InputError(f"unknown key (expected one of {', '.join(SURVEY_KEYS)})",
                             field=f"survey.{key}")
    has_polygon, has_corridor = "polygon" in table, "corridor" in table
    if has_polygon == has_corridor:
        raise InputError("give one of polygon or corridor", field="survey")
    polygon = _vertices(table["polygon"], "polygon", 3) if has_polygon else ()
    corridor = _vertices(table["corridor"], "corridor", 2) if has_corridor else ()
    width = _number(table, "width_m")
    if has_corridor and width is None:
        raise InputError("a corridor needs its width", field="survey.width_m")
    if has_polygon and width is not None:
        raise InputError("is for a corridor, not a polygon", field="survey.width_m")
    if ("agl_m" in table) == ("gsd_cm" in table):
        raise InputError("give one of agl_m or gsd_cm", field="survey.agl_m")
    angle_value = table.get("angle_deg", "auto")
    if angle_value == "auto":
        angle = None
    else:
        angle = _number(table, "angle_deg", low=0.0, high=360.0, strict_low=False)
        if angle is None:
            raise InputError('must be "auto" or a bearing in degrees', field="survey.angle_deg")
    overlaps = Overlaps(
        front_pct=_number(table, "front_overlap_pct", high=95.0, default=75.0,
                          strict_low=False) or 0.0,
        side_pct=_number(table, "side_overlap_pct", high=95.0, default=65.0,
                         strict_low=False) or 0.0)
    return SurveySpec(
        camera=_camera(table.get("camera")), overlaps=overlaps, polygon=polygon,
        corridor=corridor, width_m=width, agl_m=_number(table, "agl_m"),
        gsd_cm=_number(table, "gsd_cm"), angle_deg=angle,
        agl_tolerance_m=_number(table, "agl_tolerance_m", default=5.0) or 5.0,
        turnaround_m=_number(table, "turnaround_m", default=20.0, strict_low=False) or 0.0)
