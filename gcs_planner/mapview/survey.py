"""A survey on the map page: its area, the camera-on stretch of each line, every photo and
its footprint on the ground, and the survey's figures (``survey_data``), with the panel
under the map that states them (``survey_panel``).

The footprints are the rectangles the coverage proof unions (``survey.coverage.footprints``:
each at its photo's own height above our DEM, turned along its line), so the page draws
what was proven. They go to the page as flat corner lists the script draws as one SVG
path, not one Leaflet layer each: a 1 km2 survey takes about a thousand photos. The
figures are those ``plan --json`` gives in its ``survey`` block, unrounded.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely

from gcs_planner.app.serialize.plan import survey_figures
from gcs_planner.survey.coverage import footprints
from gcs_planner.survey.plan import SurveyPlan

__all__ = ["survey_data", "survey_panel"]

DIGITS = 7  # degrees: about a centimetre, as the page's other coordinates


def _rounded(latlon: np.ndarray) -> list[list[float]]:
    return [[float(a), float(b)] for a, b in np.round(latlon, DIGITS)]


def _rings(survey: SurveyPlan) -> list[list[list[float]]]:
    """The area's outline and holes, [lat, lon] each (a corridor's area too)."""
    area = survey.area
    rings = [area.exterior, *area.interiors]
    return [_rounded(survey.origin.latlon(np.asarray(r.coords, dtype=np.float64)[:-1]))
            for r in rings]


def survey_data(survey: SurveyPlan) -> dict[str, Any]:
    """The page's ``survey`` block: ``area`` (rings of [lat, lon]), ``kind`` (polygon or
    corridor), ``lines`` (each line's camera-on stretch of the held path, [lat, lon] from
    the camera-on waypoint to the camera-off one), ``photos`` (``lat``, ``lon``, ``agl``,
    ``line`` per photo), ``footprints`` (per photo its four corners, flat: lat0, lon0, ...
    lat3, lon3) and ``figures`` (``survey_figures``)."""
    points = survey.path.points
    lines = [_rounded(points[on:off + 1, :2])
             for on, off in zip(survey.camera_on, survey.camera_off, strict=True)]
    photos = survey.photos
    where = survey.origin.latlon(photos.xy) if len(photos.xy) else np.empty((0, 2))
    shapes = footprints(photos, survey.spec.camera)
    if shapes:
        corners = shapely.get_coordinates(shapely.get_exterior_ring(shapes))
        corners = corners.reshape(len(shapes), 5, 2)[:, :4].reshape(-1, 2)  # ring closes
        flat = np.round(survey.origin.latlon(corners), DIGITS).reshape(len(shapes), 8)
    else:
        flat = np.empty((0, 8))
    return {
        "kind": "polygon" if survey.angle_deg is not None else "corridor",
        "area": _rings(survey),
        "lines": lines,
        "photos": {"lat": np.round(where[:, 0], DIGITS).tolist(),
                   "lon": np.round(where[:, 1], DIGITS).tolist(),
                   "agl": np.round(photos.agl_m, 2).tolist(),
                   "line": photos.line.tolist()},
        "footprints": flat.tolist(),
        "figures": survey_figures(survey),
    }


def _figure(ident: str, value: float | None, digits: int, unit: str = "") -> str:
    """A figure as the page writes it, the exact one in ``data-value`` (empty: none)."""
    exact = "" if value is None else repr(value)
    text = "-" if value is None else f"{value:.{digits}f}"
    return f"<b id='{ident}' data-value='{exact}'>{text}</b>{unit}"


def survey_panel(figures: dict[str, Any]) -> str:
    """The survey's figures under the map (ids ``survey-FIELD``; ``data-value`` exact)."""
    gsd = figures["gsd_cm"]
    parts = [
        f"<span>{_figure('survey-lines', figures['lines'], 0)} lines, "
        f"{_figure('survey-photos', figures['photos'], 0)} photos</span>",
        f"<span>spacing {_figure('survey-spacing', figures['spacing_m'], 1, ' m')}, "
        f"trigger every {_figure('survey-trigger', figures['trigger_distance_m'], 1, ' m')}"
        "</span>",
        f"<span>{figures['agl_m']:g} \u00b1 {figures['agl_tolerance_m']:g} m above the ground"
        "</span>",
        f"<span>GSD {_figure('survey-gsd-min', gsd['min'], 2)} / "
        f"{_figure('survey-gsd-median', gsd['median'], 2)} / "
        f"{_figure('survey-gsd-max', gsd['max'], 2, ' cm/px')} (min/median/max)</span>",
        f"<span>uncovered {_figure('survey-uncovered', figures['uncovered_m2'], 2, ' m2')}"
        f" of {figures['area_m2'] / 1e4:.1f} ha</span>",
        f"<span>least overlap front "
        f"{_figure('survey-front-overlap', figures['least_front_overlap_pct'], 1, ' %')}, "
        f"side {_figure('survey-side-overlap', figures['least_side_overlap_pct'], 1, ' %')}"
        "</span>",
    ]
    return f"<div id='survey'><span class='what'>survey</span>{''.join(parts)}</div>"
