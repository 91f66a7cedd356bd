"""A DEM route across a side slope beyond the planner's roll limit is reported before the drive, naming where
and how steep (sim_bridge/terrain/side_slope.py, scenario_source.check_route_side_slope)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from offroad.main import main
from sim_bridge.scenario_source import RouteSideSlopeError, check_route_side_slope, load_scenario
from sim_bridge.sim_config import TerrainConfig
from sim_bridge.terrain.heightmap import Heightmap
from sim_bridge.terrain.side_slope import route_side_slopes, side_slope_report

GAUGE_M, LIMIT_DEG = 1.6, 15.0
ORIGIN = (31.0, 35.0)


def slope_dem(tmp_path, slope_deg: float = 25.0, seed: int = 5):
    """A plane rising north at ``slope_deg`` (z = tan·y), 1 m cells, 81 × 81, with 1 mm seeded noise."""
    y = np.arange(81, dtype=np.float64)
    heights = np.tile((math.tan(math.radians(slope_deg)) * y)[:, None], (1, 81))
    heights += np.random.default_rng(seed).normal(0.0, 0.001, heights.shape)
    path = tmp_path / "slope.npy"
    np.save(path, heights)
    return path


def test_the_roll_across_a_route_is_the_slope_across_its_direction():
    y = np.arange(81) * 0.5
    hm = Heightmap(np.tile((math.tan(math.radians(25.0)) * y)[:, None], (1, 81)).astype(np.float32), 0.5)
    east = route_side_slopes(hm, np.array([[5.0, 20.0], [35.0, 20.0]]), GAUGE_M)
    # driving east across a plane rising north: the tracks are 1.6 m apart on the fall line, roll = 25°
    np.testing.assert_allclose(east.roll_deg, 25.0, atol=1e-3)
    assert len(east.along_m) == 31  # every 1 m over the 30 m route, both ends
    north = route_side_slopes(hm, np.array([[20.0, 5.0], [20.0, 35.0]]), GAUGE_M)
    np.testing.assert_allclose(north.roll_deg, 0.0, atol=1e-3)  # up the fall line: pitch, no roll
    line = side_slope_report(hm, np.array([[5.0, 20.0], [35.0, 20.0]]), GAUGE_M, LIMIT_DEG)
    assert line.startswith("the route crosses a 25.0° side slope at (")  # the worst point, then where
    assert "beyond the planner's roll limit of 15.0°" in line and "along 0–30 m of its 30 m" in line
    assert side_slope_report(hm, np.array([[20.0, 5.0], [20.0, 35.0]]), GAUGE_M, LIMIT_DEG) is None


def test_a_dem_route_across_a_25_degree_side_slope_is_refused_unless_forced(tmp_path):
    terrain = TerrainConfig(extent_m=80.0)
    across = load_scenario(str(slope_dem(tmp_path)), terrain, 0, "10,40;70,40", None, 1.0, ORIGIN)
    # the worst of 61 points: 25° plus the 1 mm noise, at most ~3σ across 1.6 m: cos²25°·0.003/1.6 rad ≈ 0.09°
    with pytest.raises(RouteSideSlopeError, match=r"dem:slope.npy: the route crosses a 25\.[01]° side slope at "
                                                  r"\(\d+\.\d, 40\.0\) m, \d+ m along it.*along 0–60 m of its 60 m; "
                                                  r".*--force-route"):
        check_route_side_slope(across, GAUGE_M, LIMIT_DEG)
    forced = check_route_side_slope(across, GAUGE_M, LIMIT_DEG, force=True)
    assert forced.startswith("the route crosses a 25.")  # printed, and the drive goes ahead
    up = load_scenario(str(slope_dem(tmp_path)), terrain, 0, "40,10;40,70", None, 1.0, ORIGIN)
    assert check_route_side_slope(up, GAUGE_M, LIMIT_DEG) is None  # the fall line: no roll


def test_offroad_demo_refuses_the_route_before_the_drive(tmp_path, capsys):
    out = tmp_path / "logs"
    code = main(["demo", "--scenario", str(slope_dem(tmp_path)), "--dem-cell-size", "1", "--origin", "31,35",
                 "--route", "10,40;70,40", "--max-time", "1", "--out", str(out), "--no-progress"])
    assert code == 2  # an input refused, by offroad's error path
    err = capsys.readouterr().err
    assert "the route crosses a 25." in err and "° side slope" in err and "--force-route" in err
    assert not out.exists() or not any(out.iterdir())  # refused before any log or picture
