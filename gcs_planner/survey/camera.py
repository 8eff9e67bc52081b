"""A survey camera's ground sample distance, image footprint, line spacing and trigger
distance, by the formulas QGroundControl's ``CameraCalc`` uses, so a survey planned here
spaces its lines and photos as QGC's does for the same camera and overlaps.

With the image's long side across the track (QGC's landscape orientation)::

    gsd_cm      = 100 * sensor_w_mm * agl_m / (image_w_px * focal_mm)
    footprint_side_m  = image_w_px * gsd_cm / 100   (= sensor_w_mm * agl_m / focal_mm)
    footprint_front_m = image_h_px * gsd_cm / 100
    spacing_m   = footprint_side_m  * (1 - side_overlap_pct / 100)
    trigger_m   = footprint_front_m * (1 - front_overlap_pct / 100)

QGC takes the GSD from the sensor's width for both axes (square pixels); so do we.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Camera", "Overlaps"]


@dataclass(frozen=True, slots=True)
class Camera:
    """A frame camera pointing straight down; ``landscape``: the image's width across the
    track (QGC's default)."""

    sensor_w_mm: float
    sensor_h_mm: float
    focal_mm: float
    image_w_px: int
    image_h_px: int
    landscape: bool = True

    def __post_init__(self) -> None:
        for name in ("sensor_w_mm", "sensor_h_mm", "focal_mm", "image_w_px", "image_h_px"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and value > 0):
                raise ValueError(f"{name} must be a number > 0, got {value!r}")

    def gsd_cm(self, agl_m: float) -> float:
        """Ground sample distance at ``agl_m`` above flat ground, cm per pixel."""
        return 100.0 * self.sensor_w_mm * agl_m / (self.image_w_px * self.focal_mm)

    def agl_for_gsd(self, gsd_cm: float) -> float:
        """The height above ground that gives ``gsd_cm``."""
        return gsd_cm * self.image_w_px * self.focal_mm / (100.0 * self.sensor_w_mm)

    def footprint_m(self, agl_m: float) -> tuple[float, float]:
        """(across the track, along it) size of one image on flat ground at ``agl_m``."""
        gsd_m = self.gsd_cm(agl_m) / 100.0
        wide, tall = self.image_w_px * gsd_m, self.image_h_px * gsd_m
        return (wide, tall) if self.landscape else (tall, wide)


@dataclass(frozen=True, slots=True)
class Overlaps:
    """Front (along the track) and side (between lines) overlap, percent in [0, 95]."""

    front_pct: float
    side_pct: float

    def __post_init__(self) -> None:
        for name in ("front_pct", "side_pct"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0.0 <= value <= 95.0):
                raise ValueError(f"{name} must be in 0..95 %, got {value!r}")

    def spacing_m(self, camera: Camera, agl_m: float) -> float:
        """Distance between survey lines."""
        return camera.footprint_m(agl_m)[0] * (1.0 - self.side_pct / 100.0)

    def trigger_m(self, camera: Camera, agl_m: float) -> float:
        """Distance flown between photos (DO_SET_CAM_TRIGG_DIST's param 1)."""
        return camera.footprint_m(agl_m)[1] * (1.0 - self.front_pct / 100.0)
