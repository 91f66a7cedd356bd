"""The chassis's ground truth, shared by the pybullet vehicle and the kinematic one (no physics engine imported)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class VehicleTruth:
    """Ground truth of the chassis (world frame), never shown to the vehicle's own software."""

    position_m: np.ndarray  # (3,) chassis origin
    quaternion_xyzw: np.ndarray  # (4,)
    rpy_rad: np.ndarray  # (3,) roll, pitch, yaw
    velocity_mps: np.ndarray  # (3,) world
    angular_velocity_radps: np.ndarray  # (3,) world
    track_speed_left_mps: float  # measured from the wheel spin
    track_speed_right_mps: float
