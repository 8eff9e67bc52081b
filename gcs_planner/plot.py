"""PNG plots: a path over hillshaded terrain, its vertical profile, and convergence curves.

matplotlib is the optional ``plot`` extra; every function raises one clear ``InputError`` when
it is missing. Figures are rendered off-screen (Agg) and written atomically.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gcs_planner.errors import InputError
from gcs_planner.fileio import write_bytes_atomic
from gcs_planner.mission.legs import ClearanceLimit, Verdict, judge, path_legs
from gcs_planner.terrain.clearance import leg_clearance, sample_legs
from gcs_planner.terrain.dem import Terrain, local_radii_m

__all__ = ["require_matplotlib", "hillshade", "save_route_map", "save_profile",
           "save_convergence", "save_paper_paths", "IMAGE_SUFFIXES", "image_format"]

FloatArray = NDArray[np.float64]
MAP_POSTS = 400  # terrain resampled to at most this many posts per side for the map
ALGORITHM_COLOURS = {"MFO": "tab:green", "GSA": "tab:blue", "CGSA": "tab:red"}  # as the paper
# What a plot's suffix writes (matplotlib's names); JPEG goes through Pillow, a matplotlib
# dependency since 3.3.
_FORMATS = {".png": "png", ".jpg": "jpeg", ".jpeg": "jpeg", ".svg": "svg", ".pdf": "pdf"}
IMAGE_SUFFIXES = tuple(_FORMATS)


def image_format(out: Path) -> str:
    """The format ``out``'s suffix names; InputError for any other suffix."""
    try:
        return _FORMATS[out.suffix.lower()]
    except KeyError:
        raise InputError(f"a plot is written as {', '.join(IMAGE_SUFFIXES)}, got "
                         f"{out.suffix or 'no suffix'!r}", path=str(out)) from None


def require_matplotlib() -> Any:
    """The ``matplotlib.pyplot`` module on the Agg backend, or a one-line hint."""
    try:
        import matplotlib
    except ImportError:
        raise InputError("plotting needs matplotlib: pip install 'gcs-planner[plot]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def hillshade(heights: FloatArray, dy_m: float, dx_m: float, *, azimuth_deg: float = 315.0,
              altitude_deg: float = 45.0) -> FloatArray:
    """Lambertian shading in [0, 1] of a north-up grid (rows north to south) lit from the NW."""
    filled = np.where(np.isnan(heights), np.nanmean(heights), heights)
    d_south, d_east = np.gradient(filled, dy_m, dx_m)
    slope = np.arctan(np.hypot(d_south, d_east))
    aspect = np.arctan2(d_south, -d_east)
    zenith = math.radians(90.0 - altitude_deg)
    sun = math.radians(360.0 - azimuth_deg + 90.0)
    shade = (math.cos(zenith) * np.cos(slope)
             + math.sin(zenith) * np.sin(slope) * np.cos(sun - aspect))
    return np.clip(shade, 0.0, 1.0)


def _map_window(terrain: Terrain, lat: FloatArray, lon: FloatArray
                ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Latitudes (north first), longitudes and heights of a grid around the path."""
    margin_lat = 0.15 * max(np.ptp(lat), 0.005)
    margin_lon = 0.15 * max(np.ptp(lon), 0.005)
    lats = np.linspace(lat.max() + margin_lat, lat.min() - margin_lat, MAP_POSTS)
    lons = np.linspace(lon.min() - margin_lon, lon.max() + margin_lon, MAP_POSTS)
    grid_lon, grid_lat = np.meshgrid(lons, lats)
    return lats, lons, terrain.height(grid_lat, grid_lon)


def _judged(terrain: Terrain, p: FloatArray, required_m: float) -> Verdict:
    """The one verdict on the path's legs (``mission.legs``), clearance only."""
    return judge(path_legs(p, leg_clearance(p, terrain)), ClearanceLimit(required_m))


def _lowest_title(verdict: Verdict) -> str:
    bad = len(verdict.offending)
    low = verdict.min_clearance_m
    text = f"lowest exact clearance {low:.1f} m" if np.isfinite(low) else "no ground data"
    return text + (f", {bad} leg(s) below {verdict.required_m:g} m" if bad else "")


def save_route_map(terrain: Terrain, points: ArrayLike, required_m: float, out: Path, *,
                   title: str = "") -> None:
    """Top view: hillshaded terrain, the path coloured by its clearance every few metres,
    and each leg's exact lowest point (``leg_clearance``) marked, red where it is too low.

    ``points`` is (N, 3) lat, lon, alt AMSL; clearance below ``required_m`` shows red.
    """
    plt = require_matplotlib()
    from matplotlib.collections import LineCollection
    from matplotlib.colors import TwoSlopeNorm

    p = np.asarray(points, dtype=np.float64)
    verdict = _judged(terrain, p, required_m)
    samples = sample_legs(p, step_m=0.5 * terrain.min_spacing_m)  # for drawing only
    clearance = samples.alt_amsl_m - terrain.height(samples.lat, samples.lon)
    lats, lons, heights = _map_window(terrain, p[:, 0], p[:, 1])
    north_m, east_m = local_radii_m(float(lats.mean()))
    dy = math.radians(abs(lats[1] - lats[0])) * north_m
    dx = math.radians(abs(lons[1] - lons[0])) * east_m
    extent = (lons[0], lons[-1], lats[-1], lats[0])
    fig, ax = plt.subplots(figsize=(8, 7), dpi=110)
    from matplotlib.colors import ListedColormap

    land = ListedColormap(plt.get_cmap("terrain")(np.linspace(0.25, 1.0, 256)))  # no sea blue
    ax.imshow(heights, extent=extent, cmap=land, aspect="auto")
    ax.imshow(hillshade(heights, dy, dx), extent=extent, cmap="gray", alpha=0.45, aspect="auto")
    xy = np.column_stack([samples.lon, samples.lat])
    segments = np.stack([xy[:-1], xy[1:]], axis=1)
    keep = samples.leg[:-1] == samples.leg[1:]
    finite = clearance[np.isfinite(clearance)]
    top = max(float(finite.max()) if finite.size else required_m, required_m + 1.0)
    low = min(float(finite.min()) if finite.size else 0.0, 0.0)  # red spans 0..required
    lines = LineCollection(segments[keep], cmap="RdYlGn", linewidths=3,
                           norm=TwoSlopeNorm(vmin=low, vcenter=required_m, vmax=top))
    lines.set_array(np.minimum(clearance[:-1], clearance[1:])[keep])
    ax.add_collection(lines)
    ax.plot(p[:, 1], p[:, 0], "o", ms=4, color="black")
    for keeps, colour, label in ((True, "white", "lowest point of a leg"),
                                 (False, "red", "leg below the clearance")):
        marked = [leg for leg in verdict.legs if leg.keeps(required_m) == keeps
                  and np.isfinite(leg.min_lat)]
        if marked:
            ax.plot([leg.min_lon for leg in marked], [leg.min_lat for leg in marked], "v",
                    ms=7, color=colour, mec="black", label=label)
    ax.plot(p[0, 1], p[0, 0], "^", ms=10, color="white", mec="black", label="start")
    ax.plot(p[-1, 1], p[-1, 0], "s", ms=9, color="white", mec="black", label="goal")
    fig.colorbar(lines, ax=ax, label=f"clearance above ground, m (required {required_m:g})")
    ax.set(xlabel="longitude, deg", ylabel="latitude, deg",
           title=f"{title or 'Path over terrain'}\n{_lowest_title(verdict)}")
    ax.legend(loc="upper right")
    _save(fig, out, plt)


def save_profile(terrain: Terrain, points: ArrayLike, required_m: float, out: Path, *,
                 title: str = "") -> None:
    """Side view along the route: ground, required clearance and the path, AMSL, with each
    leg's exact lowest point marked (red where it is too low)."""
    plt = require_matplotlib()
    p = np.asarray(points, dtype=np.float64)
    verdict = _judged(terrain, p, required_m)
    samples = sample_legs(p, step_m=0.5 * terrain.min_spacing_m)  # for drawing only
    ground = terrain.height(samples.lat, samples.lon)
    leg_start_m = np.concatenate(([0.0], np.cumsum(samples.horizontal_m)[:-1]))
    distance_km = (leg_start_m[samples.leg] + samples.fraction
                   * samples.horizontal_m[samples.leg]) / 1000.0
    fig, ax = plt.subplots(figsize=(10, 4.5), dpi=110)
    floor = float(np.nanmin(ground)) - 50.0
    ax.fill_between(distance_km, floor, ground, color="sienna", alpha=0.6, label="ground")
    ax.plot(distance_km, ground + required_m, "--", color="darkorange",
            label=f"ground + {required_m:g} m")
    ax.plot(distance_km, samples.alt_amsl_m, color="navy", lw=2, label="path")
    nodes = samples.starts.tolist() + [samples.leg.size - 1]
    ax.plot(distance_km[nodes], samples.alt_amsl_m[nodes], "o", color="navy", ms=4)
    legs = verdict.legs
    at_km = (leg_start_m + np.array([leg.min_along_m for leg in legs])) / 1000.0
    at_alt = np.array([leg.start_alt_m + leg.min_fraction * (leg.end_alt_m - leg.start_alt_m)
                       for leg in legs])
    bad = np.array([not leg.keeps(required_m) for leg in legs])
    ax.plot(at_km[~bad], at_alt[~bad], "v", ms=6, color="white", mec="black",
            label="lowest point of a leg (exact)")
    if bad.any():
        ax.plot(at_km[bad], at_alt[bad], "v", ms=7, color="red", mec="black",
                label="leg below the clearance")
    ax.set(xlabel="distance along the path, km", ylabel="altitude AMSL, m", ylim=(floor, None),
           title=f"{title or 'Vertical profile'}\n{_lowest_title(verdict)}")
    ax.legend(loc="best")
    _save(fig, out, plt)


def save_convergence(table1: dict[str, Any], out: Path) -> None:
    """The paper's Figs. 6 and 8: mean best-so-far cost per iteration, one panel per map."""
    plt = require_matplotlib()
    fig, panels = _panels(plt, table1, height_in=4.5)
    for ax, env, algorithms in panels:
        for name, entry in algorithms.items():
            ax.plot(entry["curve_iterations"], entry["mean_curve"], label=name,
                    color=ALGORITHM_COLOURS.get(name))
        ax.set_yscale("log")
        ax.set(title=f"{env} environment", xlabel="iteration", ylabel="mean best cost")
        ax.legend()
    _save(fig, out, plt)


def save_paper_paths(table1: dict[str, Any], out: Path) -> None:
    """The paper's Figs. 5 and 7 from above: each algorithm's best path over the map."""
    plt = require_matplotlib()
    from gcs_planner.terrain.synthetic import PAPER_ENVIRONMENTS

    fig, panels = _panels(plt, table1, height_in=5.5)
    for ax, env, algorithms in panels:
        if env not in PAPER_ENVIRONMENTS:
            raise InputError(f"unknown environment {env!r}", field="environments")
        grid = PAPER_ENVIRONMENTS[env]().terrain
        extent = (grid.x0, grid.x1, grid.y0, grid.y1)
        ax.imshow(grid.z, origin="lower", extent=extent, cmap="terrain")
        ax.contour(grid.z, levels=8, origin="lower", extent=extent, colors="k",
                   linewidths=0.4)
        for name, entry in algorithms.items():
            path = np.asarray(entry["best_path"], dtype=float)
            ax.plot(path[:, 0], path[:, 1], "o-", ms=3, color=ALGORITHM_COLOURS.get(name),
                    label=f"{name} {entry['best']:.1f}")
        ax.set(title=f"{env} environment: best paths", xlabel="x, m", ylabel="y, m")
        ax.legend(loc="lower right")
    _save(fig, out, plt)


def _panels(plt: Any, table1: dict[str, Any], *, height_in: float
            ) -> tuple[Any, list[tuple[Any, str, dict[str, Any]]]]:
    """One panel per environment of a ``bench table1 --json`` result, side by side."""
    environments = table1.get("environments") if isinstance(table1, dict) else None
    if not isinstance(environments, dict) or not environments:
        raise InputError("not a 'bench table1 --json' file: no 'environments'",
                         field="environments")
    fig, axes = plt.subplots(1, len(environments), figsize=(6 * len(environments), height_in),
                             dpi=110, squeeze=False)
    return fig, [(ax, env, algs) for ax, (env, algs) in zip(axes[0], environments.items(),
                                                          strict=True)]


def _save(fig: Any, out: Path, plt: Any) -> None:
    """Rendered in memory in the suffix's format, then written atomically."""
    buffer = io.BytesIO()
    kind = image_format(out)
    try:
        fig.tight_layout()
        fig.savefig(buffer, format=kind)
    except ImportError:  # Pillow, which matplotlib's JPEG writer needs
        raise InputError(f"writing {kind.upper()} needs Pillow: pip install pillow",
                         path=str(out)) from None
    finally:
        plt.close(fig)
    write_bytes_atomic(out, buffer.getvalue())
