"""One pybullet world (DIRECT mode): terrain tiles + the tracked vehicle, stepped at a fixed timestep."""

from __future__ import annotations

import math

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from sim_bridge.sim_config import SimConfig
from sim_bridge.terrain.heightmap import Heightmap
from sim_bridge.terrain.scenario import Scenario, StartPose
from sim_bridge.world.terrain_body import load_terrain
from sim_bridge.world.tracked_vehicle import GRAVITY_MPS2, TrackedVehicle

SETTLE_S = 1.0


def ground_roll_pitch(heightmap: Heightmap, start: StartPose, half_span_m: float = 2.0) -> tuple[float, float]:
    """Roll and pitch (rad) of the ground plane under the start pose, from heights ±half_span_m away."""
    c, s = math.cos(start.yaw_rad), math.sin(start.yaw_rad)
    x, y, d = start.x_m, start.y_m, half_span_m
    ahead = heightmap.height_at(x + c * d, y + s * d) - heightmap.height_at(x - c * d, y - s * d)
    left = heightmap.height_at(x - s * d, y + c * d) - heightmap.height_at(x + s * d, y - c * d)
    pitch = -math.atan2(float(ahead), 2 * d)  # REP-103: nose up is negative pitch
    roll = math.atan2(float(left), 2 * d)  # left side up is positive roll
    return (roll if math.isfinite(roll) else 0.0, pitch if math.isfinite(pitch) else 0.0)


class PhysicsWorld:
    """Owns the pybullet client. ``step(left, right)`` advances one timestep with that track command."""

    def __init__(self, scenario: Scenario, config: SimConfig):
        self.scenario = scenario
        self.config = config
        self.dt_s = config.physics.timestep_s
        self.client = BulletClient(connection_mode=pybullet.DIRECT)
        c = self.client
        c.setGravity(0, 0, -GRAVITY_MPS2)
        c.setPhysicsEngineParameter(fixedTimeStep=self.dt_s, numSolverIterations=config.physics.solver_iterations,
                                    numSubSteps=0, deterministicOverlappingPairs=1,
                                    # Pyramid (not cone) friction honours the wheels' anisotropic friction:
                                    # with cone friction, skid-steer turns stick for seconds.
                                    enableConeFriction=0)
        self.terrain_bodies = load_terrain(c, scenario.heightmap, config.physics.ground_friction,
                                           config.terrain.tile_samples)
        start = scenario.start
        ground = float(scenario.heightmap.height_at(start.x_m, start.y_m))
        self.steps = 0  # physics steps taken: a state read after the last one is still current
        self._step_simulation = c.stepSimulation  # bound once (a BulletClient attribute is looked up per access)
        self.vehicle = TrackedVehicle(c, config.vehicle, config.physics, config.drive, start, ground,
                                      ground_roll_pitch(scenario.heightmap, start))
        for _ in range(int(round(SETTLE_S / self.dt_s))):  # let the suspension settle before time starts
            self.step(0.0, 0.0)

    def step(self, left_mps: float, right_mps: float) -> None:
        self.vehicle.command(left_mps, right_mps, self.dt_s)
        self._step_simulation()
        self.steps += 1

    def rotation(self, quaternion_xyzw: np.ndarray) -> np.ndarray:
        """The body -> world rotation matrix of a chassis quaternion (pybullet's own conversion)."""
        return np.array(self.client.getMatrixFromQuaternion(list(quaternion_xyzw))).reshape(3, 3)

    def close(self) -> None:
        try:
            self.client.disconnect()
        except pybullet.error:
            pass

    def __enter__(self) -> "PhysicsWorld":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
