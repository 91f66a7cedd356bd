"""What the simulated vehicle hands the map builder: the LiDAR mount and the ego state.

At this stage the ego state is the simulator's ground truth (as for the route follower); the
vehicle runtime of a later issue replaces it with the estimator's output.
"""

from __future__ import annotations

import numpy as np

from perception.ego_state import EgoState, SensorMount
from vehicle.config.vehicle_config import VehicleGeometry


def lidar_mount(geometry: VehicleGeometry) -> SensorMount:
    """The LiDAR above the footprint: ``lidar_forward_m`` ahead, ``lidar_height_m`` up (at rest), axes = body."""
    return SensorMount(np.array([geometry.lidar_forward_m, 0.0, geometry.lidar_height_m]))


def ego_from_truth(lidar_origin_world: np.ndarray, body_to_world: np.ndarray, velocity_world_mps: np.ndarray,
                   mount: SensorMount) -> EgoState:
    """Footprint = LiDAR origin minus the mount offset; velocity rotated into the map frame (yaw only)."""
    yaw = float(np.arctan2(body_to_world[1, 0], body_to_world[0, 0]))
    c, s = np.cos(yaw), np.sin(yaw)
    vx, vy = velocity_world_mps[0], velocity_world_mps[1]
    return EgoState.from_rotation(lidar_origin_world - body_to_world @ mount.translation_m, body_to_world,
                                  np.array([c * vx + s * vy, -s * vx + c * vy]))
