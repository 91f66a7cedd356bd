"""Sends a scan's Velodyne packets (HDL-64E, or a given calibration's model) as UDP datagrams, as the
sensor does (to port 2368 by default).

Two modes:
- paced (``revolution_period_s`` given, e.g. 0.1 at 10 Hz): packets spread evenly over the period,
  as a spinning sensor emits them (171 packets at 10 Hz: one every 585 µs). ``send`` blocks for the
  period, so run it in the simulator's own sender thread.
- burst (None): all packets at once. Cheapest for tests and faster-than-real-time simulation; the
  receiver's socket buffer must hold a revolution (~206 kB of payload, ~400 kB of kernel
  accounting on loopback): ``UdpPointCloudSource`` asks for 8 MiB (capped by net.core.rmem_max).
Unconnected ``sendto``: with nobody listening the datagrams are lost, as a real sensor's are.
"""

from __future__ import annotations

import socket
import time

from sim_bridge.lidar_packets.encoder import encode_scan
from sim_bridge.sensors.lidar import LidarScan
from sim_bridge.sim_config import LidarConfig
from vehicle.pointcloud.hdl64_packet import DEFAULT_PORT
from vehicle.pointcloud.laser_calibration import LaserCalibration


class LidarUdpSender:
    def __init__(self, host: str = "127.0.0.1", port: int = DEFAULT_PORT, revolution_period_s: float | None = None):
        if revolution_period_s is not None and not 0.0 < revolution_period_s <= 1.0:
            raise ValueError(f"revolution_period_s must be in (0, 1] s or None (burst), got {revolution_period_s}")
        if not 0 < port < 65536:
            raise ValueError(f"port must be in [1, 65535], got {port}")
        self.address = (host, port)
        self.revolution_period_s = revolution_period_s
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.packets_sent = 0

    def send(self, packets: list[bytes]) -> int:
        """Send one revolution's packets (paced or burst, see the module docstring); returns bytes sent."""
        sent = 0
        gap_ns = 0 if self.revolution_period_s is None else int(self.revolution_period_s * 1e9 / max(1, len(packets)))
        t0 = time.monotonic_ns()
        for i, payload in enumerate(packets):
            if gap_ns:
                wait_ns = t0 + i * gap_ns - time.monotonic_ns()
                if wait_ns > 0:
                    time.sleep(wait_ns / 1e9)
            sent += self._socket.sendto(payload, self.address)
            self.packets_sent += 1
        return sent

    def send_scan(self, scan: LidarScan, config: LidarConfig, calibration: LaserCalibration | None = None) -> int:
        """Encode ``scan`` (stamped with ``scan.stamp_ns``; ``calibration``: see ``encode_scan``) and send it;
        returns bytes sent."""
        return self.send(encode_scan(scan, config, scan.stamp_ns, calibration=calibration))

    def close(self) -> None:
        self._socket.close()

    def __enter__(self) -> "LidarUdpSender":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
