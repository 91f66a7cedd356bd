"""The tracked vehicle in pybullet, commanded by left/right track speed.

Skid-steer: all road wheels of a side spin at that track's speed (through TrackDrive: acceleration
limit and lag); turning drags the wheels sideways, resisted by their lateral friction. The ratio of
lateral to longitudinal wheel friction (PhysicsConfig.lateral_friction_ratio) is the slip
calibration: with the default the yaw rate on flat ground is within 20 % of the kinematic
(v_r − v_l)/B (tests/sim/test_tracked_vehicle.py measures it).

Low lateral wheel friction alone would let the body slide down side slopes, which real tracks
(grousers sunk into sand) do not. Side-slip of the *body centre* is therefore resisted separately,
by a damping force capped at a friction limit: in a pure turn the centre does not slip sideways, so
this resists sliding on slopes without changing the turning calibration. Pitch and roll come from
the sprung wheels on the terrain.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
from pybullet_utils.bullet_client import BulletClient

from foundation.vehicle_config import VehicleConfig
from sim_bridge.sim_config import DriveConfig, PhysicsConfig
from sim_bridge.terrain.scenario import StartPose
from sim_bridge.world.terrain_body import TERRAIN_COLLISION_GROUP
from sim_bridge.world.track_drive import TrackDrive
from sim_bridge.world.tracked_vehicle_truth import VehicleTruth
from sim_bridge.world.vehicle_urdf import SLIDER_MASS_KG, WHEEL_MASS_FRACTION, vehicle_urdf, wheel_centre_z

VEHICLE_COLLISION_GROUP = 0x2
GRAVITY_MPS2 = 9.81


class TrackedVehicle:
    def __init__(self, client: BulletClient, config: VehicleConfig, physics: PhysicsConfig, drive: DriveConfig,
                 start: StartPose, ground_z_m: float, ground_roll_pitch_rad: tuple[float, float] = (0.0, 0.0)):
        self._client = client
        self.geometry = config.geometry
        self.limits = config.limits
        self._physics = physics
        g = self.geometry
        with tempfile.TemporaryDirectory() as tmp:
            urdf = Path(tmp) / "tracked_vehicle.urdf"
            urdf.write_text(vehicle_urdf(g, physics.suspension_travel_m))
            # Spawned aligned with the ground plane under the start, just above its rest height.
            roll, pitch = ground_roll_pitch_rad
            quat = client.getQuaternionFromEuler([roll, pitch, start.yaw_rad])
            up = np.array(client.getMatrixFromQuaternion(quat)).reshape(3, 3)[:, 2]
            rest_height = -wheel_centre_z(g) + g.road_wheel_radius_m + 0.05
            self.body = client.loadURDF(
                str(urdf), basePosition=(np.array([start.x_m, start.y_m, ground_z_m]) + up * rest_height).tolist(),
                baseOrientation=quat, flags=client.URDF_USE_INERTIA_FROM_FILE,
            )
        self._suspension, self._left_wheels, self._right_wheels = [], [], []
        for j in range(client.getNumJoints(self.body)):
            name = client.getJointInfo(self.body, j)[1].decode()
            if name.startswith("suspension_"):
                self._suspension.append(j)
            elif name.startswith("wheel_"):
                link = client.getJointInfo(self.body, j)[12].decode()
                (self._left_wheels if "_left_" in link else self._right_wheels).append(j)
        self._wheels = self._left_wheels + self._right_wheels
        client.setJointMotorControlArray(self.body, self._suspension, client.VELOCITY_CONTROL,
                                         forces=[0.0] * len(self._suspension))
        for link in range(-1, client.getNumJoints(self.body)):
            client.setCollisionFilterGroupMask(self.body, link, VEHICLE_COLLISION_GROUP, TERRAIN_COLLISION_GROUP)
        client.changeDynamics(self.body, -1, lateralFriction=0.3)
        for j in self._wheels:
            # Link frame of a wheel: y is its spin axis, so [1, ratio, 1] scales the lateral friction.
            client.changeDynamics(self.body, j, lateralFriction=physics.track_friction,
                                  anisotropicFriction=[1.0, physics.lateral_friction_ratio, 1.0],
                                  rollingFriction=0.0, spinningFriction=0.0)
        n = len(self._wheels)
        sprung = g.mass_kg - n * (WHEEL_MASS_FRACTION * g.mass_kg + SLIDER_MASS_KG)
        self._preload_n = sprung * GRAVITY_MPS2 / n
        self.drive = TrackDrive(self.limits.max_track_speed_mps, self.limits.max_accel_mps2, drive.lag_s)
        self._max_torque = drive.max_wheel_torque_nm
        self._api = _BoundCalls(client)

    def command(self, left_mps: float, right_mps: float, dt_s: float) -> None:
        """Set this physics step's track speed command (through the drive model) and suspension forces."""
        c = self._api
        left, right = self.drive.step(left_mps, right_mps, dt_s)
        r = self.geometry.road_wheel_radius_m
        targets = [left / r] * len(self._left_wheels) + [right / r] * len(self._right_wheels)
        c.setJointMotorControlArray(self.body, self._wheels, c.VELOCITY_CONTROL, targetVelocities=targets,
                                    forces=[self._max_torque] * len(self._wheels))
        states = c.getJointStates(self.body, self._suspension)
        k, d = self._physics.suspension_stiffness_npm, self._physics.suspension_damping_nspm
        travel = self._physics.suspension_travel_m
        forces = [-(self._preload_n + k * q + d * qd + _bump_stop(q, -travel / 2, travel, 20 * k)) for q, qd, *_ in states]
        c.setJointMotorControlArray(self.body, self._suspension, c.TORQUE_CONTROL, forces=forces)
        self._resist_side_slip()

    def _resist_side_slip(self) -> None:
        c = self._api
        _, quat = c.getBasePositionAndOrientation(self.body)
        lin, _ = c.getBaseVelocity(self.body)
        rot = np.array(c.getMatrixFromQuaternion(quat)).reshape(3, 3)
        lateral_axis, up_axis = rot[:, 1], rot[:, 2]  # body y and z in world
        v_lat = float(np.dot(lin, lateral_axis))
        m = self.geometry.mass_kg
        cap = self._physics.side_slip_friction * m * GRAVITY_MPS2 * max(up_axis[2], 0.0)
        force = -float(np.clip(self._physics.side_slip_damping_per_s * m * v_lat, -cap, cap))
        c.applyExternalForce(self.body, -1, [0.0, force, 0.0], [0.0, 0.0, 0.0], c.LINK_FRAME)

    def truth(self) -> VehicleTruth:
        c = self._api
        pos, quat = c.getBasePositionAndOrientation(self.body)
        lin, ang = c.getBaseVelocity(self.body)
        r = self.geometry.road_wheel_radius_m
        spins = [s[1] for s in c.getJointStates(self.body, self._wheels)]
        nl = len(self._left_wheels)
        return VehicleTruth(
            position_m=np.array(pos), quaternion_xyzw=np.array(quat),
            rpy_rad=np.array(c.getEulerFromQuaternion(quat)),
            velocity_mps=np.array(lin), angular_velocity_radps=np.array(ang),
            track_speed_left_mps=float(np.mean(spins[:nl]) * r),
            track_speed_right_mps=float(np.mean(spins[nl:]) * r),
        )

    def lidar_origin_world(self) -> tuple[np.ndarray, np.ndarray]:
        """LiDAR origin (world) and the chassis rotation matrix (body -> world)."""
        c = self._api
        pos, quat = c.getBasePositionAndOrientation(self.body)
        rot = np.array(c.getMatrixFromQuaternion(quat)).reshape(3, 3)
        g = self.geometry
        # lidar_height_m is above ground at rest; the chassis centre rests at -wheel_centre_z + r.
        rest_centre = -wheel_centre_z(g) + g.road_wheel_radius_m
        offset = np.array([g.lidar_forward_m, 0.0, g.lidar_height_m - rest_centre])
        return np.array(pos) + rot @ offset, rot


class _BoundCalls:
    """The pybullet calls and constants a step uses, looked up on ``client`` once: a ``BulletClient``
    attribute is found and wrapped (its client id bound) anew on every access, ~1.5 µs each, and a 10 ms
    cycle makes ~30 of them. The calls are the very ones the client hands out."""

    NAMES = ("setJointMotorControlArray", "getJointStates", "getBasePositionAndOrientation", "getBaseVelocity",
             "getMatrixFromQuaternion", "getEulerFromQuaternion", "applyExternalForce", "VELOCITY_CONTROL",
             "TORQUE_CONTROL", "LINK_FRAME")

    def __init__(self, client: BulletClient):
        for name in self.NAMES:
            setattr(self, name, getattr(client, name))


def _bump_stop(q: float, lower: float, upper: float, stiffness: float) -> float:
    """Stiff spring force beyond the suspension travel (pybullet does not enforce these joint limits)."""
    if q > upper:
        return stiffness * (q - upper)
    if q < lower:
        return stiffness * (q - lower)
    return 0.0


def yaw_of(quaternion_xyzw: np.ndarray) -> float:
    x, y, z, w = quaternion_xyzw
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
