"""A light vehicle model of the simulator's own: skid-steer kinematics on the scenario's height map, no physics
engine — for a host where pybullet cannot keep real time (the user-mode Linux guest of the SocketCAN tier, where
memory-heavy work is 10–25× slower).

Each track follows its command through the drive's first-order lag (``[drive] lag_s``); the body moves at the
tracks' mean speed along its heading and turns at their difference over the gauge, without slip. It sits on the
terrain: a plane fitted by least squares to the triangulated surface under its two tracks (five points along each
track's length) gives its height, pitch and roll — the tracks' contact averages the small bumps a single point
would follow. Velocities and angular rates are the
differences of successive poses (taken once a control cycle, when the truth is read), so the simulator's IMU, GNSS and odometry (sim_bridge/sensors/) measure it as
they measure the pybullet vehicle. ``KinematicWorld`` has the interface of ``PhysicsWorld`` that
``SimulatedVehicle`` uses (``vehicle.truth()``, ``step(left, right)``, ``rotation``, ``close``); it has no
LiDAR.
"""

from __future__ import annotations

import math

import numpy as np

from sim_bridge.sim_config import SimConfig
from sim_bridge.terrain.scenario import Scenario
from sim_bridge.world.tracked_vehicle_truth import VehicleTruth


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """(x, y, z, w) of the rotation R = Rz(yaw) Ry(pitch) Rx(roll) (the convention pybullet reports)."""
    cr, sr, cp, sp = math.cos(roll / 2), math.sin(roll / 2), math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array([sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
                     cr * cp * cy + sr * sp * sy])


def rotation_from_quaternion(q: np.ndarray) -> np.ndarray:
    """The body -> world rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = (float(v) for v in q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


class KinematicTracks:
    def __init__(self, scenario: Scenario, config: SimConfig):
        g = config.vehicle.geometry
        self._heightmap = scenario.heightmap
        self._gauge_m, self._half_length_m = g.track_gauge_m, g.length_m / 2
        self._rest_height_m = g.ground_clearance_m + g.body_height_m / 2  # chassis origin above the ground
        self._dt_s, self._lag_s = config.physics.timestep_s, config.drive.lag_s
        along = np.linspace(-self._half_length_m, self._half_length_m, 5)
        self._contact_body = (np.tile(along, 2), np.repeat([g.track_gauge_m / 2, -g.track_gauge_m / 2], 5))
        self._contact_fit = np.linalg.pinv(np.column_stack([np.ones(10), *self._contact_body]))  # (3, 10) least squares
        s = scenario.start
        self.x_m, self.y_m, self.yaw_rad = float(s.x_m), float(s.y_m), float(s.yaw_rad)
        self.left_mps = self.right_mps = 0.0
        self._pose = self._terrain_pose()
        self._rates = (np.zeros(3), np.zeros(3))  # world velocity, world angular velocity
        self._steps_since_pose = 0  # the terrain pose is taken when the truth is read, once a control cycle

    def command(self, left_mps: float, right_mps: float) -> None:
        dt = self._dt_s
        a = 1.0 if self._lag_s <= 0 else dt / (self._lag_s + dt)
        self.left_mps += a * (left_mps - self.left_mps)
        self.right_mps += a * (right_mps - self.right_mps)
        v = (self.left_mps + self.right_mps) / 2
        self.yaw_rad += (self.right_mps - self.left_mps) / self._gauge_m * dt
        self.x_m += v * math.cos(self.yaw_rad) * dt
        self.y_m += v * math.sin(self.yaw_rad) * dt
        self._steps_since_pose += 1

    def truth(self) -> VehicleTruth:
        if self._steps_since_pose:
            elapsed = self._steps_since_pose * self._dt_s
            before, self._pose = self._pose, self._terrain_pose()
            velocity = (self._pose[0] - before[0]) / elapsed
            d_rpy = (self._pose[1] - before[1] + math.pi) % (2 * math.pi) - math.pi
            self._rates = (velocity, d_rpy / elapsed)  # small-angle: the Euler rates stand for the body's rates
            self._steps_since_pose = 0
        position, rpy = self._pose
        velocity, rates = self._rates
        return VehicleTruth(position_m=position.copy(), quaternion_xyzw=quaternion_from_rpy(*rpy),
                            rpy_rad=rpy.copy(), velocity_mps=velocity.copy(), angular_velocity_radps=rates.copy(),
                            track_speed_left_mps=self.left_mps, track_speed_right_mps=self.right_mps)

    def _terrain_pose(self) -> tuple[np.ndarray, np.ndarray]:
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        bx, by = self._contact_body
        h = self._heightmap.height_at(self.x_m + bx * c - by * s, self.y_m + bx * s + by * c)
        z0, dz_dx, dz_dy = self._contact_fit @ np.where(np.isfinite(h), h, 0.0)  # z = z0 + a x_b + b y_b
        pitch = -math.atan(dz_dx)  # nose down positive (the body's y axis points left): rising ahead is negative
        roll = math.atan(dz_dy)  # left side up positive
        return np.array([self.x_m, self.y_m, z0 + self._rest_height_m]), np.array([roll, pitch, self.yaw_rad])


class KinematicWorld:
    """``PhysicsWorld``'s interface over ``KinematicTracks``."""

    def __init__(self, scenario: Scenario, config: SimConfig):
        self.scenario, self.config = scenario, config
        self.dt_s = config.physics.timestep_s
        self.vehicle = KinematicTracks(scenario, config)

    def step(self, left_mps: float, right_mps: float) -> None:
        self.vehicle.command(left_mps, right_mps)

    @staticmethod
    def rotation(quaternion_xyzw: np.ndarray) -> np.ndarray:
        return rotation_from_quaternion(quaternion_xyzw)

    def close(self) -> None:
        pass
