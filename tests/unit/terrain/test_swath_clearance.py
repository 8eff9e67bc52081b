"""The exact swath clearance against segment_clearance, dense brute force and known spikes.

The brute force samples the swath's rectangle (in the local flat frame at the leg's start,
built here from ``local_radii_m`` independently of the module) on a dense grid, edges
included: no sample may lie below the exact minimum, and the sampled minimum lies within the
sampler's own discretization error above it (G * half the grid diagonal, G bounding how fast
the clearance changes per metre).
"""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.terrain.clearance import SwathClearance, segment_clearance, swath_clearance
from gcs_planner.terrain.dem import Dem, TileSet, local_radii_m
from gcs_planner.terrain.npz import read_npz, write_npz

DENSE = 400
ROUND_OFF_M = 1e-6


def _frame(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Metres per degree (north, east), along-track and across-track unit (east, north)
    and the horizontal length of leg a -> b, in the flat frame at a."""
    k = np.radians(np.array(local_radii_m(float(a[0]))))
    en = np.array([(b[1] - a[1]) * k[1], (b[0] - a[0]) * k[0]])
    length = float(np.hypot(*en))
    u = en / length
    return k, u, np.array([-u[1], u[0]]), length


def _to_lat_lon(a, k, u, v, s, w):
    east = s * u[0] + w * v[0]
    north = s * u[1] + w * v[1]
    return a[0] + north / k[0], a[1] + east / k[1]


def _dense(a, b, terrain, half, extend):
    """Sampled minimum clearance over the swath, and the sample spacing (ds, dw) in metres."""
    k, u, v, length = _frame(a, b)
    s = np.linspace(-extend, length + extend, DENSE)
    w = np.linspace(-half, half, DENSE)
    ss, ww = np.meshgrid(s, w, indexing="ij")
    lat, lon = _to_lat_lon(a, k, u, v, ss, ww)
    z = a[2] + (b[2] - a[2]) * np.clip(ss / length, 0.0, 1.0)
    clear = z - terrain.height(lat, lon)
    return float(np.min(clear)), np.hypot(s[1] - s[0], w[1] - w[0])


def _gradient_bound(dems) -> float:
    """Bound of |grad ground|, metres per metre, over the tiles."""
    bound = 0.0
    for dem in dems:
        north, east = dem.spacing_m
        h = dem.heights
        gx = np.max(np.abs(np.diff(h, axis=1))) / east
        gy = np.max(np.abs(np.diff(h, axis=0))) / north
        bound = max(bound, float(np.hypot(gx, gy)) * 1.001)
    return bound


def _random_dem(rng, tmp_path, relief_m=80.0) -> Dem:
    h = 500.0 + rng.uniform(0.0, relief_m, (16, 18))
    dem = Dem(h, lat0=45.01, lon0=7.0, dlat=0.0003, dlon=0.0004)
    return read_npz(write_npz(dem, tmp_path / "random.npz"))


def _legs_inside(rng, dem, n, margin_deg=0.0012):
    b = dem.bounds
    lat = rng.uniform(b.south + margin_deg, b.north - margin_deg, (n, 2))
    lon = rng.uniform(b.west + margin_deg, b.east - margin_deg, (n, 2))
    alt = rng.uniform(520.0, 700.0, (n, 2))
    return (np.column_stack([lat[:, 0], lon[:, 0], alt[:, 0]]),
            np.column_stack([lat[:, 1], lon[:, 1], alt[:, 1]]))



def _assert_brute_force(a, b, terrain, dems, half, extend):
    """The exact swath minimum is no higher than any dense sample of the swath, and no lower
    than the dense minimum less what the sampling step can miss (climb and ground slope)."""
    got = swath_clearance(a, b, terrain, half_width_m=half, extend_m=extend)
    assert not got.unknown.any()
    grad = _gradient_bound(dems)
    for i in range(len(a)):
        low, step = _dense(a[i], b[i], terrain, half[i], extend[i])
        _, _, _, length = _frame(a[i], b[i])
        slack = (abs(b[i, 2] - a[i, 2]) / length + grad) * 0.5 * step
        assert got.min_clearance_m[i] <= low + ROUND_OFF_M
        assert low - got.min_clearance_m[i] <= slack + ROUND_OFF_M
    return got


def test_zero_width_is_exactly_segment_clearance(tmp_path):
    rng = np.random.default_rng(1)
    dem = _random_dem(rng, tmp_path)
    a, b = _legs_inside(rng, dem, 30, margin_deg=-0.0005)  # some legs leave the DEM
    b[3, :2] = a[3, :2]  # a vertical leg
    swath = swath_clearance(a, b, dem, half_width_m=0.0)
    seg = segment_clearance(a, b, dem)
    assert isinstance(swath, SwathClearance)
    assert seg.unknown.any() and not seg.unknown.all()
    for name in ("min_clearance_m", "min_lat", "min_lon", "ground_m", "unknown"):
        np.testing.assert_array_equal(getattr(swath, name), getattr(seg, name), err_msg=name)


@pytest.mark.parametrize("seed", range(3))
def test_exact_minimum_against_dense_sampling(seed, tmp_path):
    rng = np.random.default_rng(10 + seed)
    dem = _random_dem(rng, tmp_path)
    a, b = _legs_inside(rng, dem, 4)
    half = rng.uniform(5.0, 45.0, 4)
    extend = np.array([0.0, 30.0, 0.0, 15.0])
    got = _assert_brute_force(a, b, dem, [dem], half, extend)
    for i in range(len(a)):  # the reported place reproduces the reported minimum
        assert got.ground_m[i] == pytest.approx(dem.height_at(got.min_lat[i], got.min_lon[i]),
                                                abs=1e-6)


def test_vertical_leg_is_a_square_at_its_lower_altitude(tmp_path):
    rng = np.random.default_rng(5)
    dem = _random_dem(rng, tmp_path)
    c = dem.bounds
    p = np.array([[0.5 * (c.south + c.north), 0.5 * (c.west + c.east), 650.0]])
    q = p + [0.0, 0.0, 40.0]
    got = swath_clearance(p, q, dem, half_width_m=30.0).min_clearance_m[0]
    k = np.radians(np.array(local_radii_m(float(p[0, 0]))))
    x = np.linspace(-30.0, 30.0, DENSE)
    north, east = np.meshgrid(x, x, indexing="ij")
    low = float(np.min(650.0 - dem.height(p[0, 0] + north / k[0], p[0, 1] + east / k[1])))
    assert got <= low + ROUND_OFF_M
    assert low - got <= _gradient_bound([dem]) * 0.5 * np.hypot(x[1] - x[0], x[1] - x[0])


@pytest.mark.parametrize(("offset_m", "inside"), [(-1.0, True), (1.0, False)])
def test_a_spike_just_inside_the_swath_sets_the_minimum(offset_m, inside):
    # flat 500 m ground with one 600 m post; an east-going leg at 700 m whose axis lies
    # W - 1 (inside) or W + 1 (outside) metres south of the spike
    half = 40.0
    h = np.full((20, 20), 500.0)
    h[8, 10] = 600.0
    dem = Dem(h, lat0=45.01, lon0=7.0, dlat=0.0003, dlon=0.0004)
    spike_lat, spike_lon = dem.post_lat_lon(8, 10)
    lat = float(spike_lat)
    for _ in range(3):  # the frame's metres per degree are those at the leg's own latitude
        lat = float(spike_lat) - (half + offset_m) / np.radians(local_radii_m(lat)[0])
    a = [(lat, float(spike_lon) - 0.002, 700.0)]
    b = [(lat, float(spike_lon) + 0.002, 700.0)]
    got = swath_clearance(a, b, dem, half_width_m=half)
    assert not got.unknown[0]
    if inside:
        assert got.min_clearance_m[0] == pytest.approx(100.0, abs=1e-9)
        assert (got.min_lat[0], got.min_lon[0]) == (spike_lat, spike_lon)
        assert got.ground_m[0] == 600.0
    else:  # the edge 1 m short of the spike: its cell's slope, 100 m per row spacing
        north_spacing = dem.dlat * np.radians(local_radii_m(lat)[0])
        assert got.min_clearance_m[0] == pytest.approx(100.0 + 100.0 / north_spacing,
                                                       abs=1e-6)


def test_a_swath_leaving_the_dem_or_over_a_void_is_unknown():
    h = np.full((20, 20), 500.0)
    dem = Dem(h, lat0=45.01, lon0=7.0, dlat=0.0003, dlon=0.0004)
    south = dem.bounds.south
    a = [(south + 0.0002, 7.001, 700.0)]  # ~22 m north of the southern posts
    b = [(south + 0.0002, 7.006, 700.0)]
    narrow = swath_clearance(a, b, dem, half_width_m=10.0)
    wide = swath_clearance(a, b, dem, half_width_m=40.0)
    assert not narrow.unknown[0] and narrow.min_clearance_m[0] == pytest.approx(200.0)
    assert wide.unknown[0] and wide.min_clearance_m[0] == pytest.approx(200.0)  # known part
    # a void post strictly inside the swath, far from all four edges
    h[9, 9] = np.nan
    holed = Dem(h, lat0=45.01, lon0=7.0, dlat=0.0003, dlon=0.0004)
    lat, lon = holed.post_lat_lon(9, 9)
    got = swath_clearance([(float(lat), float(lon) - 0.003, 700.0)],
                          [(float(lat), float(lon) + 0.003, 700.0)], holed,
                          half_width_m=80.0)
    assert got.unknown[0]
    assert not segment_clearance([(float(lat) + 0.0006, float(lon) - 0.003, 700.0)],
                                 [(float(lat) + 0.0006, float(lon) + 0.003, 700.0)],
                                 holed).unknown[0]


def test_a_swath_across_a_tile_seam_matches_dense_sampling():
    # two tiles that disagree along their shared edge (46 N), each owning its own side
    rng = np.random.default_rng(7)
    south = Dem(rng.uniform(500.0, 600.0, (21, 21)), lat0=46.0, lon0=7.0, dlat=0.0003,
                dlon=0.0004, source="S")
    north = Dem(rng.uniform(500.0, 600.0, (21, 21)), lat0=46.006, lon0=7.0, dlat=0.0003,
                dlon=0.0004, source="N")
    tiles = TileSet((south, north))
    a = np.array([[45.997, 7.002, 620.0], [46.0015, 7.0025, 650.0], [45.996, 7.006, 640.0]])
    b = np.array([[46.003, 7.006, 660.0], [45.9985, 7.0055, 610.0], [46.004, 7.0062, 600.0]])
    half, extend = np.array([40.0, 25.0, 30.0]), np.array([0.0, 20.0, 10.0])
    _assert_brute_force(a, b, tiles, [south, north], half, extend)


def test_widths_must_be_finite_and_not_negative():
    dem = Dem(np.full((4, 4), 500.0), lat0=45.01, lon0=7.0, dlat=0.0003, dlon=0.0004)
    a, b = [(45.0095, 7.0005, 600.0)], [(45.0095, 7.0010, 600.0)]
    for bad in ({"half_width_m": -1.0}, {"half_width_m": np.nan},
                {"half_width_m": 1.0, "extend_m": -0.5}, {"half_width_m": [1.0, 2.0]}):
        with pytest.raises(ValueError):
            swath_clearance(a, b, dem, **bad)
