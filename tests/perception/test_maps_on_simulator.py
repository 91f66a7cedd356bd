"""Maps from a simulated LiDAR scan agree with maps of the true terrain over the observed cells.

The truth maps bin the simulator's own heightmap, sampled every 0.1 m (25 samples per 0.5 m cell),
through the same statistics. Tolerances, and why:
- M_h: each LiDAR point of a cell lies on the terrain inside that cell, up to the range noise σ
  (|Δz| ≤ σ along the ray), so the cell's point mean lies within the terrain's own [min, max] there:
  |ΔM_h| ≤ ε*_cell + 3σ. A few points pushed across a cell edge by the noise may break it: ≥ 99.5 %.
  Typically the mean of a handful of samples is much closer than the whole range: median |ΔM_h|
  ≤ ½ · median ε* (measured 0.14–0.15 ×).
- M_r: a variance from few points is noisy, so over cells with ≥ 5 points: the standard deviations
  correlate (r > 0.7; measured 0.81–0.88) and their median difference is ≤ 1 cm (measured ≤ 5 mm).
"""

import numpy as np
import pytest

from perception.cell_statistics import bin_cloud
from perception.ego_state import EgoState, lidar_mount
from perception.map_builder import MapBuilder, MapInputs
from sim_bridge.sensors.lidar import Lidar
from sim_bridge.sim_config import LidarConfig, SimConfig, TerrainConfig
from sim_bridge.terrain.registry import make_scenario
from sim_bridge.world.physics_world import PhysicsWorld

SIGMA = 0.02


@pytest.fixture(scope="module", params=["rough", "ramp"])
def scan_and_truth(request):
    s = make_scenario(request.param, seed=1, extent_m=120.0)
    cfg = SimConfig(terrain=TerrainConfig(extent_m=120.0))
    mount = lidar_mount(cfg.vehicle.geometry)
    with PhysicsWorld(s, cfg) as world:
        lidar = Lidar(world.client, LidarConfig(range_noise_std_m=SIGMA), np.random.default_rng(0), s.heightmap)
        origin, rot = world.vehicle.lidar_origin_world()
        scan = lidar.scan(origin, rot, 0)
    ego = EgoState.from_rotation(origin - rot @ mount.translation_m, rot, np.zeros(2))
    builder = MapBuilder(mount=mount)
    stack = builder.step(MapInputs(scan.points_sensor, ego, s.route_xy_m), 0)
    geo = builder.geometry
    xs, ys = np.meshgrid(np.arange(geo.x_min_m + 0.05, geo.x_max_m, 0.1), np.arange(geo.y_min_m + 0.05, geo.y_max_m, 0.1))
    c, sn = np.cos(ego.yaw_rad), np.sin(ego.yaw_rad)
    wx, wy = ego.position_m[0] + c * xs - sn * ys, ego.position_m[1] + sn * xs + c * ys
    wz = s.heightmap.height_at(wx, wy) - ego.position_m[2]
    truth = bin_cloud(np.column_stack([xs.ravel(), ys.ravel(), wz.ravel()]), geo).levels[0]
    return stack, truth


def test_elevation_within_the_cells_own_height_range(scan_and_truth):
    stack, truth = scan_and_truth
    fine = stack.binned.levels[0]
    seen = (fine.count >= 1) & np.isfinite(truth.mean_z_m)
    assert seen.sum() > 4000  # of 16,384 cells; the rest are occluded, too far or filled from coarser levels
    dh = np.abs(fine.mean_z_m - truth.mean_z_m)[seen]
    eps = truth.max_difference_m[seen]
    assert np.mean(dh <= eps + 3 * SIGMA) >= 0.995
    assert np.median(dh) <= 0.5 * np.median(eps)
    np.testing.assert_array_equal(stack.elevation_m[seen], fine.mean_z_m[seen])  # observed cells are not refilled


def test_roughness_follows_the_true_roughness(scan_and_truth):
    stack, truth = scan_and_truth
    fine = stack.binned.levels[0]
    dense = (fine.count >= 5) & np.isfinite(truth.mean_z_m)
    assert dense.sum() > 1000
    s_lidar, s_true = np.sqrt(fine.variance_z_m2[dense]), np.sqrt(truth.variance_z_m2[dense])
    assert np.corrcoef(s_lidar, s_true)[0, 1] > 0.7
    assert np.median(np.abs(s_lidar - s_true)) <= 0.01


def test_guide_point_is_where_the_route_leaves_ahead(scan_and_truth):
    stack, _ = scan_and_truth
    # Both routes run straight east from the start, the vehicle facing along them: exit on the front edge.
    assert stack.guide_kind == "exit"
    assert stack.guide_point_xy_m[0] == pytest.approx(54.0, abs=1e-3) and abs(stack.guide_point_xy_m[1]) < 12.0
