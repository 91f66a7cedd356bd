import os

import matplotlib
import numpy as np
import pytest

from sim_bridge.terrain.dem_loader import DemError, load_dem_scenario

JACKSBORO = os.path.join(matplotlib.get_data_path(), "sample_data", "jacksboro_fault_dem.npz")


def test_jacksboro_real_dem_loads_through_pyproj():
    s = load_dem_scenario(JACKSBORO, cell_m=0.2, extent_m=320.0)
    h = s.heightmap.heights_m
    raw = np.load(JACKSBORO)["elevation"]
    assert s.heightmap.cell_m == 0.2 and s.heightmap.size_x_m == pytest.approx(320.0)
    assert raw.min() <= h.min() and h.max() <= raw.max()  # bilinear resampling stays within the data
    # The window is centred on the DEM: lat (36.733+36.446)/2 ≈ 36.59, lon (-84.414-84.078)/2 ≈ -84.25,
    # and the geographic origin is its south-west corner, 160 m from the centre each way.
    assert s.origin_lat_deg == pytest.approx(36.5896 - 160 / 111_000, abs=2e-3)
    assert s.origin_lon_deg == pytest.approx(-84.2458, abs=3e-3)
    assert s.heightmap.contains(*s.route_xy_m.T).all()


def test_npy_needs_and_uses_its_cell_size(tmp_path):
    # A plane z = 0.1·x on a 2 m grid of 60×60 samples (118 m): resampled heights follow the plane exactly.
    x = np.arange(60) * 2.0
    f = tmp_path / "plane.npy"
    np.save(f, np.tile(0.1 * x, (60, 1)))
    with pytest.raises(DemError, match="plane.npy: a .npy DEM carries no cell size"):
        load_dem_scenario(f)
    s = load_dem_scenario(f, cell_m=0.2, extent_m=100.0, dem_cell_m=2.0, origin_latlon=(31.0, 35.0))
    hm = s.heightmap
    # the 100 m window is centred in 118 m: it starts 9 m in, so local x = 0 is DEM x = 9 m -> z = 0.9
    assert hm.heights_m[0, 0] == pytest.approx(0.9, abs=1e-4)
    assert hm.height_at(50.0, 50.0) == pytest.approx(0.1 * (9.0 + 50.0), abs=1e-4)


def test_asc_with_nodata_is_filled_and_flipped(tmp_path):
    rows = ["ncols 4", "nrows 3", "xllcorner 0", "yllcorner 0", "cellsize 40", "NODATA_value -9999",
            "30 30 30 30",  # north row (y = 80 m)
            "20 -9999 20 20",
            "10 10 10 10"]  # south row (y = 0)
    f = tmp_path / "dem.asc"
    f.write_text("\n".join(rows) + "\n")
    s = load_dem_scenario(f, cell_m=0.2, extent_m=80.0, origin_latlon=(31.0, 35.0))
    hm = s.heightmap
    assert hm.heights_m[0, 0] == pytest.approx(10.0)  # south edge
    assert hm.heights_m[-1, 0] == pytest.approx(30.0)  # north edge
    assert hm.height_at(40.0, 40.0) == pytest.approx(20.0, abs=1e-3)  # the nodata cell, filled from a neighbour


@pytest.mark.parametrize("content,problem", [
    (None, "DEM file not found"),
    (b"garbage", "not a readable .npz archive"),
])
def test_missing_or_corrupt_npz(tmp_path, content, problem):
    f = tmp_path / "bad.npz"
    if content is not None:
        f.write_bytes(content)
    with pytest.raises(DemError, match=f"bad.npz: {problem}"):
        load_dem_scenario(f)


def test_all_nodata_and_malformed_asc(tmp_path):
    f = tmp_path / "empty.asc"
    f.write_text("ncols 2\nnrows 2\ncellsize 10\nNODATA_value -1\n-1 -1\n-1 -1\n")
    with pytest.raises(DemError, match="empty.asc: every cell is nodata"):
        load_dem_scenario(f)
    g = tmp_path / "short.asc"
    g.write_text("ncols 3\nnrows 2\ncellsize 10\n1 2 3\n4 5\n")
    with pytest.raises(DemError, match=r"short.asc: header says 2×3 = 6 values, body holds 5"):
        load_dem_scenario(g)
    n = tmp_path / "nan.npy"
    np.save(n, np.full((4, 4), np.nan))
    with pytest.raises(DemError, match="nan.npy: every cell is nodata"):
        load_dem_scenario(n, dem_cell_m=1.0)


def test_npz_without_elevation_lists_its_entries(tmp_path):
    f = tmp_path / "other.npz"
    np.savez(f, heights=np.zeros((3, 3)))
    with pytest.raises(DemError, match="no 'elevation' array \\(entries: heights\\)"):
        load_dem_scenario(f)
