"""The exact clearance proof over projected DEMs, against an independent exact-bilinear checker.

The checker here shares no code with the proof: its own pyproj transformer, its own bilinear
surface of the posts in the grid's (x, y), and the leg sampled every 1 cm of its lat/lon line
(then re-sampled 100 times finer around every sample that could hold the true minimum), so
its minimum is the true one within 0.1 mm x slope. The proof must agree within its stated
bound ``G * CHORD_TOLERANCE_M`` and never claim more clearance than the checker finds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import CRS, Transformer

from gcs_planner.terrain.clearance import leg_clearance, segment_clearance, swath_clearance
from gcs_planner.terrain.clearance.projected import CHORD_TOLERANCE_M, chords
from gcs_planner.terrain.dem import local_radii_m
from gcs_planner.terrain.projected import ProjectedDem
from gcs_planner.terrain.terrain_follow import FollowedLegs

LCC_US_FT = ("+proj=lcc +lat_1=33 +lat_2=45 +lat_0=39 +lon_0=-96 +x_0=0 +y_0=0 +ellps=GRS80 "
             "+units=us-ft +no_defs")
# (CRS, centre lat, lon): off the central meridian / projection centre, where legs bow most
GRIDS = {
    "utm33n": ("EPSG:32633", 47.2, 17.4),
    "utm56s": ("EPSG:32756", -33.9, 151.7),
    "laea": ("EPSG:3035", 61.0, 27.0),
    "lcc_user": (LCC_US_FT, 40.5, -79.0),
}
STEP_M = 0.01  # the checker's sampling along a leg


def rough_dem(crs: str, lat: float, lon: float, *, posts: int = 241, spacing_m: float = 25.0,
              seed: int = 7) -> ProjectedDem:
    """A rough synthetic surface (hills plus post-scale noise, slopes up to ~1) centred on
    (lat, lon), ``spacing_m`` grid metres between posts, in ``crs``'s own axis units."""
    rng = np.random.default_rng(seed)
    i = np.arange(posts, dtype=float)
    hills = 80.0 * np.sin(i[:, None] / 17.0) * np.cos(i[None, :] / 23.0)
    h = 400.0 + hills + rng.normal(0.0, 8.0, (posts, posts))
    c = CRS.from_user_input(crs)
    unit = c.axis_info[0].unit_conversion_factor
    x, y = Transformer.from_crs(c.geodetic_crs, c, always_xy=True).transform(lon, lat)
    d = spacing_m / unit
    half = 0.5 * (posts - 1) * d
    return ProjectedDem(h, x - half, y + half, d, d, crs, source="synthetic")


def slope_bound(dem: ProjectedDem) -> float:
    """The checker's own G: steepest bilinear slope, grid metres per grid metre (per cell,
    the gradient lies in the box of its edge differences)."""
    h, unit = dem.heights, dem.crs.axis_info[0].unit_conversion_factor
    gx = np.abs(h[:, 1:] - h[:, :-1]) / (dem.dx * unit)
    gy = np.abs(h[1:, :] - h[:-1, :]) / (dem.dy * unit)
    return float(np.nanmax(np.hypot(np.maximum(gx[1:], gx[:-1]), np.maximum(gy[:, 1:],
                                                                            gy[:, :-1]))))


class Checker:
    """Independent truth: the leg's lat/lon line mapped point by point, bilinear on posts."""

    def __init__(self, dem: ProjectedDem) -> None:
        crs = CRS.from_user_input(dem.crs.to_wkt())
        self.to_xy = Transformer.from_crs(crs.geodetic_crs, crs, always_xy=True)
        self.dem = dem

    def ground(self, lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
        x, y = self.to_xy.transform(lon, lat)
        d = self.dem
        fc, fr = (np.asarray(x) - d.x0) / d.dx, (d.y0 - np.asarray(y)) / d.dy
        rows, cols = d.heights.shape
        r0 = np.clip(np.floor(fr), 0, rows - 2).astype(int)
        c0 = np.clip(np.floor(fc), 0, cols - 2).astype(int)
        u, v = fr - r0, fc - c0
        h = d.heights
        g = ((1 - u) * (1 - v) * h[r0, c0] + (1 - u) * v * h[r0, c0 + 1]
             + u * (1 - v) * h[r0 + 1, c0] + u * v * h[r0 + 1, c0 + 1])
        outside = (fr < -1e-4) | (fr > rows - 1 + 1e-4) | (fc < -1e-4) | (fc > cols - 1 + 1e-4)
        return np.where(outside, np.nan, g)

    def clearance(self, a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
        p = a[None, :] + t[:, None] * (b - a)[None, :]
        return p[:, 2] - self.ground(p[:, 0], p[:, 1])

    def minimum(self, a: np.ndarray, b: np.ndarray, length_m: float, slope: float
                ) -> tuple[float, float]:
        """(min clearance, max clearance) of leg a -> b, within 0.1 mm x slope of the truth."""
        n = int(math.ceil(length_m / STEP_M)) + 1
        t = np.linspace(0.0, 1.0, n)
        c = self.clearance(a, b, t)
        # the true minimum lies within one step of a sample no more than a step's rise above
        # the sampled minimum: sample those neighbourhoods 100 times finer
        rise = (slope * 1.01 + abs(b[2] - a[2]) / length_m) * STEP_M
        near = np.flatnonzero(c <= c.min() + rise)
        fine = (t[near][:, None] + np.linspace(-1.0, 1.0, 201)[None, :] / (n - 1)).ravel()
        fine = np.clip(fine, 0.0, 1.0)
        return float(min(c.min(), self.clearance(a, b, fine).min())), float(c.max())


def legs_over(dem: ProjectedDem) -> tuple[np.ndarray, np.ndarray]:
    """Three long legs across the grid (diagonal, east-west, north-south), climbing."""
    rows, cols = dem.shape
    r = np.array([[8.0, rows - 9.0], [rows / 2 + 0.37, rows / 2 - 3.1], [5.5, rows - 6.2]])
    c = np.array([[7.0, cols - 8.0], [4.2, cols - 5.0], [cols / 2 + 0.3, cols / 2 - 2.7]])
    la, lo = dem.post_lat_lon(r, c)
    a = np.column_stack([la[:, 0], lo[:, 0], [520.0, 500.0, 470.0]])
    b = np.column_stack([la[:, 1], lo[:, 1], [560.0, 505.0, 430.0]])
    return a, b


@pytest.fixture(scope="module", params=sorted(GRIDS))
def grid(request: pytest.FixtureRequest) -> ProjectedDem:
    return rough_dem(*GRIDS[request.param])


def test_chords_stay_within_the_stated_tolerance_of_the_true_curve(grid: ProjectedDem) -> None:
    a, b = legs_over(grid)
    ch = chords(grid, a, b)
    assert np.all(np.bincount(ch.leg) >= 4)  # the legs really bow: one chord would not do
    metres = np.array(grid.spacing_m)
    for k in range(ch.leg.size):
        t = np.linspace(ch.t0[k], ch.t1[k], 401)
        i = ch.leg[k]
        r, c = grid.grid_index(a[i, 0] + t * (b[i, 0] - a[i, 0]), a[i, 1] + t * (b[i, 1] - a[i, 1]))
        s = (t - ch.t0[k]) / (ch.t1[k] - ch.t0[k])
        lin = ch.p0[k][None, :] + s[:, None] * (ch.p1[k] - ch.p0[k])[None, :]
        off = (np.column_stack([r, c]) - lin) * metres
        assert np.hypot(off[:, 0], off[:, 1]).max() <= CHORD_TOLERANCE_M


def test_proof_agrees_with_the_independent_checker_within_its_bound(grid: ProjectedDem) -> None:
    a, b = legs_over(grid)
    proof = segment_clearance(a, b, grid)
    checker = Checker(grid)
    slope = slope_bound(grid)
    bound = slope * CHORD_TOLERANCE_M
    checker_err = (slope * 1.01 + 0.05) * STEP_M / 100  # its finest step's rise
    assert 0.5 < slope < 5.0 and not proof.unknown.any()
    for i in range(a.shape[0]):
        low, high = checker.minimum(a[i], b[i], float(proof.horizontal_m[i]), slope)
        got = float(proof.min_clearance_m[i])
        # never more clearance than there is, beyond the bound
        assert got <= low + bound
        assert got >= low - bound - checker_err
        assert abs(float(proof.max_agl_m[i]) - high) <= bound + slope * STEP_M
        # where the proof puts its minimum, the true clearance is what it says
        at = checker.clearance(a[i], b[i], np.array([proof.min_fraction[i]]))[0]
        assert abs(at - got) <= bound
        assert proof.n_pieces[i] > max(grid.shape)  # cut at every post line


def test_leg_clearance_of_a_path_on_a_projected_grid() -> None:
    dem = rough_dem(*GRIDS["utm56s"])
    a, b = legs_over(dem)
    path = np.vstack([a[:1], b[:1], a[1:2]])
    result = leg_clearance(path, dem)
    single = segment_clearance(path[:-1], path[1:], dem)
    assert result.n_legs == 2
    np.testing.assert_array_equal(result.min_clearance_m, single.min_clearance_m)
    np.testing.assert_allclose(result.ground_m, dem.height(result.min_lat, result.min_lon),
                               atol=slope_bound(dem) * CHORD_TOLERANCE_M)


def test_leg_leaving_the_grid_is_unknown_and_its_known_part_still_measured() -> None:
    dem = rough_dem(*GRIDS["utm33n"])
    rows, cols = dem.shape
    la, lo = dem.post_lat_lon(np.array([rows / 2, rows / 2, -30.0]),
                              np.array([cols / 2, cols + 40.0, -30.0]))
    a = np.array([[la[0], lo[0], 600.0], [la[2], lo[2] - 0.01, 600.0]])
    b = np.array([[la[1], lo[1], 600.0], [la[2], lo[2], 600.0]])
    proof = segment_clearance(a, b, dem)
    assert proof.unknown.tolist() == [True, True]
    assert math.isfinite(proof.min_clearance_m[0]) and math.isnan(proof.min_clearance_m[1])
    # a part on the grid: its first half
    inside = segment_clearance(a[:1], a[:1] + 0.5 * (b[:1] - a[:1]), dem)
    assert not inside.unknown[0]
    assert proof.min_clearance_m[0] <= inside.min_clearance_m[0] + 1e-9


def test_nodata_posts_under_a_leg_make_it_unknown() -> None:
    base = rough_dem(*GRIDS["laea"])
    h = np.array(base.heights)
    h[100:104, 120:124] = np.nan
    dem = ProjectedDem(h, base.x0, base.y0, base.dx, base.dy, base.crs)
    la, lo = dem.post_lat_lon(np.array([102.0, 102.0, 30.0, 30.0]),
                              np.array([20.0, 220.0, 20.0, 220.0]))
    a = np.array([[la[0], lo[0], 600.0], [la[2], lo[2], 600.0]])
    b = np.array([[la[1], lo[1], 600.0], [la[3], lo[3], 600.0]])
    proof = segment_clearance(a, b, dem)
    assert proof.unknown.tolist() == [True, False]
    assert proof.violations(10.0).tolist() == [True, False]


def test_swath_over_a_projected_grid_matches_its_candidates_and_never_exceeds_samples() -> None:
    dem = rough_dem(*GRIDS["lcc_user"], posts=121, spacing_m=5.0)
    rows, cols = dem.shape
    la, lo = dem.post_lat_lon(np.array([20.3, 95.7]), np.array([15.2, 101.9]))
    a, b = np.array([[la[0], lo[0], 480.0]]), np.array([[la[1], lo[1], 500.0]])
    half, extend = 12.0, 6.0
    got = swath_clearance(a, b, dem, half_width_m=half, extend_m=extend)
    assert not got.unknown[0]
    # the checker's swath: local flat frame at the start, as the swath defines it
    k = np.radians(np.array(local_radii_m(float(a[0, 0]))))
    east, north = (b[0, 1] - a[0, 1]) * k[1], (b[0, 0] - a[0, 0]) * k[0]
    length = math.hypot(east, north)
    u = np.array([east, north]) / length

    def to_lat_lon(s: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        e, n = s * u[0] + w * u[1], s * u[1] - w * u[0]
        return a[0, 0] + n / k[0], a[0, 1] + e / k[1]

    def alt(s: np.ndarray) -> np.ndarray:
        return a[0, 2] + (b[0, 2] - a[0, 2]) * np.clip(s / length, 0.0, 1.0)

    checker = Checker(dem)
    # 1) dense samples over the swath: the proof never claims more clearance than any shows
    s, w = np.meshgrid(np.linspace(-extend, length + extend, 1500), np.linspace(-half, half, 97))
    lat, lon = to_lat_lon(s.ravel(), w.ravel())
    sampled = alt(s.ravel()) - checker.ground(lat, lon)
    bound = slope_bound(dem) * CHORD_TOLERANCE_M
    assert got.min_clearance_m[0] <= sampled.min() + bound
    # 2) the candidates, found independently: every post inside, the four edges densely
    x, y = np.meshgrid(dem.x0 + np.arange(cols) * dem.dx, dem.y0 - np.arange(rows) * dem.dy)
    to_geo = Transformer.from_crs(checker.to_xy.target_crs, checker.to_xy.source_crs,
                                  always_xy=True)
    plon, plat = to_geo.transform(x.ravel(), y.ravel())
    pn, pe = (plat - a[0, 0]) * k[0], (plon - a[0, 1]) * k[1]
    ps, pw = pe * u[0] + pn * u[1], pn * u[0] - pe * u[1]
    inside = (ps > -extend) & (ps < length + extend) & (np.abs(pw) < half)
    posts = (alt(ps) - dem.heights.ravel())[inside]
    edge_s = np.linspace(-extend, length + extend, int((length + 2 * extend) / STEP_M))
    edge_w = np.linspace(-half, half, int(2 * half / STEP_M))
    edges = [(edge_s, np.full_like(edge_s, half)), (edge_s, np.full_like(edge_s, -half)),
             (np.full_like(edge_w, -extend), edge_w),
             (np.full_like(edge_w, length + extend), edge_w)]
    lows = [posts.min()]
    for es, ew in edges:
        elat, elon = to_lat_lon(es, ew)
        lows.append((alt(es) - checker.ground(elat, elon)).min())
    truth = min(lows)
    assert posts.size > 400
    assert got.min_clearance_m[0] <= truth + bound
    assert got.min_clearance_m[0] >= truth - bound - slope_bound(dem) * STEP_M


def test_swath_of_zero_width_is_the_leg_and_nodata_inside_is_unknown() -> None:
    base = rough_dem(*GRIDS["utm33n"], posts=81, spacing_m=10.0)
    a, b = legs_over(base)
    np.testing.assert_array_equal(
        swath_clearance(a, b, base, half_width_m=0.0).min_clearance_m,
        segment_clearance(a, b, base).min_clearance_m)
    h = np.array(base.heights)
    h[38:41, 38:41] = np.nan  # 100 m swaths 60 m north of it hold it off their edges
    dem = ProjectedDem(h, base.x0, base.y0, base.dx, base.dy, base.crs)
    la, lo = dem.post_lat_lon(np.array([39.5, 39.5]), np.array([10.0, 70.0]))
    shifted_a = np.array([[la[0] + 60 / 111_000, lo[0], 700.0]])  # 60 m north of the hole
    shifted_b = np.array([[la[1] + 60 / 111_000, lo[1], 700.0]])
    assert not segment_clearance(shifted_a, shifted_b, dem).unknown[0]
    assert not swath_clearance(shifted_a, shifted_b, dem, half_width_m=20.0).unknown[0]
    assert swath_clearance(shifted_a, shifted_b, dem, half_width_m=100.0).unknown[0]


class VehiclePosts:
    """A vehicle's own terrain on a lat/lon grid from the degree corner (one block)."""

    block_posts = (10_000, 10_000)

    def __init__(self, heights: np.ndarray, dlat: float, dlon: float) -> None:
        self.heights, self.dlat, self.dlon = heights, dlat, dlon

    def post_index(self, lat, lon, lat_deg, lon_deg):
        return (lat - lat_deg) / self.dlat, (lon - lon_deg) / self.dlon

    def post_heights(self, lat_deg, lon_deg, block, x0, y0, nx, ny):
        return self.heights[x0:x0 + nx, y0:y0 + ny]

    def height(self, lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
        fr, fc = (lat - np.floor(lat)) / self.dlat, (lon - np.floor(lon)) / self.dlon
        r0, c0 = np.floor(fr).astype(int), np.floor(fc).astype(int)
        u, v, h = fr - r0, fc - c0, self.heights
        return ((1 - u) * (1 - v) * h[r0, c0] + (1 - u) * v * h[r0, c0 + 1]
                + u * (1 - v) * h[r0 + 1, c0] + u * v * h[r0 + 1, c0 + 1])


def test_terrain_following_legs_over_a_projected_grid_against_the_checker() -> None:
    dem = rough_dem(*GRIDS["utm33n"])
    rng = np.random.default_rng(3)
    own = VehiclePosts(np.rint(rng.uniform(300.0, 500.0, (500, 500))), 0.0007, 0.0011)
    a, b = legs_over(dem)
    agl = np.array([[60.0, 90.0], [np.nan, np.nan], [120.0, 100.0]])  # one straight leg
    offset = 2.5
    proof = segment_clearance(a, b, dem, follow=FollowedLegs(own, agl, offset))  # type: ignore[arg-type]
    checker = Checker(dem)
    slope = slope_bound(dem)
    own_slope = 400.0 / 78.0  # posts differ by < 200 m, >= 78 m apart
    assert not proof.unknown.any()
    for i in range(3):
        n = int(proof.horizontal_m[i] / STEP_M) + 1
        t = np.linspace(0.0, 1.0, n)
        lat, lon = a[i, 0] + t * (b[i, 0] - a[i, 0]), a[i, 1] + t * (b[i, 1] - a[i, 1])
        if np.isnan(agl[i, 0]):
            alt = a[i, 2] + t * (b[i, 2] - a[i, 2])
        else:
            alt = agl[i, 0] + t * (agl[i, 1] - agl[i, 0]) + offset + own.height(lat, lon)
        low = float((alt - checker.ground(lat, lon)).min())
        bound = slope * CHORD_TOLERANCE_M
        assert proof.min_clearance_m[i] <= low + bound
        assert proof.min_clearance_m[i] >= low - bound - (slope + own_slope + 0.1) * STEP_M


def test_other_terrain_is_still_refused() -> None:
    with pytest.raises(TypeError, match="Dem or TileSet"):
        segment_clearance(np.array([[45.0, 7.0, 100.0]]), np.array([[45.1, 7.0, 100.0]]),
                          object())  # type: ignore[arg-type]
