"""Camera footprints, spacing and trigger distance against QGroundControl's CameraCalc
figures, worked out by hand for a Sony RX100-class camera (13.2 x 8.8 mm, 8.8 mm lens,
5472 x 3648 px) at 80 m."""

from __future__ import annotations

import math

import pytest

from gcs_planner.survey.camera import Camera, Overlaps

RX100 = Camera(sensor_w_mm=13.2, sensor_h_mm=8.8, focal_mm=8.8, image_w_px=5472,
               image_h_px=3648)


def test_gsd_and_footprint_follow_qgc_formulas() -> None:
    # QGC: gsd = sensorW * dist * 100 / (imageW * focal); side = imageW * gsd / 100
    gsd = 13.2 * 80 * 100 / (5472 * 8.8)
    assert RX100.gsd_cm(80) == pytest.approx(gsd, rel=1e-12)
    assert gsd == pytest.approx(2.193, abs=1e-3)
    across, along = RX100.footprint_m(80)
    assert across == pytest.approx(120.0, rel=1e-12)  # 13.2 / 8.8 * 80
    assert along == pytest.approx(3648 * gsd / 100, rel=1e-12)
    assert RX100.agl_for_gsd(gsd) == pytest.approx(80.0, rel=1e-12)


def test_portrait_swaps_the_axes() -> None:
    portrait = Camera(13.2, 8.8, 8.8, 5472, 3648, landscape=False)
    assert portrait.footprint_m(80) == pytest.approx(RX100.footprint_m(80)[::-1])


def test_spacing_and_trigger_distance() -> None:
    overlaps = Overlaps(front_pct=75, side_pct=65)
    assert overlaps.spacing_m(RX100, 80) == pytest.approx(120.0 * 0.35)
    assert overlaps.trigger_m(RX100, 80) == pytest.approx(RX100.footprint_m(80)[1] * 0.25)


@pytest.mark.parametrize("bad", [-1, 96, math.nan])
def test_overlaps_outside_0_to_95_are_refused(bad: float) -> None:
    with pytest.raises(ValueError, match="0..95"):
        Overlaps(front_pct=bad, side_pct=50)
