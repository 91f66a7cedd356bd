"""The onboard LiDAR's configuration and the one factory that turns it into a ``PointCloudSource``
(docs/lidar_packets.md "Configuration").

Two decoding paths (decision):
- ``model = "hdl64e"`` with no ``calibration_file``: the project's own HDL-64E decoder
  (``Hdl64Decoder``) with 64 lasers evenly from ``upper_fov_deg`` to ``lower_fov_deg`` — exactly the
  simulator's idealised sensor, bit-for-bit tested against its encoder, no third-party code in the loop;
- any other case (a vendor calibration file for the HDL-64E, the VLP-16, the VLP-32C, last or dual
  return): ``VelodyneStreamDecoder``, velodyne-decoder applying the file's every correction. A VLP
  without a file uses velodyne-decoder's bundled calibration for the model.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import pydantic
from pydantic import Field

from foundation.config import StrictModel
from vehicle.pointcloud.hdl64_calibration import Hdl64Calibration
from vehicle.pointcloud.hdl64_decoder import Hdl64Decoder
from vehicle.pointcloud.laser_calibration import LaserCalibration, load_calibration
from vehicle.pointcloud.velodyne_stream import VelodyneStreamDecoder


class LidarConfig(StrictModel):
    """``[lidar]``: which sensor, how it is calibrated, where its packets arrive, what is recorded."""

    source: Literal["none", "udp"] = Field(
        "none", description="none: no LiDAR (route-only planning); udp: Velodyne data packets on host:port")
    model: Literal["hdl64e", "vlp16", "vlp32c"] = Field(
        "hdl64e", description="the sensor: Velodyne HDL-64E (S2/S3), VLP-16 (Puck) or VLP-32C")
    calibration_file: str | None = Field(
        None, min_length=1, max_length=4096,
        description="the vendor's per-laser calibration: a velodyne-decoder / ROS .yml (or .yaml), or an "
                    "HDL-64E db.xml. None: the HDL-64E's evenly spaced lasers from upper_fov_deg to lower_fov_deg "
                    "(the simulator's sensor), velodyne-decoder's bundled file for a VLP")
    return_mode: Literal["strongest", "last", "dual"] = Field(
        "strongest", description="which return the frames carry; must match what the sensor is set to send "
                                 "(strongest / last also select from a dual-return stream; dual: VLPs only)")
    host: str = Field(
        "127.0.0.1", min_length=1, max_length=253, pattern=r"^[A-Za-z0-9.:\-]+$",
        description="address to bind: 127.0.0.1 hears only this computer (the simulator); a real sensor on "
                    "the vehicle network needs 0.0.0.0 or the address of the interface it is wired to")
    port: int = Field(2368, ge=0, le=65535,
                      description="UDP port of the data packets (Velodyne default 2368; 0: a free one, the source's .port)")
    azimuth_steps: int = Field(
        1024, ge=16, le=36000,
        description="columns of the organised frame over one revolution (HDL-64E at 10 Hz ≈ 2083 firings, "
                    "VLP-16 ≈ 1808, VLP-32C ≈ 1808; the simulator sends exactly this many)")
    upper_fov_deg: float = Field(2.0, ge=-30.0, le=45.0, description="HDL-64E without a file: laser 0's elevation")
    lower_fov_deg: float = Field(-24.8, ge=-60.0, le=30.0, description="HDL-64E without a file: laser 63's elevation")
    min_column_fraction: float = Field(
        0.5, gt=0.0, le=1.0, description="a revolution with fewer of its columns than this is dropped (counted)")
    max_packet_gap_us: int = Field(
        20_000, ge=1_000, le=1_000_000, description="a gap between packet time stamps longer than this ends a revolution")
    record_packets: bool = Field(
        False, description="write every UDP payload with its receive time to the run log (/lidar/packets), so "
                           "`offroad maps` can rebuild the maps later (≈ 2.8 MB/s before compression at 10 Hz)")

    @pydantic.model_validator(mode="after")
    def _consistent(self) -> "LidarConfig":
        if self.lower_fov_deg >= self.upper_fov_deg:
            raise ValueError(f"lower_fov_deg ({self.lower_fov_deg}) must be below upper_fov_deg ({self.upper_fov_deg})")
        if self.model == "hdl64e" and self.return_mode == "dual":
            raise ValueError("return_mode dual is decoded for the VLP-16 / VLP-32C only; the HDL-64E takes "
                             "strongest or last (what its single-return setting sends)")
        suffix = None if self.calibration_file is None else Path(self.calibration_file).suffix.lower()
        if suffix is not None and suffix not in (".yml", ".yaml", ".xml"):
            raise ValueError(f"calibration_file {self.calibration_file!r} must be a .yml/.yaml or an HDL-64E db.xml")
        return self

    @property
    def uses_own_decoder(self) -> bool:
        """True: the project's ``Hdl64Decoder`` (HDL-64E, evenly spaced, no file)."""
        return self.model == "hdl64e" and self.calibration_file is None


def lidar_calibration(config: LidarConfig) -> LaserCalibration:
    """The per-laser calibration the config names (raises ``CalibrationError`` naming the file)."""
    if config.uses_own_decoder:
        return LaserCalibration.evenly_spaced("hdl64e", config.upper_fov_deg, config.lower_fov_deg)
    return load_calibration(config.model, config.calibration_file)


def packet_decoder(config: LidarConfig, calibration: LaserCalibration | None = None):
    """The pure packet decoder for ``config`` (``Hdl64Decoder`` or ``VelodyneStreamDecoder``); both have
    ``add_packet(payload)``, ``pop_revolutions()`` and ``counters``. ``calibration``: a recorded one
    (replay) instead of the file the config names."""
    if config.uses_own_decoder:
        return Hdl64Decoder(Hdl64Calibration.evenly_spaced(config.upper_fov_deg, config.lower_fov_deg,
                                                           config.azimuth_steps),
                            config.min_column_fraction, config.max_packet_gap_us)
    cal = calibration if calibration is not None else lidar_calibration(config)
    return VelodyneStreamDecoder(cal, config.azimuth_steps, config.return_mode, config.min_column_fraction,
                                 config.max_packet_gap_us)
