"""What the project's own HDL-64E decoder knows about the sensor: the elevation of each laser and the grid.

The vertical angle only (the simulator's LiDAR has no other error), and the number of azimuth
columns of the organised output; laser index = ring = row. A real sensor's calibration file (an
HDL-64E db.xml, a VLP's YAML, with rotational, distance and offset corrections and lasers in no
elevation order) is a ``LaserCalibration`` decoded by ``VelodyneStreamDecoder`` instead
(docs/lidar_packets.md "Models").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vehicle.pointcloud.hdl64_packet import LASERS


@dataclass(frozen=True)
class Hdl64Calibration:
    elevation_rad: np.ndarray  # (64,) float64, elevation of laser i (ring i), up positive
    azimuth_steps: int  # columns of the organised output over one revolution

    def __post_init__(self) -> None:
        el = np.asarray(self.elevation_rad, dtype=np.float64)
        if el.shape != (LASERS,):
            raise ValueError(f"elevation_rad must hold {LASERS} angles (one per laser), got shape {el.shape}")
        if not np.all(np.isfinite(el)) or np.any(np.abs(el) >= np.pi / 2):
            raise ValueError("elevation_rad must be finite and inside (−π/2, π/2)")
        if not 6 <= int(self.azimuth_steps) <= 36000:
            raise ValueError(f"azimuth_steps must be in [6, 36000] (0.01° packet resolution), got {self.azimuth_steps}")
        el.setflags(write=False)
        object.__setattr__(self, "elevation_rad", el)
        object.__setattr__(self, "azimuth_steps", int(self.azimuth_steps))

    @classmethod
    def evenly_spaced(cls, upper_fov_deg: float, lower_fov_deg: float, azimuth_steps: int) -> "Hdl64Calibration":
        """Lasers evenly from ``upper_fov_deg`` (laser 0) to ``lower_fov_deg`` (laser 63), as the simulator's
        LiDAR (sim_bridge.sim_config.LidarConfig) lays them out."""
        return cls(np.deg2rad(np.linspace(upper_fov_deg, lower_fov_deg, LASERS)), azimuth_steps)

    @property
    def points_per_frame(self) -> int:
        return LASERS * self.azimuth_steps
