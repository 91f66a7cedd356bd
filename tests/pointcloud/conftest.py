"""A simulated HDL-64-like scan of the ramp scenario (built once), and helpers to make one by hand."""

from __future__ import annotations

import numpy as np
import pytest

from sim_bridge.sensors.lidar import Lidar, LidarScan
from sim_bridge.sim_config import LidarConfig, SimConfig, TerrainConfig
from sim_bridge.terrain.registry import make_scenario
from sim_bridge.world.physics_world import PhysicsWorld
from vehicle.pointcloud.hdl64_calibration import Hdl64Calibration

SCAN_STAMP_NS = 5 * 3_600_000_000_000 + 1_234_500_000  # 05:00:01.2345 into the sensor clock's day


@pytest.fixture(scope="session")
def ramp_scans():
    """{azimuth_steps: (config, scan)} for 1024 (171 packets, none padded) and 1000 (167, last padded)."""
    s = make_scenario("ramp", seed=1, extent_m=120.0)
    out = {}
    with PhysicsWorld(s, SimConfig(terrain=TerrainConfig(extent_m=120.0))) as world:
        origin, rot = world.vehicle.lidar_origin_world()
        for steps in (1024, 1000):
            cfg = LidarConfig(azimuth_steps=steps)
            lidar = Lidar(world.client, cfg, np.random.default_rng(7), s.heightmap)
            out[steps] = (cfg, lidar.scan(origin, rot, SCAN_STAMP_NS))
    return out


def calibration_of(cfg: LidarConfig) -> Hdl64Calibration:
    return Hdl64Calibration.evenly_spaced(cfg.upper_fov_deg, cfg.lower_fov_deg, cfg.azimuth_steps)


def hand_scan(ranges_m: np.ndarray, stamp_ns: int = 0) -> LidarScan:
    """A LidarScan from a (64, N) range image (points are not used by the encoder)."""
    ranges = np.asarray(ranges_m, dtype=np.float32)
    n = ranges.size
    return LidarScan(stamp_ns, ranges, np.full((n, 3), np.nan, np.float32),
                     np.repeat(np.arange(64, dtype=np.uint8), ranges.shape[1]))
