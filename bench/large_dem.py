"""Big survey DEMs (issue 24 point 3): whole-process time and peak memory of ``gcs-planner
plan`` over a 1 m UTM tile of 10 000 x 10 000 float32 posts (400 MB), beside small DEMs.

The tile (smooth hills with metre-scale detail, EPSG:32633 near 46 N 15 E) is written to a
temporary folder twice: uncompressed in strips, and deflate in 256 x 256 tiles with the
floating-point predictor (3), encoded here (numpy + zlib) so no imagecodecs is needed. A 5 km
route over it is planned by ``gcs-planner plan`` as a subprocess ``--runs`` times per variant;
each child's wall time and peak RSS (``os.wait4``'s rusage of that child alone) are taken, and
the median of each printed. A child that passes ``--max-rss-gb`` or ``--timeout`` is killed and
reported so (planning at the 1 m tile's own resolution can take tens of GB). Beside the plan,
``read`` rows time only ``request_terrain`` (the DEM read for that request) in a child.

The small rows (the embedded 4326 tile's demo, and a 5 km route on the SRTM ``.hgt`` and the
4326 GeoTIFF of ``../shared/terrain-samples`` when present) show the SRTM and 4326 paths'
whole-process time.

    python bench/large_dem.py [--runs 3] [--size 10000] [--small-only | --big-only]
        [--timeout 120] [--max-rss-gb 4] [--keep DIR]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tifffile
from pyproj import Transformer

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT.parent / "shared" / "terrain-samples"
PLANNER = Path(sys.executable).with_name("gcs-planner")
EPSG = 32633
X0, Y_TOP = 500000.0, 5110000.0  # north-west corner of the tile, metres (PixelIsArea)
TILE = 256
ROUTE_PX = ((2000, 2500), (6000, 5500))  # (col, row) of start and goal: 5 km apart at 1 m

REQUEST = """[route]
start = {{ lat = {s_lat:.9f}, lon = {s_lon:.9f}, alt_m = 40, alt_ref = "agl" }}
goal = {{ lat = {g_lat:.9f}, lon = {g_lon:.9f}, alt_m = 40, alt_ref = "agl" }}

[terrain]
dem = "{dem}"

[constraints]
clearance_m = 30

[planner]
seed = 1

[mission]
frame = "amsl"
takeoff_alt_m = 40
finish = "land"
"""

READ_ONLY = ("import sys\nfrom gcs_planner.app.plan import request_terrain\n"
             "from gcs_planner.request import load_request\n"
             "terrain, _ = request_terrain(load_request(sys.argv[1]))\n"
             "print(getattr(terrain, 'shape', None))\n")


def heights(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Hills of 100-200 m over a few km, ridges of 40 m, 3 m bumps at 20 m: float32."""
    r, c = rows[:, None].astype(np.float64), cols[None, :].astype(np.float64)
    h = (600.0 + 120.0 * np.sin(c / 900.0) * np.cos(r / 1300.0)
         + 40.0 * np.sin((c + 2.0 * r) / 350.0) + 3.0 * np.sin(c / 17.0) * np.sin(r / 23.0))
    return h.astype(np.float32)


def _tags() -> list[tuple[int, str, int, object, bool]]:
    # GeoKey directory: projected model (1024 = 1), PixelIsArea (1025 = 1), EPSG code (3072)
    directory = [1, 1, 0, 3, 1024, 0, 1, 1, 1025, 0, 1, 1, 3072, 0, 1, EPSG]
    return [(33550, "d", 3, (1.0, 1.0, 0.0), True),
            (33922, "d", 6, (0.0, 0.0, 0.0, X0, Y_TOP, 0.0), True),
            (34735, "H", len(directory), directory, True)]


def float_predictor(block: np.ndarray) -> bytes:
    """TIFF predictor 3 of ``block`` (rows, cols) float32: each row's bytes as planes, most
    significant first, then byte differences along the row (libtiff's ``fpDiff``)."""
    rows, cols = block.shape
    planes = block.astype(">f4").view(np.uint8).reshape(rows, cols, 4).transpose(0, 2, 1)
    flat = planes.reshape(rows, 4 * cols)
    diff = flat.copy()
    diff[:, 1:] = flat[:, 1:] - flat[:, :-1]
    return diff.tobytes()


def _tiles(size: int) -> Iterator[tuple[bytes, int]]:
    across = -(-size // TILE)
    for tr in range(across):
        rows = heights(np.arange(tr * TILE, (tr + 1) * TILE), np.arange(across * TILE))
        for tc in range(across):
            block = rows[:, tc * TILE:(tc + 1) * TILE]
            data = zlib.compress(float_predictor(block), 6)
            yield data, len(data)


def write_tiles(folder: Path, size: int) -> dict[str, Path]:
    """The uncompressed-strip and deflate-tiled predictor-3 tiles of ``size`` posts."""
    plain = folder / f"utm_1m_{size}_strips.tif"
    with tifffile.TiffWriter(plain) as tif:
        tif.write(shape=(size, size), dtype=np.float32, metadata=None,
                  photometric="minisblack", rowsperstrip=16, extratags=_tags())
    out = tifffile.memmap(plain, mode="r+")
    for r0 in range(0, size, 1024):
        out[r0:r0 + 1024] = heights(np.arange(r0, min(size, r0 + 1024)), np.arange(size))
    out.flush()
    del out
    tiled = folder / f"utm_1m_{size}_deflate_pred3_tiles.tif"
    # tifffile writes predictor 3 only with imagecodecs: the tiles, encoded here, go in as
    # int32 with predictor 2, then the two tags are set to what the tiles hold
    tifffile.imwrite(tiled, _tiles(size), shape=(size, size), dtype=np.int32,
                     tile=(TILE, TILE), compression="zlib", predictor=2, metadata=None,
                     photometric="minisblack", extratags=_tags())
    with tifffile.TiffFile(tiled, mode="r+") as tif:
        page = tif.pages.first
        page.tags[317].overwrite(3)  # Predictor: floating point
        page.tags[339].overwrite(3)  # SampleFormat: IEEE float
    return {"1 m strips, none": plain, "1 m tiles, deflate+pred3": tiled}


def big_request(folder: Path, dem: Path) -> Path:
    to_lonlat = Transformer.from_crs(f"EPSG:{EPSG}", "EPSG:4326", always_xy=True)
    (sc, sr), (gc, gr) = ROUTE_PX
    s_lon, s_lat = to_lonlat.transform(X0 + 0.5 + sc, Y_TOP - 0.5 - sr)
    g_lon, g_lat = to_lonlat.transform(X0 + 0.5 + gc, Y_TOP - 0.5 - gr)
    path = folder / f"{dem.stem}.toml"
    path.write_text(REQUEST.format(s_lat=s_lat, s_lon=s_lon, g_lat=g_lat, g_lon=g_lon,
                                   dem=dem))
    return path


def small_requests(folder: Path) -> dict[str, Path]:
    """The demo (embedded 4326 tile) and a 5.4 km route on each shared sample tile."""
    out = {"demo, embedded 4326 tile": ROOT / "missions" / "demo.toml"}
    for name, label in (("N43E006.hgt", "SRTM N43E006.hgt"),
                        ("N43E006.tiff", "4326 GeoTIFF N43E006.tiff")):
        if (SAMPLES / name).is_file():
            path = folder / f"small_{name}.toml"
            path.write_text(REQUEST.format(s_lat=43.80, s_lon=6.40, g_lat=43.83, g_lon=6.45,
                                           dem=SAMPLES / name))
            out[label] = path
    return out


@dataclass
class Run:
    seconds: float
    peak_mb: float
    status: str  # "ok", "exit N", "killed: ..."


def run_child(argv: list[str], timeout_s: float, max_rss_mb: float) -> Run:
    """One child: wall time and its own peak RSS (wait4), killed past the limits."""
    started = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            cwd=ROOT)
    killed = ""
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        elapsed = time.perf_counter() - started
        rss = _rss_mb(proc.pid)
        if not killed and (elapsed > timeout_s or rss > max_rss_mb):
            killed = (f"killed at {elapsed:.0f} s" if elapsed > timeout_s
                      else f"killed at {rss / 1024:.1f} GB")
            proc.kill()
        time.sleep(0.02)
    seconds = time.perf_counter() - started
    proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here: tell Popen
    if proc.stderr is not None:
        proc.stderr.close()
    code = proc.returncode
    return Run(seconds, usage.ru_maxrss / 1024.0,
               killed or ("ok" if code == 0 else f"exit {code}"))


def _rss_mb(pid: int) -> float:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def measure(label: str, argv: list[str], runs: int, timeout_s: float, max_rss_mb: float
            ) -> tuple[str, str, str, str]:
    results = [run_child(argv, timeout_s, max_rss_mb) for _ in range(runs)]
    bad = [r.status for r in results if r.status != "ok"]
    wall = statistics.median(r.seconds for r in results)
    peak = statistics.median(r.peak_mb for r in results)
    print(f"  {label}: {[f'{r.seconds:.2f}' for r in results]} s", file=sys.stderr)
    return label, f"{wall:.2f}", f"{peak:.0f}", bad[0] if bad else "ok"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--size", type=int, default=10000)
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument("--max-rss-gb", type=float, default=4.0)
    parser.add_argument("--keep", type=Path, help="write the tiles here and keep them")
    only = parser.add_mutually_exclusive_group()
    only.add_argument("--small-only", action="store_true")
    only.add_argument("--big-only", action="store_true")
    args = parser.parse_args()
    folder = args.keep or Path(tempfile.mkdtemp(prefix="large_dem_"))
    folder.mkdir(parents=True, exist_ok=True)
    limits = (args.timeout, args.max_rss_gb * 1024.0)
    out = folder / "out.waypoints"
    rows: list[tuple[str, str, str, str]] = []
    try:
        if not args.big_only:
            for label, request in small_requests(folder).items():
                rows.append(measure(f"plan  {label}", [str(PLANNER), "plan", str(request),
                                                       "--out", str(out), "--quiet"],
                                    args.runs, *limits))
        if not args.small_only:
            started = time.perf_counter()
            tiles = write_tiles(folder, args.size)
            print(f"  wrote the {args.size} x {args.size} tiles in "
                  f"{time.perf_counter() - started:.0f} s", file=sys.stderr)
            for label, dem in tiles.items():
                request = big_request(folder, dem)
                rows.append(measure(f"read  {label}", [sys.executable, "-c", READ_ONLY,
                                                       str(request)], args.runs, *limits))
                rows.append(measure(f"plan  {label}", [str(PLANNER), "plan", str(request),
                                                       "--out", str(out), "--quiet"],
                                    args.runs, *limits))
    finally:
        if args.keep is None:
            shutil.rmtree(folder, ignore_errors=True)
    width = max(len(r[0]) for r in rows)
    print(f"{'variant':<{width}}  median s  peak MB  status   (runs: {args.runs})")
    for label, wall, peak, status in rows:
        print(f"{label:<{width}}  {wall:>8}  {peak:>7}  {status}")


if __name__ == "__main__":
    main()
