"""LiDAR by rayTestBatch: returns lie on the terrain, no-returns are NaN, clipping changes nothing."""

import numpy as np
import pytest

from sim_bridge.sensors.lidar import MAX_RAYS_PER_BATCH, Lidar
from sim_bridge.sim_config import LidarConfig, SimConfig, TerrainConfig
from sim_bridge.terrain.registry import make_scenario
from sim_bridge.world.physics_world import PhysicsWorld
from sim_bridge.world.terrain_body import TERRAIN_COLLISION_GROUP


@pytest.fixture(scope="module")
def rough_world():
    s = make_scenario("rough", seed=1, extent_m=120.0)
    with PhysicsWorld(s, SimConfig(terrain=TerrainConfig(extent_m=120.0))) as world:
        yield s, world


def _world_points(scan, origin, rot):
    pts = scan.points_sensor[scan.valid].astype(np.float64)
    return pts @ rot.T + origin


def test_points_lie_on_the_terrain_within_the_noise(rough_world):
    s, world = rough_world
    sigma = 0.02
    lidar = Lidar(world.client, LidarConfig(range_noise_std_m=sigma), np.random.default_rng(0), s.heightmap)
    origin, rot = world.vehicle.lidar_origin_world()
    scan = lidar.scan(origin, rot, 0)
    p = _world_points(scan, origin, rot)
    inside = s.heightmap.contains(p[:, 0], p[:, 1])
    dz = np.abs(p[inside, 2] - s.heightmap.height_at(p[inside, 0], p[inside, 1]))
    # Range noise σ along the ray puts |Δz| ≤ σ·|sin(elevation)| ≤ σ: the median must be within σ.
    assert np.median(dz) < sigma
    assert scan.valid.sum() > 0.6 * lidar.rays_per_scan  # most of 65,536 rays see ground
    assert lidar.rays_per_scan == 64 * 1024 and lidar.rays_per_scan > 4 * MAX_RAYS_PER_BATCH


def test_noise_free_points_are_exactly_on_the_surface(rough_world):
    s, world = rough_world
    lidar = Lidar(world.client, LidarConfig(range_noise_std_m=0.0, dropout_probability=0.0),
                  np.random.default_rng(0), s.heightmap)
    origin, rot = world.vehicle.lidar_origin_world()
    p = _world_points(lidar.scan(origin, rot, 0), origin, rot)
    inside = s.heightmap.contains(p[:, 0], p[:, 1])
    dz = np.abs(p[inside, 2] - s.heightmap.height_at(p[inside, 0], p[inside, 1]))
    assert np.percentile(dz, 99) < 2e-3  # the mesh is the heightmap's own triangulation


def _assert_same_as_full_rays(world, lidar, origin, rot, ranges):
    """``ranges`` equal one full-length, unclipped rayTestBatch of every ray (NaN where it misses)."""
    cfg = lidar.config
    dirs = lidar.directions_sensor @ rot.T
    full = world.client.rayTestBatch(np.tile(origin, (len(dirs), 1)), origin + dirs * cfg.max_range_m,
                                     collisionFilterMask=TERRAIN_COLLISION_GROUP)
    reference = np.array([r[2] * cfg.max_range_m if r[0] >= 0 else np.nan for r in full])
    reference[reference < cfg.min_range_m] = np.nan
    assert np.array_equal(np.isnan(ranges), np.isnan(reference))
    np.testing.assert_allclose(ranges[~np.isnan(ranges)], reference[~np.isnan(reference)], atol=1e-3)


def test_slab_clipping_returns_what_full_rays_return(rough_world):
    s, world = rough_world
    cfg = LidarConfig(range_noise_std_m=0.0, dropout_probability=0.0, beams=16, azimuth_steps=256)
    lidar = Lidar(world.client, cfg, np.random.default_rng(0), s.heightmap)
    origin, rot = world.vehicle.lidar_origin_world()
    clipped = lidar.scan(origin, rot, 0).ranges_m.ravel()
    _assert_same_as_full_rays(world, lidar, origin, rot, clipped)


def test_bracketing_by_the_previous_scan_returns_what_full_rays_return(rough_world):
    """The second scan casts short brackets around the first scan's returns; it must still be exact."""
    s, world = rough_world
    cfg = LidarConfig(range_noise_std_m=0.0, dropout_probability=0.0, beams=16, azimuth_steps=256)
    lidar = Lidar(world.client, cfg, np.random.default_rng(0), s.heightmap)
    origin, rot = world.vehicle.lidar_origin_world()
    lidar.scan(origin, rot, 0)
    # 3 m on and 0.2 rad of yaw later: many brackets are now wrong and need the second cast.
    c, sn = np.cos(0.2), np.sin(0.2)
    rot2 = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]]) @ rot
    origin2 = origin + rot[:, 0] * 3.0
    origin2[2] = s.heightmap.height_at(origin2[0], origin2[1]) + (origin[2] - s.heightmap.height_at(origin[0], origin[1]))
    bracketed = lidar.scan(origin2, rot2, 1).ranges_m.ravel()
    assert lidar.recast_rays > 0  # the fallback ran
    _assert_same_as_full_rays(world, lidar, origin2, rot2, bracketed)


def test_no_return_beyond_range_and_upward_beams(rough_world):
    s, world = rough_world
    cfg = LidarConfig(range_noise_std_m=0.0, dropout_probability=0.0, max_range_m=20.0)
    lidar = Lidar(world.client, cfg, np.random.default_rng(0), s.heightmap)
    origin, rot = world.vehicle.lidar_origin_world()
    scan = lidar.scan(origin, rot, 0)
    assert np.all(np.isnan(scan.ranges_m[0]))  # the +2° beam never meets the ground on this terrain
    finite = scan.ranges_m[np.isfinite(scan.ranges_m)]
    assert finite.max() <= 20.0 and finite.min() >= cfg.min_range_m


def test_dropout_rate_is_the_configured_one(rough_world):
    s, world = rough_world
    origin, rot = world.vehicle.lidar_origin_world()
    base = Lidar(world.client, LidarConfig(range_noise_std_m=0.0, dropout_probability=0.0),
                 np.random.default_rng(0), s.heightmap).scan(origin, rot, 0).valid.sum()
    lossy = Lidar(world.client, LidarConfig(range_noise_std_m=0.0, dropout_probability=0.1),
                  np.random.default_rng(0), s.heightmap).scan(origin, rot, 0).valid.sum()
    assert lossy / base == pytest.approx(0.9, abs=0.01)  # 10 % of ~50k returns lost, ±1 %


def test_a_sector_cast_returns_what_a_scan_of_those_rays_returns(rough_world):
    """``cast_rays`` (the sweep's sector cast, without scan-sized arrays) gives a scan's ranges bit for bit."""
    s, world = rough_world
    cfg = LidarConfig(azimuth_steps=120)
    origin, rot = world.vehicle.lidar_origin_world()
    via_scan = Lidar(world.client, cfg, np.random.default_rng(4), s.heightmap)
    via_cast = Lidar(world.client, cfg, np.random.default_rng(4), s.heightmap)
    for first in (0, 12, 108):  # three sectors of 12 columns, the last one ending at column 119
        rays = via_cast.column_rays(first, 12)
        # beam-major: beam b, column c is ray b · 120 + c, so beam 1 starts 120 rays on from beam 0
        assert rays[12] - rays[0] == 120 and len(rays) == 64 * 12
        scan = via_scan.scan_rays(origin, rot, 0, rays)
        cast = via_cast.cast_rays(origin, rot, rays)
        # the scan holds the cast's float64 ranges rounded once to float32; the other columns are NaN
        assert np.array_equal(scan.ranges_m[:, first:first + 12], cast.reshape(64, 12).astype(np.float32),
                              equal_nan=True)
        assert np.isnan(np.delete(scan.ranges_m, np.s_[first:first + 12], axis=1)).all()
        assert np.isfinite(cast).sum() > 0.5 * len(rays)  # most of them see the rough ground


def test_the_swept_points_are_the_directions_times_the_float32_ranges(rough_world):
    """The sweep's points (``points_of``), axis by axis: the same float32 values as the (n, 3) float64 product
    rounded once."""
    s, world = rough_world
    lidar = Lidar(world.client, LidarConfig(azimuth_steps=120), np.random.default_rng(5), s.heightmap)
    origin, rot = world.vehicle.lidar_origin_world()
    ranges = lidar.scan(origin, rot, 0).ranges_m  # (64, 120) float32 with NaN no-returns
    expected = (lidar.directions_sensor * ranges.reshape(-1, 1)).astype(np.float32)
    got = lidar.points_of(ranges)
    assert got.dtype == np.float32 and got.shape == (64 * 120, 3)
    assert np.array_equal(got, expected, equal_nan=True)
