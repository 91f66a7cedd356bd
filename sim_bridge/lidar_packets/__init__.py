"""The simulated LiDAR on the wire: scans as Velodyne HDL-64E UDP data packets (docs/lidar_packets.md)."""

from sim_bridge.lidar_packets.encoder import DEFAULT_INTENSITY, encode_scan, packets_per_scan
from sim_bridge.lidar_packets.udp_sender import LidarUdpSender

__all__ = ["DEFAULT_INTENSITY", "LidarUdpSender", "encode_scan", "packets_per_scan"]
