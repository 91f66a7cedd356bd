"""Point clouds into the onboard process: the source interface, and Velodyne packets over UDP — the
HDL-64E, VLP-16 and VLP-32C with the vendor's calibration (docs/lidar_packets.md)."""

from vehicle.pointcloud.configured_source import point_cloud_source
from vehicle.pointcloud.hdl64_calibration import Hdl64Calibration
from vehicle.pointcloud.hdl64_decoder import Hdl64Decoder, Hdl64Revolution, PacketStatus
from vehicle.pointcloud.inprocess_source import InProcessPointCloudSource
from vehicle.pointcloud.laser_calibration import CalibrationError, LaserCalibration, load_calibration
from vehicle.pointcloud.lidar_config import LidarConfig, lidar_calibration, packet_decoder
from vehicle.pointcloud.source import PointCloudFrame, PointCloudSource, PointCloudStats
from vehicle.pointcloud.udp_source import UdpPointCloudSource
from vehicle.pointcloud.velodyne_stream import VelodyneStreamDecoder

__all__ = ["CalibrationError", "Hdl64Calibration", "Hdl64Decoder", "Hdl64Revolution", "InProcessPointCloudSource",
           "LaserCalibration", "LidarConfig", "PacketStatus", "PointCloudFrame", "PointCloudSource",
           "PointCloudStats", "UdpPointCloudSource", "VelodyneStreamDecoder", "lidar_calibration",
           "load_calibration", "packet_decoder", "point_cloud_source"]
