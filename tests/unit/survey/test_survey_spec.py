"""The [survey] table: defaults, and one line naming the key for each bad input."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from gcs_planner.errors import InputError
from gcs_planner.survey.plan import plan_survey
from gcs_planner.survey.spec import parse_survey
from gcs_planner.terrain.dem import Dem

CAMERA = {"sensor_w_mm": 13.2, "sensor_h_mm": 8.8, "focal_mm": 8.8, "image_w_px": 5472,
          "image_h_px": 3648}
SQUARE = [[45.0, 6.0], [45.0, 6.01], [45.007, 6.01], [45.007, 6.0]]


def table(**changes: Any) -> dict[str, Any]:
    base: dict[str, Any] = {"polygon": SQUARE, "agl_m": 80, "camera": dict(CAMERA)}
    base.update(changes)
    return {k: v for k, v in base.items() if v is not None}


def test_defaults() -> None:
    spec = parse_survey(table())
    assert spec.angle_deg is None
    assert (spec.overlaps.front_pct, spec.overlaps.side_pct) == (75.0, 65.0)
    assert (spec.agl_tolerance_m, spec.turnaround_m) == (5.0, 20.0)
    assert spec.height_m() == 80.0


def test_gsd_sets_the_height() -> None:
    spec = parse_survey(table(agl_m=None, gsd_cm=2.5))
    assert spec.height_m() == pytest.approx(2.5 * 5472 * 8.8 / (100 * 13.2))


@pytest.mark.parametrize(("changes", "field"), [
    ({"front_overlap_pct": 96}, "survey.front_overlap_pct"),
    ({"side_overlap_pct": -1}, "survey.side_overlap_pct"),
    ({"agl_m": 0}, "survey.agl_m"),
    ({"gsd_cm": 2.0}, "survey.agl_m"),  # both
    ({"angle_deg": "north"}, "survey.angle_deg"),
    ({"spacing": 3}, "survey.spacing"),
    ({"camera": {**CAMERA, "image_w_px": 5472.5}}, "survey.camera.image_w_px"),
    ({"camera": {**CAMERA, "zoom": 2}}, "survey.camera.zoom"),
    ({"polygon": [[45.0, 6.0], [45.0, 6.01]]}, "survey.polygon"),
    ({"polygon": [[45.0, 6.0], [95.0, 6.01], [45.1, 6.0]]}, "survey.polygon"),
    ({"corridor": [[45.0, 6.0], [45.01, 6.0]]}, "survey"),  # both polygon and corridor
    ({"polygon": None, "corridor": [[45.0, 6.0], [45.01, 6.0]]}, "survey.width_m"),
    ({"width_m": 50}, "survey.width_m"),
])
def test_bad_keys_name_the_key(changes: dict[str, Any], field: str) -> None:
    with pytest.raises(InputError) as err:
        parse_survey(table(**changes))
    assert err.value.field == field
    assert "\n" not in str(err.value)


def _flat(height: float = 500.0) -> Dem:
    return Dem(np.full((400, 400), height), lat0=45.1, lon0=5.95, dlat=1 / 3600, dlon=1 / 3600)


def test_self_intersecting_polygon_is_refused() -> None:
    bow_tie = [[45.0, 6.0], [45.007, 6.01], [45.0, 6.01], [45.007, 6.0]]
    with pytest.raises(InputError) as err:
        plan_survey(parse_survey(table(polygon=bow_tie)), _flat())
    assert err.value.field == "survey.polygon"


def test_a_band_below_the_clearance_is_refused() -> None:
    spec = parse_survey(table(agl_m=32, agl_tolerance_m=5))
    with pytest.raises(InputError) as err:
        plan_survey(spec, _flat(), clearance_m=30)
    assert err.value.field == "survey.agl_m"
    assert "27" in str(err.value)
