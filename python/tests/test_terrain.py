"""DEMs: every raster format saltus reads gives the heights GDAL reads (through rasterio), and
arrays in are checked, converted or refused with a SaltusError, never a crash."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rasterio
from rasterio.crs import CRS
from affine import Affine

import saltus

# 4 x 5 heights with two holes, as float32 (what DEMs hold).
HEIGHTS = (np.arange(20, dtype=np.float32).reshape(4, 5) * 0.75 - 4100.0)
HOLES = [(1, 2), (3, 0)]
TRANSFORM = Affine(2.0, 0.0, 500_000.0, 0.0, -2.0, 4_200_000.0)  # 2 m cells from (500 km, 4200 km)
# Mars's sphere in the equirectangular (simple cylindrical) projection of planetary DEMs.
MARS_EQC = CRS.from_proj4("+proj=eqc +lat_ts=0 +lat_0=0 +lon_0=0 +x_0=0 +y_0=0 +R=3396190 +units=m +no_defs")


def gdal_heights(path: Path) -> np.ndarray:
    """What GDAL reads: band 1, masked (nodata) samples as NaN, float64. An ESRI ASCII grid's
    decimals are read as float64 (GDAL's AAIGrid driver reads float32 unless told), as saltus
    reads them."""
    options = {"DATATYPE": "Float64"} if path.suffix == ".asc" else {}
    with rasterio.open(path, **options) as src:
        return src.read(1, masked=True).astype(np.float64).filled(np.nan)


def gdal_transform(path: Path) -> tuple[float, ...]:
    with rasterio.open(path) as src:
        return tuple(src.transform.to_gdal())


# ISIS3's NULL of 32-bit reals: its holes (GDAL's ISIS3 driver's nodata).
ISIS_NULL4 = np.frombuffer(bytes.fromhex("fbff7fff"), dtype="<f4")[0]


def write_with_gdal(path: Path, driver: str, crs: CRS, **options: str) -> Path:
    nodata = ISIS_NULL4 if driver == "ISIS3" else np.float32(-9999.0)
    with rasterio.open(path, "w", driver=driver, height=4, width=5, count=1, dtype="float32",
                       crs=crs, transform=TRANSFORM, nodata=float(nodata), **options) as dst:
        z = HEIGHTS.copy()
        for hole in HOLES:
            z[hole] = nodata
        dst.write(z, 1)
    return path


def write_pds3(path: Path) -> Path:
    """A PDS3 DTM with an attached label (GDAL's PDS driver reads PDS3 but does not write it)."""
    z = HEIGHTS.copy()
    for hole in HOLES:
        z[hole] = -9999.0
    record = 512
    body = (
        "PDS_VERSION_ID = PDS3\r\nRECORD_TYPE = FIXED_LENGTH\r\nRECORD_BYTES = 512\r\n"
        "LABEL_RECORDS = 2\r\n^IMAGE = 3\r\nOBJECT = IMAGE\r\n  LINES = 4\r\n  LINE_SAMPLES = 5\r\n"
        "  BANDS = 1\r\n  SAMPLE_TYPE = PC_REAL\r\n  SAMPLE_BITS = 32\r\n  UNIT = METER\r\n"
        "  MISSING_CONSTANT = -9999.0\r\nEND_OBJECT = IMAGE\r\n"
        "OBJECT = IMAGE_MAP_PROJECTION\r\n  MAP_PROJECTION_TYPE = \"EQUIRECTANGULAR\"\r\n"
        "  A_AXIS_RADIUS = 3396.19 <KM>\r\n  CENTER_LATITUDE = 0.0 <DEG>\r\n"
        "  CENTER_LONGITUDE = 180.0 <DEG>\r\n  MAP_SCALE = 2.0 <METERS/PIXEL>\r\n"
        "  MAP_PROJECTION_ROTATION = 0.0 <DEG>\r\n  LINE_PROJECTION_OFFSET = 100.5 <PIXEL>\r\n"
        "  SAMPLE_PROJECTION_OFFSET = 200.5 <PIXEL>\r\nEND_OBJECT = IMAGE_MAP_PROJECTION\r\nEND\r\n"
    )
    label = body.encode().ljust(2 * record, b" ")
    path.write_bytes(label + z.astype("<f4").tobytes())
    return path


def write_png(path: Path) -> Path:
    z = (np.arange(20, dtype=np.uint16).reshape(4, 5) * 1000 + 7)
    with rasterio.open(path, "w", driver="PNG", height=4, width=5, count=1, dtype="uint16") as dst:
        dst.write(z, 1)
    return path


FORMATS = {
    "GeoTIFF": lambda d: write_with_gdal(d / "dem.tif", "GTiff", CRS.from_epsg(32633)),
    "ESRI ASCII grid": lambda d: write_with_gdal(d / "dem.asc", "AAIGrid", CRS.from_epsg(32633)),
    "ISIS3": lambda d: write_with_gdal(d / "dem.cub", "ISIS3", MARS_EQC),
    "PDS4": lambda d: write_with_gdal(d / "dem.xml", "PDS4", MARS_EQC, ARRAY_TYPE="Array_2D_Map"),
    "PDS3": lambda d: write_pds3(d / "dem.img"),
}


@pytest.mark.parametrize("fmt", FORMATS)
def test_every_dem_format_reads_as_gdal_reads_it(fmt, tmp_path):
    path = FORMATS[fmt](tmp_path)
    terrain = saltus.Terrain.open(path)
    want = gdal_heights(path)
    assert terrain.heights.dtype == np.float64 and terrain.heights.shape == want.shape == (4, 5)
    np.testing.assert_array_equal(terrain.heights, want)
    assert np.isnan(terrain.heights).sum() == len(HOLES)
    assert terrain.shape == (4, 5) and terrain.path == str(path)
    if terrain.frame == "projected":
        assert terrain.transform == gdal_transform(path)
        assert terrain.radius_m is None
    else:
        # A simple cylindrical map: saltus reads it in degrees on the body's sphere (GDAL in
        # the projection's metres).
        assert terrain.radius_m == pytest.approx(3_396_190.0)
        metres_per_degree = np.pi * 3_396_190.0 / 180.0
        assert terrain.cell_size[0] == pytest.approx(2.0 / metres_per_degree)


@pytest.mark.filterwarnings("ignore::rasterio.errors.NotGeoreferencedWarning")
def test_a_16_bit_png_heightmap_is_gdals_samples_scaled(tmp_path):
    path = write_png(tmp_path / "tile.png")
    terrain = saltus.Terrain.open(path, cell_size=0.5, z_scale=0.002, z_offset=-10.0)
    np.testing.assert_allclose(terrain.heights, gdal_heights(path) * 0.002 - 10.0, rtol=0, atol=1e-12)
    assert terrain.cell_size == (0.5, 0.5)
    with pytest.raises(saltus.InputError, match=r"needs its cell size, z scale and z offset"):
        saltus.Terrain.open(path)
    with pytest.raises(saltus.InputError, match="go together"):
        saltus.Terrain.open(path, cell_size=0.5)
    with pytest.raises(saltus.InputError, match="raster.z_scale"):
        saltus.Terrain.open(path, cell_size=0.5, z_scale=0.0, z_offset=0.0)


@pytest.mark.parametrize("interleave", ["BSQ", "BIP"])
def test_gdals_pds4_array_3d_image_of_one_band(tmp_path, interleave):
    """GDAL's PDS4 driver writes an Array_3D_Image by default (the band axis first, BSQ, or
    last, BIP): one band reads as its 2-D image."""
    path = write_with_gdal(tmp_path / "dem.xml", "PDS4", MARS_EQC, INTERLEAVE=interleave)
    assert "<Array_3D_Image>" in path.read_text()
    terrain = saltus.Terrain.open(path)
    np.testing.assert_array_equal(terrain.heights, gdal_heights(path))
    assert np.isnan(terrain.heights).sum() == len(HOLES)


def test_the_repositorys_dems_read_as_gdal_reads_them(repo):
    for name in ["demo.asc", "ridge.asc"]:
        path = repo / "assets" / "terrain" / name
        terrain = saltus.Terrain.open(path)
        np.testing.assert_array_equal(terrain.heights, gdal_heights(path))
        assert terrain.transform == gdal_transform(path)


def test_a_missing_or_foreign_file_is_an_input_error(tmp_path, saltus_cli):
    with pytest.raises(saltus.InputError, match="cannot read it"):
        saltus.Terrain.open(tmp_path / "nowhere.tif")
    (tmp_path / "dem.txt").write_text("1 2 3")
    with pytest.raises(saltus.InputError, match="unknown terrain format"):
        saltus.Terrain.open(tmp_path / "dem.txt")
    mesh = tmp_path / "flat.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(saltus.InputError, match="a triangle mesh, not a raster DEM"):
        saltus.Terrain.open(mesh)


def test_an_array_plans_as_its_file_does(in_repo, saltus_cli):
    """demo.asc read by rasterio, planned as an array: the hops of the plan on the file."""
    with rasterio.open("assets/terrain/demo.asc", DATATYPE="Float64") as src:
        heights, (dx, dy), origin = src.read(1), src.res, src.xy(0, 0)
    terrain = saltus.Terrain.from_array(heights, (dx, dy), origin=origin)
    assert terrain.frame == "projected" and terrain.path is None
    assert terrain.transform == saltus.Terrain.open("assets/terrain/demo.asc").transform
    on_array = saltus.plan(saltus.Scenario.from_toml("configs/demo.toml", terrain=terrain))
    on_file = saltus.plan(saltus.Scenario.from_toml("configs/demo.toml"))
    assert on_array.feasible and on_array.hop_count == on_file.hop_count
    for key, column in on_file.hops.items():
        np.testing.assert_array_equal(on_array.hops[key], column, err_msg=key)
    # A Terrain opened from a file plans as the scenario's path does, byte for byte.
    opened = saltus.Terrain.open("assets/terrain/demo.asc")
    by_terrain = saltus.plan(saltus.Scenario.from_toml("configs/demo.toml", terrain=opened))
    assert by_terrain.to_json() == saltus_cli("plan", "configs/demo.toml", "--json").stdout.replace(
        "configs/../assets/terrain/demo.asc", "assets/terrain/demo.asc")


def test_integer_and_non_contiguous_arrays_are_converted():
    z = np.arange(12, dtype=np.int16).reshape(3, 4)
    assert saltus.Terrain.from_array(z, 1.0).heights.dtype == np.float64
    np.testing.assert_array_equal(saltus.Terrain.from_array(z, 1.0).heights, z)
    wide = np.arange(48, dtype=np.float32).reshape(6, 8)
    strided = wide[::2, ::2]
    assert not strided.flags["C_CONTIGUOUS"]
    np.testing.assert_array_equal(saltus.Terrain.from_array(strided, 1.0).heights, strided)
    np.testing.assert_array_equal(saltus.Terrain.from_array(wide.T, 1.0).heights, wide.T)
    np.testing.assert_array_equal(saltus.Terrain.from_array([[1, 2], [3, 4]], 2).heights,
                                  [[1.0, 2.0], [3.0, 4.0]])
    t = saltus.Terrain.from_array(np.ones((3, 3), dtype=np.uint8), 2.0, origin=(10.0, 20.0))
    assert t.origin == (10.0, 20.0) and t.cell_size == (2.0, 2.0)
    assert t.transform == (9.0, 2.0, 0.0, 21.0, 0.0, -2.0)


HOSTILE = {
    "3 dimensions": (np.zeros((2, 2, 2)), 1.0, "3 dimensions, expected 2"),
    "1 dimension": (np.zeros(4), 1.0, "1 dimensions, expected 2"),
    "0 dimensions": (np.float64(3.0), 1.0, "0 dimensions, expected 2"),
    "complex": (np.zeros((2, 2), dtype=complex), 1.0, "complex128 is not real numbers"),
    "object": (np.array([[1, None], [2, 3]], dtype=object), 1.0, "object is not real numbers"),
    "strings": (np.array([["a", "b"], ["c", "d"]]), 1.0, "<U1 is not real numbers"),
    "booleans": (np.ones((2, 2), dtype=bool), 1.0, "bool is not real numbers"),
    "ragged": ([[1.0, 2.0], [3.0]], 1.0, "not an array of numbers"),
    "empty": (np.zeros((0, 3)), 1.0, r"empty, shape \(0, 3\)"),
    "too small": (np.zeros((1, 3)), 1.0, "at least 2 x 2 samples"),
    "all NaN": (np.full((3, 3), np.nan), 1.0, "every sample is a hole"),
    "infinite height": (np.array([[0.0, np.inf], [0.0, 0.0]]), 1.0, "not a finite height"),
    "cell size 0": (np.zeros((2, 2)), 0.0, "cell size must be finite and > 0"),
    "negative cell size": (np.zeros((2, 2)), -1.0, "cell size must be finite and > 0"),
    "NaN cell size": (np.zeros((2, 2)), float("nan"), "cell size must be finite and > 0"),
    "infinite cell size": (np.zeros((2, 2)), float("inf"), "cell size must be finite and > 0"),
    "cell size a word": (np.zeros((2, 2)), "big", "cell_size: expected a number"),
}


@pytest.mark.parametrize("case", HOSTILE)
def test_hostile_arrays_are_saltus_errors_naming_the_problem(case):
    heights, cell_size, message = HOSTILE[case]
    with pytest.raises(saltus.InputError, match=message):
        saltus.Terrain.from_array(heights, cell_size)
    # And a SaltusError, the base of every error.
    with pytest.raises(saltus.SaltusError):
        saltus.Terrain.from_array(heights, cell_size)
