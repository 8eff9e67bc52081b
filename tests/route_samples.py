"""Generated DEMs and requests shared by the route-planning tests."""


import numpy as np

from gcs_planner.planning.limits import LIMIT_RANGES, Limits
from gcs_planner.planning.route import Endpoint, RouteRequest
from gcs_planner.terrain.dem import Dem

STEP = 1.0 / 1200.0  # 3 arc-seconds, ~91 m at 10 N
LAT0, LON0 = 10.05, 20.0  # north-west post
RIDGE_LON = 20.05


def ridge_dem(height_m: float = 400.0, voids: tuple[tuple[slice, slice], ...] = ()) -> Dem:
    """A 0.1 x 0.1 degree tile: 100 m plain with a north-south ridge at 20.05 E."""
    lat = LAT0 - STEP * np.arange(121)
    lon = LON0 + STEP * np.arange(121)
    glon, glat = np.meshgrid(lon, lat)
    ridge = height_m * np.exp(-(((glon - RIDGE_LON) / 0.006) ** 2))
    bump = 40.0 * np.sin(glat * 300.0) * np.cos(glon * 250.0)
    heights = 100.0 + ridge + bump
    for rows, cols in voids:
        heights[rows, cols] = np.nan
    return Dem(heights, LAT0, LON0, STEP, STEP, source="ridge.npz")


def ridge_request(dem: Dem | None = None, **options) -> RouteRequest:
    """A ~3.3 km eastbound route over the ridge, 50 m above ground at both ends; ``options``
    are RouteRequest's and Limits' fields."""
    limits = Limits(**{k: options.pop(k) for k in list(options) if k in LIMIT_RANGES})
    return RouteRequest(Endpoint(10.0, 20.035), Endpoint(10.0, 20.065), dem or ridge_dem(),
                        limits, **options)
