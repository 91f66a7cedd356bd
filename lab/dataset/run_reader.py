"""What a run's logs hold for learning: the map stacks with the ego pose each was built at, and the
estimator's track — only what the vehicle records (never /ground_truth/*).

Channels read: /perception/maps (foxglove.Grid, protobuf), /perception/map_info (JSON, the ego state
the maps were built in — paired with its Grid by log time: the two are written together) and
/estimator/state (JSON, 100 Hz: the fused GNSS/IMU/odometry pose, the paper's "GNSS/IMU"). A file that
is not MCAP, that breaks off, or that lacks one of them, or a Grid without one of the four layers, is a
DatasetError naming the file and the channel.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from foxglove_schemas_protobuf.Grid_pb2 import Grid

from foundation.mcap.log_scan import scan_log
from lab.dataset.dataset_config import DatasetError
from perception.map_channels import MAP_INFO, MAPS, paired_map_records

ESTIMATOR = "/estimator/state"
REQUIRED_CHANNELS = (MAPS, MAP_INFO, ESTIMATOR)
# The paper's four input maps (§3.1): M_h elevation, M_r roughness, M_f the obstacles' artificial
# potential field, M_u the ego momentum — the Grid fields they are recorded as.
MAP_CHANNELS = ("elevation_m", "roughness_m2", "potential", "momentum")


@dataclass
class RunRecording:
    """One run, in log order. Maps: ``frames`` (N, 4, ny, nx) float32 with the ego pose (x, y, yaw, speed,
    yaw rate) each was built at; the estimator's track at its own rate (only initialised, healthy states)."""

    frame_stamp_ns: np.ndarray  # (N,) int64, the map stack's stamp
    frames: np.ndarray  # (N, 4, ny, nx) float32, MAP_CHANNELS
    frame_pose: np.ndarray  # (N, 3) x, y, yaw of the ego the maps were built at (world frame)
    cell_m: float
    origin_m: tuple[float, float]  # the grid's corner (x_min, y_min) in the ego frame of its stack
    track_stamp_ns: np.ndarray  # (M,) int64
    track: np.ndarray  # (M, 5) x, y, yaw (unwrapped), speed, yaw rate


def read_run(files) -> RunRecording:
    grids: dict[int, Grid] = {}
    infos: dict[int, dict] = {}
    track_t, track = [], []
    cell, origin = None, None
    for path in map(Path, files):
        def on_message(channel, message, path=path):
            try:
                if channel.topic == MAPS:
                    grids[message.log_time] = Grid.FromString(message.data)
                elif channel.topic == MAP_INFO:
                    infos[message.log_time] = json.loads(message.data)
                else:
                    s = json.loads(message.data)
                    if s.get("initialised") and s.get("healthy"):
                        track_t.append(int(s["stamp_ns"]))
                        track.append((s["x_m"], s["y_m"], s["yaw_rad"], s["speed_mps"], s["yaw_rate_radps"]))
            except Exception as exc:  # noqa: BLE001 - any undecodable message is named with its channel
                raise DatasetError(f"{path}: channel {channel.topic}: a message does not decode "
                                   f"({type(exc).__name__}: {exc})") from exc

        try:
            scan = scan_log(path, on_message, topics=REQUIRED_CHANNELS)
        except (OSError, ValueError) as exc:
            if isinstance(exc, DatasetError):
                raise
            raise DatasetError(f"{path}: not a readable MCAP log ({exc})") from exc
        if scan.truncated:
            raise DatasetError(f"{path}: the log breaks off ({scan.truncated}); it cannot be read to its end")
        missing = [c for c in REQUIRED_CHANNELS if c not in scan.channels]
        if missing:
            raise DatasetError(f"{path}: no channel {', '.join(missing)} (a dataset needs {', '.join(REQUIRED_CHANNELS)})")
    stamps, frames, poses = [], [], []
    for info, layers, grid in paired_map_records(grids, infos, MAP_CHANNELS, DatasetError, files[0]):
        if cell is None:
            cell = float(grid.cell_size.x)
            p, e = grid.pose.position, info["ego"]
            dx, dy = p.x - e["position_m"][0], p.y - e["position_m"][1]
            c, s = math.cos(e["yaw_rad"]), math.sin(e["yaw_rad"])
            origin = (c * dx + s * dy, -s * dx + c * dy)  # the world-frame corner seen from the ego
        frames.append(np.stack([layers[c] for c in MAP_CHANNELS]))
        e = info["ego"]
        stamps.append(int(info["stamp_ns"]))
        poses.append((e["position_m"][0], e["position_m"][1], e["yaw_rad"]))
    if not frames:
        raise DatasetError(f"{files[0]}: channel {MAPS} holds no map stack")
    t = np.asarray(track_t, dtype=np.int64)
    a = np.asarray(track, dtype=np.float64).reshape(-1, 5)
    order = np.argsort(t, kind="stable")
    t, a = t[order], a[order]
    if len(a):
        a[:, 2] = np.unwrap(a[:, 2])
    return RunRecording(np.asarray(stamps, dtype=np.int64), np.stack(frames).astype(np.float32),
                        np.asarray(poses, dtype=np.float64), cell, origin, t, a)
