"""The simulator as a calibrated VLP-32C / VLP-16 on the ramp scenario: its points survive the packets.
Tolerance as in test_calibrated_models (res / 2 + r · 1.3e-4 rad + 0.1 mm; at 100 m with the VLP-32C's
4 mm unit: 2 mm + 13 mm + 0.1 mm)."""

import numpy as np
import pytest

from sim_bridge.lidar_packets import CalibratedLidar, encode_scan
from sim_bridge.sim_config import LidarConfig, SimConfig, TerrainConfig
from sim_bridge.terrain.registry import make_scenario
from sim_bridge.world.physics_world import PhysicsWorld
from tests.pointcloud.conftest import SCAN_STAMP_NS
from vehicle.pointcloud.laser_calibration import LaserCalibration
from vehicle.pointcloud.velodyne_stream import VelodyneStreamDecoder

STEPS = 720  # 0.5° columns: 30 VLP-16 packets, 60 VLP-32C packets


@pytest.fixture(scope="module")
def calibrated_scans():
    s = make_scenario("ramp", seed=1, extent_m=120.0)
    out = {}
    with PhysicsWorld(s, SimConfig(terrain=TerrainConfig(extent_m=120.0))) as world:
        origin, rot = world.vehicle.lidar_origin_world()
        for model in ("vlp16", "vlp32c"):
            cal = LaserCalibration.bundled(model)
            cfg = LidarConfig(beams=cal.n_lasers, azimuth_steps=STEPS)
            lidar = CalibratedLidar(world.client, cfg, cal, np.random.default_rng(8), s.heightmap)
            out[model] = (cal, cfg, lidar.scan(origin, rot, SCAN_STAMP_NS))
    return out


@pytest.mark.parametrize("model", ["vlp16", "vlp32c"])
def test_the_calibrated_simulator_round_trips(calibrated_scans, model):
    cal, cfg, scan = calibrated_scans[model]
    assert scan.valid.mean() > 0.3  # the ramp is in view: a good part of the rays hit
    packets = encode_scan(scan, cfg, scan.stamp_ns, calibration=cal)
    dec = VelodyneStreamDecoder(cal, STEPS)
    for p in packets:
        dec.add_packet(p)
    (rev,) = dec.pop_revolutions()
    want, got = scan.points_sensor, rev.points_sensor
    assert np.array_equal(np.isnan(got[:, 0]), np.isnan(want[:, 0]))
    ok = scan.valid
    r = np.linalg.norm(want[ok], axis=1)
    err = np.linalg.norm(got[ok] - want[ok], axis=1)
    assert np.all(err <= cal.distance_resolution_m / 2 + r * 1.3e-4 + 1e-4)


def test_a_calibrated_lidar_needs_the_calibrations_laser_count():
    cal = LaserCalibration.bundled("vlp16")
    with pytest.raises(ValueError, match="beams = 64, the vlp16 calibration has 16 lasers"):
        CalibratedLidar(None, LidarConfig(), cal, np.random.default_rng(0), None)
