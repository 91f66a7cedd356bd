"""The picture of a drive (lab/harness/drive_figure.py): where it shows the vehicle stopping, and that it
is written as a PNG with the terrain panel alone and with the maps beside it."""

from __future__ import annotations

import numpy as np

from lab.harness.drive_figure import DriveTrace, drive_figure, stop_points
from perception.ego_state import EgoState, SensorMount
from perception.map_builder import MapBuilder, MapInputs
from perception.map_config import MapConfig
from tests.conftest import plane_scenario

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_stops_are_where_the_vehicle_comes_to_a_stand_after_moving():
    # standing at the start (not a stop), moving, standing at x = 3 (a stop), moving, standing at x = 6 (a stop)
    speed = np.array([0.0, 0.0, 1.0, 1.0, 0.1, 0.0, 1.0, 1.0, 0.0])
    x = np.arange(9, dtype=np.float64) * 0.75
    stops = stop_points(DriveTrace(x, np.zeros(9), speed))
    np.testing.assert_allclose(stops, [[x[4], 0.0], [x[8], 0.0]])  # the first slow sample of each stand
    assert len(stop_points(DriveTrace(x, np.zeros(9), np.zeros(9)))) == 0  # never moved: no stop


def test_the_figure_is_a_png_with_and_without_maps(tmp_path):
    scenario = plane_scenario(cross_slope_deg=5.0)
    t = np.linspace(0.0, 1.0, 50)
    trace = DriveTrace(5.0 + 50.0 * t, np.full(50, 30.0), 3.0 * np.sin(np.pi * t))
    alone = drive_figure(scenario, trace, None, None, "plane", tmp_path / "alone.png")
    assert alone.read_bytes()[:8] == PNG_MAGIC
    rng = np.random.default_rng(0)
    points = np.column_stack([rng.uniform(-20, 20, 5000), rng.uniform(-20, 20, 5000), rng.normal(-1.8, 0.02, 5000)])
    ego = EgoState(np.array([30.0, 30.0, 0.0]), 0.0, 0.0, 0.0, np.array([2.0, 0.0]))
    maps = MapBuilder(MapConfig(), SensorMount()).step(MapInputs(points, ego, scenario.route_xy_m), 0)
    plan = np.column_stack([np.linspace(30.0, 40.0, 20), np.full(20, 30.0)])
    with_maps = drive_figure(scenario, trace, maps, plan, "plane", tmp_path / "maps.png")
    assert with_maps.read_bytes()[:8] == PNG_MAGIC
    assert with_maps.stat().st_size > alone.stat().st_size  # four map panels more
