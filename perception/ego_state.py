"""What the map builder needs to know of the vehicle: its pose, velocity and where the LiDAR sits."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


class MapInputError(ValueError):
    """A malformed input to the map builder (wrong shape, non-finite pose or velocity, a bad route)."""


@dataclass(frozen=True)
class EgoState:
    """The ego footprint (ground below the vehicle centre) in the world frame (local UTM, ENU).

    Angles are the body's roll, pitch, yaw (ZYX: R_world_body = Rz(yaw) Ry(pitch) Rx(roll)); the
    velocity is in the map frame (x along the heading, y left)."""

    position_m: np.ndarray  # (3,)
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    velocity_xy_mps: np.ndarray  # (2,)

    def __post_init__(self) -> None:
        values = {"position_m": np.asarray(self.position_m, dtype=np.float64),
                  "velocity_xy_mps": np.asarray(self.velocity_xy_mps, dtype=np.float64)}
        for name, shape in (("position_m", (3,)), ("velocity_xy_mps", (2,))):
            if values[name].shape != shape:
                raise MapInputError(f"ego {name} must have shape {shape}, got {values[name].shape}")
            object.__setattr__(self, name, values[name])
        for name in ("position_m", "roll_rad", "pitch_rad", "yaw_rad", "velocity_xy_mps"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise MapInputError(f"ego {name} is not finite: {getattr(self, name)}")

    @classmethod
    def from_rotation(cls, position_m, body_to_world: np.ndarray, velocity_xy_mps) -> "EgoState":
        """From a body -> world rotation matrix (ZYX angles; pitch within ±90°)."""
        r = np.asarray(body_to_world, dtype=np.float64)
        return cls(np.asarray(position_m, dtype=np.float64), float(np.arctan2(r[2, 1], r[2, 2])),
                   float(np.arcsin(np.clip(-r[2, 0], -1.0, 1.0))), float(np.arctan2(r[1, 0], r[0, 0])),
                   np.asarray(velocity_xy_mps, dtype=np.float64))


@dataclass(frozen=True)
class SensorMount:
    """The LiDAR in the body frame: its origin relative to the footprint and its axes (sensor -> body)."""

    translation_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))

    def __post_init__(self) -> None:
        t = np.asarray(self.translation_m, dtype=np.float64)
        r = np.asarray(self.rotation, dtype=np.float64)
        if t.shape != (3,) or not np.all(np.isfinite(t)):
            raise MapInputError(f"sensor mount translation must be 3 finite numbers, got {t}")
        if r.shape != (3, 3) or not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise MapInputError(f"sensor mount rotation must be a 3 × 3 rotation matrix, got {r.tolist()}")
        object.__setattr__(self, "translation_m", t)
        object.__setattr__(self, "rotation", r)


def lidar_mount(geometry) -> SensorMount:
    """The LiDAR on the vehicle (a ``VehicleGeometry``): ``lidar_forward_m`` ahead of the footprint,
    ``lidar_height_m`` above it (at rest), axes = body."""
    return SensorMount(np.array([geometry.lidar_forward_m, 0.0, geometry.lidar_height_m]))


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
