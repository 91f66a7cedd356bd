"""The simulated LiDAR on the wire: scans as Velodyne UDP data packets — the HDL-64E with evenly spaced
lasers, or an HDL-64E / VLP-16 / VLP-32C with a calibration file (docs/lidar_packets.md)."""

from sim_bridge.lidar_packets.calibrated import (
    CalibratedLidar,
    angles_only,
    encode_calibrated,
    encode_lidar_scan,
    ray_directions,
)
from sim_bridge.lidar_packets.encoder import DEFAULT_INTENSITY, encode_scan, packets_per_scan
from sim_bridge.lidar_packets.udp_sender import LidarUdpSender

__all__ = ["DEFAULT_INTENSITY", "CalibratedLidar", "LidarUdpSender", "angles_only", "encode_calibrated",
           "encode_lidar_scan", "encode_scan", "packets_per_scan", "ray_directions"]
