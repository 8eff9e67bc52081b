"""Shared sample missions and helpers for the mission tests (not a test module)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from gcs_planner.mission import BuildOptions, Finish, Firmware, Home, Mission, build_mission
from gcs_planner.mission.items import MissionItem

HOME = Home.from_deg(46.518, 6.566, 412.0)
NODES = np.array([
    [46.5180000, 6.5660000, 450.0],
    [46.5191234, 6.5674567, 470.25],
    [46.5203333, 6.5689111, 480.5],
    [46.5215123, 6.5701234, 455.12],
])


def sample_mission(firmware: Firmware = Firmware.ARDUPILOT, finish: Finish = Finish.LAND,
                   **options: object) -> Mission:
    """A built mission over the NOTES example area."""
    opts = BuildOptions(firmware=firmware, finish=finish, cruise_speed_m_s=8.5, **options)
    return build_mission(NODES, HOME, opts)


def assert_items_equal(a: MissionItem, b: MissionItem, *, nan_as_zero: bool = False) -> None:
    """Every field equal; lat/lon exact ints, z to 1e-6 m, params exact (NaN == NaN)."""
    for name in ("seq", "frame", "command", "current", "autocontinue", "x", "y",
                 "mission_type"):
        assert getattr(a, name) == getattr(b, name), (name, a, b)
    assert abs(a.z - b.z) <= 1e-6, (a, b)
    for pa, pb in zip(a.params, b.params, strict=True):
        if nan_as_zero and math.isnan(pa):
            pa = 0.0
        assert (math.isnan(pa) and math.isnan(pb)) or abs(pa - pb) <= 1e-8, (a, b)


def assert_missions_equal(a: Mission, b: Mission, *, nan_as_zero: bool = False,
                          header: bool = True) -> None:
    """Items, home and firmware equal (speeds and vehicle type too when ``header``)."""
    assert len(a.items) == len(b.items)
    for ia, ib in zip(a.items, b.items, strict=True):
        assert_items_equal(ia, ib, nan_as_zero=nan_as_zero)
    assert (a.home is None) == (b.home is None)
    if a.home is not None:
        assert (a.home.lat_e7, a.home.lon_e7) == (b.home.lat_e7, b.home.lon_e7)
        assert abs(a.home.alt_amsl_m - b.home.alt_amsl_m) <= 1e-6
    assert a.firmware == b.firmware
    if header:
        assert (a.vehicle_type, a.cruise_speed_m_s, a.hover_speed_m_s) == (
            b.vehicle_type, b.cruise_speed_m_s, b.hover_speed_m_s)


class FlatGround:
    """Ground at a fixed height, NaN north of ``void_north_of``; records one-point lookups."""

    def __init__(self, height_m: float, void_north_of: float = 90.0) -> None:
        self.height_m, self.void_north_of = height_m, void_north_of
        self.point_queries: list[tuple[float, float]] = []

    def height(self, lat, lon):
        lat = np.asarray(lat, dtype=float)
        return np.where(lat > self.void_north_of, np.nan, self.height_m + 0.0 * lat)

    def height_at(self, lat: float, lon: float) -> float:
        self.point_queries.append((lat, lon))
        return math.nan if lat > self.void_north_of else self.height_m


RIDGE_LON = 6.53
RIDGE_HOME = Home.from_deg(46.50, 6.50, 400.0)


def ridge_heights() -> np.ndarray:
    """SRTM3 posts of cell N46E006: flat 400 m with a north-south ridge (650 m) at 6.53 E."""
    side = 1201
    lon = 6.0 + np.arange(side) / (side - 1)
    ridge = 250.0 * np.exp(-0.5 * ((lon - RIDGE_LON) / 0.002) ** 2)
    return np.tile(400.0 + ridge, (side, 1))


def ridge_dem():
    """The ridge cell as a terrain ``Dem`` (rows north to south)."""
    from gcs_planner.terrain.dem import Dem

    return Dem(ridge_heights(), lat0=47.0, lon0=6.0, dlat=1 / 1200, dlon=1 / 1200)


def write_ridge_hgt(folder: Path) -> Path:
    """Write the ridge cell as ``N46E006.hgt`` in ``folder``."""
    from gcs_planner.terrain.srtm import write_hgt

    return write_hgt(ridge_heights(), folder, 46, 6)


def ridge_mission(alt_amsl_m: float = 500.0) -> Mission:
    """West to east across the ridge: both waypoints 100 m above the flat ground."""
    nodes = np.array([[46.50, 6.50, alt_amsl_m], [46.50, 6.56, alt_amsl_m]])
    return build_mission(nodes, RIDGE_HOME, BuildOptions(takeoff_alt_m=100.0,
                                                          finish=Finish.RTL))
