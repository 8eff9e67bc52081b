"""GDAL VRT mosaics (terrain.vrt): gdalbuildvrt's output, written here by hand from known
tiles, read as one DEM; what the reader does not follow is refused naming the element."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import tifffile
from pyproj import CRS, Transformer

from gcs_planner.errors import InputError
from gcs_planner.terrain.dem import Bounds, Dem
from gcs_planner.terrain.geokey_directory import encode_geokeys
from gcs_planner.terrain.geotiff import write_geotiff
from gcs_planner.terrain.io import load_dem
from gcs_planner.terrain.mosaic import LatLonMosaic, ProjectedMosaic

D, N = 10.0, 21  # post spacing (m) and posts per tile side
X0, Y0 = 500_000.0, 4_500_000.0  # centre of the mosaic's north-west post, UTM 18N
TO_LATLON = Transformer.from_crs("EPSG:32618", "EPSG:4326", always_xy=True)


def ground(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    return 150.0 + 0.4 * rows - 0.2 * cols + 5.0 * np.cos(rows / 2.0) * np.sin(cols / 5.0)


def write_utm(path: Path, heights: np.ndarray, *, x: float, y: float, epsg: int = 32618
              ) -> Path:
    """A float32 GeoTIFF whose post (0, 0) centre is at (x, y)."""
    directory, _, _ = encode_geokeys({1024: 1, 1025: 1, 3072: epsg})
    tags = [(33550, "d", 3, (D, D, 0.0), True),
            (33922, "d", 6, (0.0, 0.0, 0.0, x - D / 2, y + D / 2, 0.0), True),
            (34735, "H", len(directory), directory, True)]
    tifffile.imwrite(path, heights.astype(np.float32), metadata=None, extratags=tags)
    return path


def source_xml(name: str, *, x: int, y: int, w: int = N, h: int = N, kind: str = "Complex",
               src: tuple[int, int, int, int] | None = None, extra: str = "",
               attrs: str = "") -> str:
    sx, sy, sw, sh = src if src is not None else (0, 0, w, h)
    return f"""    <{kind}Source{attrs}>
      <SourceFilename relativeToVRT="1">{name}</SourceFilename>
      <SourceBand>1</SourceBand>
      <SourceProperties RasterXSize="{w}" RasterYSize="{h}" DataType="Float32"
                        BlockXSize="{w}" BlockYSize="{h}" />
      <SrcRect xOff="{sx}" yOff="{sy}" xSize="{sw}" ySize="{sh}" />
      <DstRect xOff="{x}" yOff="{y}" xSize="{sw}" ySize="{sh}" />{extra}
    </{kind}Source>
"""


def vrt_xml(sources: str, *, cols: int, rows: int, x0: float = X0, y0: float = Y0,
            d: float = D, srs: str | None = None, band: str = "", band_attrs: str = "") -> str:
    wkt = srs if srs is not None else CRS.from_epsg(32618).to_wkt("WKT1_GDAL")
    gt = f"{x0 - d / 2:.16e}, {d:.16e}, 0.0e+00, {y0 + d / 2:.16e}, 0.0e+00, {-d:.16e}"
    return f"""<VRTDataset rasterXSize="{cols}" rasterYSize="{rows}">
  <SRS dataAxisToSRSAxisMapping="1,2">{wkt}</SRS>
  <GeoTransform>{gt}</GeoTransform>
  <VRTRasterBand dataType="Float32" band="1"{band_attrs}>
    <NoDataValue>-9999</NoDataValue>
    <ColorInterp>Gray</ColorInterp>{band}
{sources}  </VRTRasterBand>
</VRTDataset>
"""


def write_2x2(folder: Path) -> str:
    """Four tiles sharing edges, and the sources of their VRT."""
    folder.mkdir(exist_ok=True)
    xml = ""
    for tr in range(2):
        for tc in range(2):
            r, c = np.mgrid[0:N, 0:N]
            name = f"tiles/t{tr}{tc}.tif"
            write_utm(folder.parent / name, ground(r + 20.0 * tr, c + 20.0 * tc),
                      x=X0 + tc * 20 * D, y=Y0 - tr * 20 * D)
            xml += source_xml(name, x=20 * tc, y=20 * tr)
    return xml


def write_vrt(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture
def mosaic_vrt(tmp_path: Path) -> Path:
    return write_vrt(tmp_path / "mosaic.vrt",
                     vrt_xml(write_2x2(tmp_path / "tiles"), cols=41, rows=41))


def one_line(err: pytest.ExceptionInfo[InputError]) -> str:
    text = str(err.value)
    assert "\n" not in text
    return text


def test_a_2x2_vrt_is_one_grid_of_its_sources_posts(mosaic_vrt, tmp_path):
    dem = load_dem(mosaic_vrt)
    assert isinstance(dem, ProjectedMosaic) and dem.shape == (41, 41)
    r, c = np.mgrid[0:41, 0:41]
    np.testing.assert_array_equal(dem.heights, ground(r, c).astype(np.float32))
    assert (dem.x0, dem.y0) == (X0, Y0) and dem.covered.all()
    # the same posts as the folder of its tiles
    np.testing.assert_array_equal(dem.heights, load_dem(tmp_path / "tiles").heights)
    assert dem.source == str(mosaic_vrt) and "mosaic of 4 tiles" in dem.resolution


def test_a_lat_lon_vrt_of_geotiffs_is_one_lat_lon_dem(tmp_path):
    step = 0.1
    west = np.arange(121, dtype=float).reshape(11, 11)
    east = 1000.0 + west
    write_geotiff(Dem(west, 41.0, -75.0, step, step), tmp_path / "w.tif")
    write_geotiff(Dem(east, 41.0, -74.0, step, step), tmp_path / "e.tif")
    xml = source_xml("w.tif", x=0, y=0, w=11, h=11) + source_xml("e.tif", x=10, y=0, w=11,
                                                                  h=11)
    vrt = write_vrt(tmp_path / "ll.vrt", vrt_xml(xml, cols=21, rows=11, x0=-75.0, y0=41.0,
                                                 d=step, srs="EPSG:4326"))
    dem = load_dem(vrt)
    assert isinstance(dem, LatLonMosaic) and dem.shape == (11, 21)
    np.testing.assert_array_equal(dem.heights[:, :10], west[:, :10])
    # the shared column: the higher of the two tiles (the east one here)
    np.testing.assert_array_equal(dem.heights[:, 10], np.maximum(west[:, 10], east[:, 0]))
    assert dem.height_at(40.5, -73.5) == pytest.approx(east[5, 5])


def test_only_the_dst_rect_of_a_source_counts(tmp_path):
    (tmp_path / "tiles").mkdir()
    r, c = np.mgrid[0:N, 0:N]
    write_utm(tmp_path / "tiles/a.tif", ground(r, c), x=X0, y=Y0)
    xml = source_xml("tiles/a.tif", x=5, y=0, src=(5, 0, 10, N))  # columns 5..14 only
    dem = load_dem(write_vrt(tmp_path / "part.vrt", vrt_xml(xml, cols=N, rows=N)))
    assert isinstance(dem, ProjectedMosaic)
    assert dem.covered[:, 5:15].all() and not dem.covered[:, :5].any()
    assert not dem.covered[:, 15:].any()
    np.testing.assert_array_equal(dem.heights[:, 5:15], ground(r, c)[:, 5:15].astype(
        np.float32))
    lat, lon = TO_LATLON.transform(X0 + 1 * D, Y0 - 3 * D)[::-1]
    assert not dem.contains(lat, lon) and np.isnan(dem.height_at(lat, lon))


def test_the_band_nodata_value_is_unknown_ground(tmp_path):
    (tmp_path / "tiles").mkdir()
    r, c = np.mgrid[0:N, 0:N]
    h = ground(r, c)
    h[3, 4] = -9999.0
    write_utm(tmp_path / "tiles/a.tif", h, x=X0, y=Y0)
    dem = load_dem(write_vrt(tmp_path / "nd.vrt",
                             vrt_xml(source_xml("tiles/a.tif", x=0, y=0), cols=N, rows=N)))
    assert np.isnan(dem.heights[3, 4]) and int(np.isnan(dem.heights).sum()) == 1


def test_a_window_opens_only_the_sources_under_it(mosaic_vrt, tmp_path):
    full = load_dem(mosaic_vrt)
    (tmp_path / "tiles/t11.tif").unlink()  # a source far from the window: never opened
    lon_w, lat_s = TO_LATLON.transform(X0 + 2 * D, Y0 - 8 * D)
    lon_e, lat_n = TO_LATLON.transform(X0 + 8 * D, Y0 - 2 * D)
    part = load_dem(mosaic_vrt, window=Bounds(south=lat_s, west=lon_w, north=lat_n,
                                              east=lon_e))
    assert isinstance(part, ProjectedMosaic) and part.shape[0] < 20 and part.shape[1] < 20
    row, col = round((full.y0 - part.y0) / D), round((part.x0 - full.x0) / D)
    np.testing.assert_array_equal(part.heights, full.heights[row:row + part.shape[0],
                                                             col:col + part.shape[1]])
    with pytest.raises(InputError):
        load_dem(mosaic_vrt)  # the whole mosaic needs it


def test_a_missing_source_is_named_with_its_vrt(mosaic_vrt, tmp_path):
    (tmp_path / "tiles/t10.tif").unlink()
    with pytest.raises(InputError) as err:
        load_dem(mosaic_vrt)
    assert one_line(err) == (f"{mosaic_vrt}: VRT source {tmp_path / 'tiles/t10.tif'} "
                             "(ComplexSource 3) not found")


@pytest.mark.parametrize(("change", "named"), [
    (lambda x: x.replace("<ComplexSource>", "<KernelFilteredSource>", 1)
     .replace("</ComplexSource>", "</KernelFilteredSource>", 1),
     "element <KernelFilteredSource> in <VRTRasterBand>"),
    (lambda x: x.replace('<VRTRasterBand dataType="Float32" band="1"',
                         '<VRTRasterBand dataType="Float32" band="1" '
                         'subClass="VRTDerivedRasterBand"'),
     "<VRTRasterBand subClass='VRTDerivedRasterBand'> (a derived band)"),
    (lambda x: x.replace('<DstRect xOff="20" yOff="0" xSize="21" ySize="21" />',
                         '<DstRect xOff="20" yOff="0" xSize="42" ySize="42" />'),
     "resampling in <ComplexSource 2> (SrcRect 21 x 21 to DstRect 42 x 42 pixels)"),
    (lambda x: x.replace("<SourceBand>1</SourceBand>",
                         "<SourceBand>1</SourceBand><ScaleRatio>0.1</ScaleRatio>", 1),
     "<ScaleRatio>0.1</ScaleRatio> in <ComplexSource 1> (scaled heights)"),
    (lambda x: x.replace("<SourceBand>1</SourceBand>",
                         "<SourceBand>1</SourceBand><LUT>0:0,1:10</LUT>", 1),
     "element <LUT> in <ComplexSource 1>"),
    (lambda x: x.replace('<DstRect xOff="20" yOff="0"', '<DstRect xOff="20.5" yOff="0"'),
     "ComplexSource 2 DstRect 20.5 is not a whole pixel (a resampled placement)"),
    (lambda x: x.replace("<VRTDataset ", '<VRTDataset subClass="VRTWarpedDataset" '),
     "<VRTDataset subClass='VRTWarpedDataset'>"),
])
def test_what_the_reader_does_not_follow_is_refused_naming_the_element(mosaic_vrt, change,
                                                                      named):
    write_vrt(mosaic_vrt, change(mosaic_vrt.read_text()))
    with pytest.raises(InputError) as err:
        load_dem(mosaic_vrt)
    assert one_line(err).startswith(f"{mosaic_vrt}: VRT {named}, which this reader does "
                                    "not follow")


def test_a_source_whose_georeference_disagrees_with_its_dst_rect_is_refused(mosaic_vrt):
    text = mosaic_vrt.read_text().replace('<DstRect xOff="20" yOff="0"',
                                          '<DstRect xOff="19" yOff="0"')
    write_vrt(mosaic_vrt, text)
    with pytest.raises(InputError) as err:
        load_dem(mosaic_vrt)
    assert one_line(err).endswith("t01.tif: its georeference places it at pixel (20, 0) "
                                  "of mosaic.vrt, whose ComplexSource 2 DstRect/SrcRect say "
                                  "(19, 0)")


def test_a_source_in_another_crs_is_refused_naming_it(mosaic_vrt, tmp_path):
    r, c = np.mgrid[0:N, 0:N]
    write_utm(tmp_path / "tiles/t01.tif", ground(r, c), x=X0 + 200.0, y=Y0, epsg=32619)
    with pytest.raises(InputError) as err:
        load_dem(mosaic_vrt)
    assert one_line(err).startswith(f"{tmp_path / 'tiles/t01.tif'}: tile is in EPSG:32619 "
                                    "WGS 84 / UTM zone 19N, mosaic.vrt in EPSG:32618")


def test_a_vrt_that_is_not_xml_is_named(tmp_path):
    bad = write_vrt(tmp_path / "bad.vrt", "<VRTDataset rasterXSize='2'")
    with pytest.raises(InputError) as err:
        load_dem(bad)
    assert one_line(err).startswith(f"{bad}: not a valid VRT (XML):")


def test_a_nested_vrt_source_is_refused(tmp_path, mosaic_vrt):
    outer = write_vrt(tmp_path / "outer.vrt",
                      vrt_xml(source_xml("mosaic.vrt", x=0, y=0, w=41, h=41), cols=41,
                              rows=41))
    with pytest.raises(InputError) as err:
        load_dem(outer)
    assert one_line(err).startswith(f"{mosaic_vrt}: a VRT source must be one of .tif")


def test_srtm_hgt_sources_sharing_their_edge_column_are_one_lat_lon_dem(tmp_path):
    """gdalbuildvrt over two SRTM3 tiles: 1201 posts each, the shared meridian in both."""
    from gcs_planner.terrain.srtm import write_hgt

    r, c = np.mgrid[0:1201, 0:1201]
    west = (100 + (r % 7) + c // 100).astype(np.int16)
    east = (300 + (r % 5) + c // 50).astype(np.int16)
    write_hgt(west, tmp_path, 44, -72)
    write_hgt(east, tmp_path, 44, -71)
    step = 1 / 1200
    xml = (source_xml("N44W072.hgt", x=0, y=0, w=1201, h=1201)
           + source_xml("N44W071.hgt", x=1200, y=0, w=1201, h=1201))
    vrt = write_vrt(tmp_path / "srtm.vrt", vrt_xml(xml, cols=2401, rows=1201, x0=-72.0,
                                                   y0=45.0, d=step, srs="EPSG:4326"))
    dem = load_dem(vrt)
    assert isinstance(dem, LatLonMosaic) and dem.shape == (1201, 2401)
    np.testing.assert_array_equal(dem.heights[:, :1200], west[:, :1200])
    np.testing.assert_array_equal(dem.heights[:, 1201:], east[:, 1:])
    np.testing.assert_array_equal(dem.heights[:, 1200], np.maximum(west[:, -1], east[:, 0]))
    assert dem.height_at(44.5, -71.0) == float(max(west[600, -1], east[600, 0]))
