"""GeoTIFF DEMs (rasterio) placed by their own georeferencing, and DEMs without it placed where --origin says
or refused naming it (sim_bridge/terrain/dem_loader.py, geotiff_dem.py)."""

from __future__ import annotations

import numpy as np
import pytest
import rasterio
from pyproj import Transformer

from sim_bridge.terrain.dem_loader import DemError, load_dem_scenario

SEED = 11
WEST_M, NORTH_M = 500_000.0, 5_000_200.0  # UTM 33N (EPSG:32633), near 45.15° N, 15.0° E


def from_origin(west_m, north_m, dx_m, dy_m):
    """A north-up transform: the north-west corner, pixels dx × dy."""
    return rasterio.Affine(dx_m, 0.0, west_m, 0.0, -dy_m, north_m)


def write_tif(path, heights, crs="EPSG:32633", transform=from_origin(WEST_M, NORTH_M, 2.0, 2.0)):
    """``heights`` north row first, as a GeoTIFF stores them."""
    with rasterio.open(path, "w", driver="GTiff", height=heights.shape[0], width=heights.shape[1], count=1,
                       dtype="float32", crs=crs, transform=transform) as dst:
        dst.write(heights.astype(np.float32), 1)
    return path


def seeded_heights(rows=101, cols=101):
    return 100.0 + np.random.default_rng(SEED).normal(0.0, 0.5, (rows, cols))


def test_a_projected_geotiff_is_placed_at_its_own_coordinates(tmp_path):
    heights = seeded_heights()
    s = load_dem_scenario(write_tif(tmp_path / "hills.tif", heights), cell_m=0.2, extent_m=320.0)
    # 101 × 101 pixels of 2 m: 200 m between the outer pixel centres, inside the 320 m extent, so the window is the
    # whole DEM and local (0, 0) is the south-west pixel's centre: x = 500000 + 1, y = 5000200 − 101·2 + 1
    lon, lat = Transformer.from_crs("EPSG:32633", "EPSG:4326", always_xy=True).transform(WEST_M + 1.0,
                                                                                            NORTH_M - 202.0 + 1.0)
    assert s.origin_lat_deg == pytest.approx(lat, abs=1e-6)
    assert s.origin_lon_deg == pytest.approx(lon, abs=1e-6)
    assert s.metadata["dem_cell_m"] == (2.0, 2.0)  # exact: the transform's pixel size
    assert s.metadata["placement"] == "its georeferencing (EPSG:32633)"
    assert s.heightmap.size_x_m == pytest.approx(200.0)  # (1001 − 1) samples of 0.2 m
    # local (2i, 2j) is pixel column i, row j from the south (rasterio's row 100 − j): the same height
    south_first = heights[::-1]
    for i, j in [(0, 0), (10, 20), (57, 83), (100, 100)]:
        assert float(s.heightmap.height_at(2.0 * i, 2.0 * j)) == pytest.approx(south_first[j, i], abs=1e-4)


def test_a_geotiff_in_another_projected_crs_is_placed_through_lat_lon(tmp_path):
    # ETRS89-LAEA (EPSG:3035) is not the UTM grid of the simulator's frame: each sample goes through lat/lon
    heights = seeded_heights()
    west, north = 4_500_000.0, 2_500_000.0
    s = load_dem_scenario(write_tif(tmp_path / "laea.tif", heights, "EPSG:3035", from_origin(west, north, 2.0, 2.0)),
                          cell_m=0.2, extent_m=320.0)
    assert s.metadata["placement"] == "its georeferencing (EPSG:3035)" and s.metadata["dem_cell_m"] == (2.0, 2.0)
    lon, lat = Transformer.from_crs("EPSG:3035", "EPSG:4326", always_xy=True).transform(west + 1.0, north - 201.0)
    assert (s.origin_lat_deg, s.origin_lon_deg) == pytest.approx((lat, lon), abs=1e-6)
    # local (0, 0) is the south-west pixel's centre (that lat/lon): its height is that pixel's
    assert float(s.heightmap.height_at(0.0, 0.0)) == pytest.approx(heights[-1, 0], abs=1e-3)


def test_a_geotiff_without_crs_is_refused_without_origin_and_placed_with_it(tmp_path):
    f = write_tif(tmp_path / "bare.tif", seeded_heights(), crs=None)
    with pytest.raises(DemError, match=r"bare.tif: a GeoTIFF without a CRS carries no georeferencing; .*--origin"):
        load_dem_scenario(f)
    s = load_dem_scenario(f, cell_m=0.2, extent_m=320.0, origin_latlon=(45.0, 15.0))
    # the whole DEM is the window: its south-west sample is local (0, 0), at the origin given
    assert (s.origin_lat_deg, s.origin_lon_deg) == pytest.approx((45.0, 15.0), abs=1e-9)
    assert s.metadata["dem_cell_m"] == (2.0, 2.0)  # the transform's, even without a CRS
    assert s.metadata["placement"].startswith("--origin 45.0,15.0")


def test_a_geographic_or_rotated_geotiff_is_refused_with_the_reason(tmp_path):
    geo = write_tif(tmp_path / "wgs84.tif", seeded_heights(), "EPSG:4326", from_origin(15.0, 45.0, 1e-4, 1e-4))
    with pytest.raises(DemError, match=r"wgs84.tif: its CRS WGS 84 is geographic .*reproject"):
        load_dem_scenario(geo)
    rotated = rasterio.Affine(2.0, 0.5, WEST_M, 0.5, -2.0, NORTH_M)
    rot = write_tif(tmp_path / "rotated.tif", seeded_heights(), transform=rotated)
    with pytest.raises(DemError, match=r"rotated.tif: the grid is rotated"):
        load_dem_scenario(rot)


def test_a_georeferenced_dem_refuses_origin_and_an_npy_needs_it(tmp_path):
    f = write_tif(tmp_path / "hills.tif", seeded_heights())
    with pytest.raises(DemError, match=r"hills.tif: the GeoTIFF is georeferenced \(EPSG:32633\).*--origin applies"):
        load_dem_scenario(f, origin_latlon=(45.0, 15.0))
    n = tmp_path / "plane.npy"
    np.save(n, np.zeros((20, 20)))
    with pytest.raises(DemError, match=r"plane.npy: a .npy array carries no georeferencing; .*\(--origin lat,lon\)"):
        load_dem_scenario(n, dem_cell_m=1.0)


def test_a_truncated_geotiff_is_named(tmp_path):
    f = write_tif(tmp_path / "cut.tif", seeded_heights())
    f.write_bytes(f.read_bytes()[:100])
    with pytest.raises(DemError, match="cut.tif: not a readable GeoTIFF"):
        load_dem_scenario(f)


def test_a_crs_without_a_geotransform_is_refused(tmp_path):
    """A CRS but the identity transform: its pixels are not placed in the CRS (cell 0 at 0 m would be a guess)."""
    with pytest.warns(rasterio.errors.NotGeoreferencedWarning):  # rasterio says so as it writes such a file
        f = write_tif(tmp_path / "untransformed.tif", seeded_heights(), "EPSG:32633", rasterio.Affine.identity())
    with pytest.raises(DemError, match=r"untransformed.tif: it names a CRS .* but has no geotransform"):
        load_dem_scenario(f)
