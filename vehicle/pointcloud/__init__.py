"""Point clouds into the onboard process: the source interface, and HDL-64E packets over UDP (docs/lidar_packets.md)."""

from vehicle.pointcloud.hdl64_calibration import Hdl64Calibration
from vehicle.pointcloud.hdl64_decoder import Hdl64Decoder, Hdl64Revolution, PacketStatus
from vehicle.pointcloud.inprocess_source import InProcessPointCloudSource
from vehicle.pointcloud.source import PointCloudFrame, PointCloudSource, PointCloudStats
from vehicle.pointcloud.udp_source import UdpPointCloudSource

__all__ = ["Hdl64Calibration", "Hdl64Decoder", "Hdl64Revolution", "InProcessPointCloudSource", "PacketStatus",
           "PointCloudFrame", "PointCloudSource", "PointCloudStats", "UdpPointCloudSource"]
