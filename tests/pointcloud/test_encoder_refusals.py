"""Scans the HDL-64E format cannot carry are refused with the value named, never silently clipped."""

import numpy as np
import pytest

from sim_bridge.lidar_packets import encode_scan
from sim_bridge.lidar_packets.udp_sender import LidarUdpSender
from sim_bridge.sim_config import LidarConfig
from tests.pointcloud.conftest import hand_scan
from vehicle.pointcloud.hdl64_calibration import Hdl64Calibration


def test_refusals():
    cfg = LidarConfig(azimuth_steps=18)
    ok = np.full((64, 18), 5.0)
    with pytest.raises(ValueError, match="exactly 64 beams; LidarConfig.beams = 32"):
        encode_scan(hand_scan(np.full((32, 18), 5.0)), LidarConfig(beams=32, azimuth_steps=18), 0)
    with pytest.raises(ValueError, match="max_range_m = 150.0 exceeds"):
        encode_scan(hand_scan(ok), LidarConfig(azimuth_steps=18, max_range_m=150.0), 0)
    with pytest.raises(ValueError, match=r"shape \(64, 20\), LidarConfig says \(64, 18\)"):
        encode_scan(hand_scan(np.full((64, 20), 5.0)), cfg, 0)
    far = ok.copy()
    far[3, 7] = 131.08  # 65540 units > 65535
    with pytest.raises(ValueError, match="range 131.08.* at ring 3, column 7"):
        encode_scan(hand_scan(far), cfg, 0)
    near = ok.copy()
    near[5, 2] = 0.0009  # rounds to 0 units, which would read as "no return"
    with pytest.raises(ValueError, match="at ring 5, column 2"):
        encode_scan(hand_scan(near), cfg, 0)
    with pytest.raises(ValueError, match="stamp_ns must be ≥ 0"):
        encode_scan(hand_scan(ok), cfg, -5)
    with pytest.raises(ValueError, match=r"\(64, 18\) uint8 image"):
        encode_scan(hand_scan(ok), cfg, 0, intensity=np.zeros((64, 18), np.int32))
    with pytest.raises(ValueError, match="revolution_period_s"):
        LidarUdpSender(revolution_period_s=0.0)


def test_calibration_refusals():
    with pytest.raises(ValueError, match="64 angles"):
        Hdl64Calibration(np.zeros(32), 1024)
    with pytest.raises(ValueError, match="azimuth_steps must be in"):
        Hdl64Calibration(np.zeros(64), 40000)
    with pytest.raises(ValueError, match="finite"):
        Hdl64Calibration(np.full(64, np.nan), 1024)
