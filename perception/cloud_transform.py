"""Points from the sensor frame into the map frame, and between scans (ego-motion compensation).

map frame = the footprint with roll and pitch removed: p_map = Ry(pitch) Rx(roll) (R_mount p_s + t_mount).
world     = Rz(yaw) p_map + position.
"""

from __future__ import annotations

import numpy as np

from perception.ego_state import EgoState, MapInputError, SensorMount, rot_x, rot_y, rot_z


def sensor_to_map(points_sensor: np.ndarray, ego: EgoState, mount: SensorMount) -> np.ndarray:
    """The scan (N × 3, sensor frame) in the map frame as 3 × N float32 rows (x, y, z).

    Rows, not columns, because every later step works per coordinate and a contiguous row is several
    times faster to scan than a strided column. A non-finite coordinate makes all three of its
    point's map coordinates non-finite (NaN · 0 = NaN), so the point is dropped whole."""
    if not isinstance(points_sensor, np.ndarray) or points_sensor.ndim != 2 or points_sensor.shape[1] != 3:
        shape = getattr(points_sensor, "shape", type(points_sensor).__name__)
        raise MapInputError(f"point cloud must be an N × 3 array, got {shape}")
    if not np.issubdtype(points_sensor.dtype, np.floating):
        raise MapInputError(f"point cloud must hold floats, got dtype {points_sensor.dtype}")
    level = rot_y(ego.pitch_rad) @ rot_x(ego.roll_rad)
    m = (level @ mount.rotation).astype(np.float32)
    t = (level @ mount.translation_m).astype(np.float32)
    out = m @ points_sensor.astype(np.float32, copy=False).T
    out += t[:, None]
    return out


def map_to_world(xyz_map: np.ndarray, ego: EgoState) -> np.ndarray:
    """3 × N map-frame rows into the world frame (float64)."""
    return rot_z(ego.yaw_rad) @ xyz_map.astype(np.float64) + ego.position_m[:, None]


def world_to_map(xyz_world: np.ndarray, ego: EgoState) -> np.ndarray:
    """3 × N world rows into the map frame of ``ego`` (float32, like a scan)."""
    return (rot_z(ego.yaw_rad).T @ (xyz_world - ego.position_m[:, None])).astype(np.float32)


def route_to_map(route_world_xy: np.ndarray, ego: EgoState) -> np.ndarray:
    r = np.asarray(route_world_xy, dtype=np.float64)
    if r.ndim != 2 or r.shape[1] != 2 or len(r) < 2:
        raise MapInputError(f"route must be an M × 2 polyline with M ≥ 2, got shape {r.shape}")
    if not np.all(np.isfinite(r)):
        raise MapInputError(f"route holds {int(np.count_nonzero(~np.isfinite(r)))} non-finite coordinates")
    c, s = np.cos(ego.yaw_rad), np.sin(ego.yaw_rad)
    d = r - ego.position_m[:2]
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)
