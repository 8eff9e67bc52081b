"""The embedded default DEM: deterministic synthetic mountains, so planning works offline.

The tile is made, not measured: fractal (spectral fBm plus a ridged term, numpy only, fixed
seed) mountains cut by a meandering valley, on a 1 arc-second lattice of 901 x 901 posts
covering 46.00..46.25 N, 30.00..29.75 W. That spot is open North Atlantic on purpose: the
relief is fictional, and no one should mistake it for real ground under a real vehicle.
Regenerate the committed file with ``python -m gcs_planner.terrain.default_tile`` (see
``terrain/README.md``).
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gcs_planner.terrain.dem import Dem, local_radii_m
from gcs_planner.terrain.geotiff import read_geotiff, write_geotiff

__all__ = [
    "DEFAULT_TILE_NAME", "DEFAULT_TILE_PATH", "SEED", "build_default_dem", "default_dem",
    "write_default_tile",
]

FloatArray = NDArray[np.float64]

SEED = 20260313
DEFAULT_TILE_NAME = "default_N46W030.tif"
DEFAULT_TILE_PATH = Path(__file__).resolve().parents[2] / "terrain" / DEFAULT_TILE_NAME
"""Where the committed tile lives in a source checkout (absent in an installed wheel)."""

_NORTH, _WEST, _POSTS = 46.25, -30.0, 901  # 0.25 degree at 1 arc-second
_STEP = 1.0 / 3600.0
_VERTICAL_EPSG = 5773  # labelled EGM96 like SRTM, so it mixes with .hgt tiles without surprise


def _spacing_m() -> tuple[float, float]:
    """(north, east) post spacing in metres at the tile's centre latitude."""
    meridian, parallel = local_radii_m(_NORTH - 0.5 * (_POSTS - 1) * _STEP)
    return meridian * math.radians(_STEP), parallel * math.radians(_STEP)


def _local_km() -> tuple[FloatArray, FloatArray]:
    """East and north offsets (km) of every post from the tile centre, rows north to south."""
    north_m, east_m = _spacing_m()
    k = np.arange(_POSTS) - 0.5 * (_POSTS - 1)
    return np.meshgrid(k * east_m / 1000.0, -k * north_m / 1000.0)


def _fractal_surface(size: int, beta: float, aspect: float,
                     rng: np.random.Generator) -> FloatArray:
    """Periodic fractional-Brownian surface, (size, size), zero mean, unit std.

    Spectral synthesis: Gaussian coefficients with power ``f**-beta``; beta 3.4..3.8 gives
    slopes like a 1" alpine DEM (median ~20 deg). ``aspect`` = north/east post spacing, so
    the relief is isotropic in metres although the posts are not.
    """
    fy = np.fft.fftfreq(size)[:, None]
    fx = np.fft.rfftfreq(size)[None, :]
    f = np.hypot(fx * aspect, fy)
    f[0, 0] = np.inf  # no mean term
    amplitude = f ** (-beta / 2.0)
    coeff = amplitude * (rng.standard_normal(f.shape) + 1j * rng.standard_normal(f.shape))
    z = np.fft.irfft2(coeff, s=(size, size))
    return (z - z.mean()) / z.std()


def _relief(aspect: float, rng: np.random.Generator) -> FloatArray:
    """Mountains in [0, 1]: fBm, sharpened crests (ridged term) and flattened lowlands."""
    big = 1024  # synthesise larger than the tile and crop, so the FFT's wrap-around is unseen
    base = _fractal_surface(big, 3.8, aspect, rng)
    ridged = 1.0 - np.abs(_fractal_surface(big, 3.4, aspect, rng))  # crests where it crosses 0
    z = base + 0.35 * ridged
    z = z[:_POSTS, :_POSTS]
    z = (z - z.min()) / (z.max() - z.min())
    return z**1.7  # erosion-like: broad valley floors, steep summits


def _valley(x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(floor height m, walls factor 0..1) of a river valley meandering west to east."""
    axis = 1.5 * np.sin(2 * np.pi * x / 9.0) + 0.6 * np.sin(2 * np.pi * x / 3.7 + 1.0)
    walls = 1.0 - np.exp(-((np.abs(y - axis) / 2.2) ** 2))
    floor = 320.0 + 9.0 * (x - x.min())  # the river falls ~9 m/km towards the west
    return floor, walls


def build_default_dem() -> Dem:
    """The default tile's heights (whole metres, 300..~2300 m AMSL) and georeference.

    Deterministic: a fixed seed, numpy's PCG64 ``standard_normal`` stream and its FFT; the
    heights are rounded to metres, so last-bit FFT differences cannot change them in practice.
    """
    rng = np.random.default_rng(SEED)
    x, y = _local_km()
    floor, walls = _valley(x, y)
    north_m, east_m = _spacing_m()
    heights = floor + walls * (150.0 + 2100.0 * _relief(north_m / east_m, rng))
    return Dem(np.rint(heights), lat0=_NORTH, lon0=_WEST, dlat=_STEP, dlon=_STEP,
               source=f"synthetic default tile (gcs_planner.terrain.default_tile, seed {SEED})",
               resolution='1" synthetic', vertical_datum="EGM96 geoid (EPSG:5773)")


def write_default_tile(path: str | os.PathLike[str] = DEFAULT_TILE_PATH) -> Path:
    """Write the default tile as a Deflate GeoTIFF (PixelIsArea); returns the path."""
    return write_geotiff(build_default_dem(), path, vertical_epsg=_VERTICAL_EPSG)


def default_dem() -> Dem:
    """The committed default tile if this is a source checkout, else the same tile rebuilt."""
    if DEFAULT_TILE_PATH.is_file():
        dem = read_geotiff(DEFAULT_TILE_PATH)
        assert isinstance(dem, Dem)  # the tile is EPSG:4326
        return dem
    return build_default_dem()


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m gcs_planner.terrain.default_tile [OUT]``: (re)write the tile."""
    args = list(sys.argv[1:] if argv is None else argv)
    write_default_tile(args[0] if args else DEFAULT_TILE_PATH)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
