"""The onboard point-cloud source of a ``[lidar]`` configuration: the sensor's decoder with its calibration
behind a bound UDP socket, and, where the configuration asks, every packet recorded to the run log."""

from __future__ import annotations

import time
from collections.abc import Callable

from vehicle.pointcloud.lidar_config import LidarConfig, lidar_calibration, packet_decoder
from vehicle.pointcloud.packet_channel import PacketRecorder
from vehicle.pointcloud.source import PointCloudSource
from vehicle.pointcloud.udp_source import UdpPointCloudSource


def point_cloud_source(config: LidarConfig, log=None,
                       clock_ns: Callable[[], int] = time.monotonic_ns) -> PointCloudSource | None:
    """The onboard source for ``config``: None for ``source = "none"``; for "udp" a bound, receiving
    ``UdpPointCloudSource``. With ``record_packets`` and a ``log`` (vehicle.logging.RuntimeLog), the
    configuration and calibration are written once now and every payload as it arrives, stamped with
    ``clock_ns()`` (the log's clock). Raises at start-up, before anything moves: ``CalibrationError``
    (bad file), ``OSError`` (address cannot be bound)."""
    if config.source == "none":
        return None
    calibration = lidar_calibration(config)
    decoder = packet_decoder(config, calibration)
    recorder = None
    if config.record_packets and log is not None:
        recorder = PacketRecorder(log)
        recorder.write_config(config, calibration, clock_ns())
    return UdpPointCloudSource(config.port, config.host, decoder=decoder,
                               on_packet=None if recorder is None else recorder.write_packet, clock_ns=clock_ns)
