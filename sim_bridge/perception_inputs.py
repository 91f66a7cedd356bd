"""What the simulated vehicle hands the map builder: the ego state (the mount: perception.ego_state).

The ego state is the simulator's ground truth (as the route follower's pose is), so `offroad sim`
records the maps of a perfect estimate; onboard, vehicle/runtime/perception_planner.py builds it from
the estimator's output instead.
"""

from __future__ import annotations

import numpy as np

from perception.ego_state import EgoState, SensorMount


def ego_from_truth(lidar_origin_world: np.ndarray, body_to_world: np.ndarray, velocity_world_mps: np.ndarray,
                   mount: SensorMount) -> EgoState:
    """Footprint = LiDAR origin minus the mount offset; velocity rotated into the map frame (yaw only)."""
    yaw = float(np.arctan2(body_to_world[1, 0], body_to_world[0, 0]))
    c, s = np.cos(yaw), np.sin(yaw)
    vx, vy = velocity_world_mps[0], velocity_world_mps[1]
    return EgoState.from_rotation(lidar_origin_world - body_to_world @ mount.translation_m, body_to_world,
                                  np.array([c * vx + s * vy, -s * vx + c * vy]))
