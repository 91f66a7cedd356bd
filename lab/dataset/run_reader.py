"""What a run's logs hold for learning: the map stacks with the ego pose each was built at, and the
estimator's track — only what the vehicle records (never /ground_truth/*).

Channels read: /perception/maps (foxglove.Grid, protobuf), /perception/map_info (JSON, the ego state
the maps were built in — paired with its Grid by log time: the two are written together) and
/estimator/state (JSON, 100 Hz: the fused GNSS/IMU/odometry pose, the paper's "GNSS/IMU"). A file that
is not MCAP, that breaks off, or that lacks one of them, or a Grid without one of the four layers, is a
DatasetError naming the file and the channel.

Who drove (drive_mode.py): VEHICLE_STATUS.DRIVE_MODE from /can/decoded/VEHICLE_STATUS, or, where the
run has none, from the raw frames on /can/rx; ``mode_source`` says which, None where the run has
neither — reading such a run is no error here (the recorded-future evaluation reads any log), the
dataset builder refuses it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from foxglove_schemas_protobuf.Grid_pb2 import Grid

from foundation.mcap.log_scan import scan_log
from lab.dataset.dataset_config import DatasetError
from lab.dataset.drive_mode import (
    DECODED_STATUS,
    RAW_RX,
    ModeTimeline,
    RawStatusReader,
    decoded_status_mode,
    status_hold_ns,
)
from perception.map_channels import MAP_INFO, MAPS, paired_map_records
from vehicle.runtime.log_records import PROTOCOL_TOPIC

ESTIMATOR = "/estimator/state"
CAN_PROTOCOL = PROTOCOL_TOPIC  # the run's CAN protocol, written once at start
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
    status_stamp_ns: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # (S,) valid VEHICLE_STATUS
    status_mode: tuple[str, ...] = ()  # (S,) its DRIVE_MODE name (drive_mode.MODE_NAMES, or "unknown")
    mode_source: str | None = None  # the channel DRIVE_MODE was read from; None: the run records none
    status_hold_ns: int | None = None  # how long a status holds on the run's own protocol (None: the built-in's)

    def mode_timeline(self, hold_ns: int) -> ModeTimeline:
        """The run's drive modes from its first to its last recorded instant (maps, track, status)."""
        stamps = [a[[0, -1]] for a in (self.frame_stamp_ns, self.track_stamp_ns, self.status_stamp_ns) if len(a)]
        both = np.concatenate(stamps)  # frames are never empty (read_run refuses a run without maps)
        return ModeTimeline.from_status(self.status_stamp_ns, self.status_mode, hold_ns,
                                        (int(both.min()), int(both.max())))


def read_run(files) -> RunRecording:
    """The recording of one run from its log files; a killed or damaged log is read up to its last complete
    record, past bytes that did not read (foundation/mcap/log_scan.py)."""
    lost = False
    grids: dict[int, Grid] = {}
    infos: dict[int, dict] = {}
    track_t, track = [], []
    status_t, status_m = [], []
    cell, origin = None, None
    raw_files = []
    protocols: list[dict] = []
    for path in map(Path, files):
        def on_message(channel, message, path=path):
            try:
                if channel.topic == MAPS:
                    grids[message.log_time] = Grid.FromString(message.data)
                elif channel.topic == MAP_INFO:
                    infos[message.log_time] = json.loads(message.data)
                elif channel.topic == DECODED_STATUS:
                    t, mode = decoded_status_mode(message.data)
                    status_t.append(t)
                    status_m.append(mode)
                elif channel.topic == CAN_PROTOCOL:
                    protocols.append(json.loads(message.data))
                else:
                    s = json.loads(message.data)
                    if s.get("initialised") and s.get("healthy"):
                        track_t.append(int(s["stamp_ns"]))
                        track.append((s["x_m"], s["y_m"], s["yaw_rad"], s["speed_mps"], s["yaw_rate_radps"]))
            except Exception as exc:  # noqa: BLE001 - any undecodable message is named with its channel
                raise DatasetError(f"{path}: channel {channel.topic}: a message does not decode "
                                   f"({type(exc).__name__}: {exc})") from exc

        scan = _scan(path, on_message, REQUIRED_CHANNELS + (DECODED_STATUS, CAN_PROTOCOL))
        lost = lost or bool(scan.damaged) or scan.truncated is not None
        missing = [c for c in REQUIRED_CHANNELS if c not in scan.channels]
        if missing:
            raise DatasetError(f"{path}: no channel {', '.join(missing)} (a dataset needs {', '.join(REQUIRED_CHANNELS)})")
        if RAW_RX in scan.channels:
            raw_files.append(path)
    source = DECODED_STATUS if status_t else None
    protocol = _recorded_protocol(protocols, files[0])
    if not status_t and raw_files:  # no decoded status: the raw frames, checked as the controller checks them
        raw = RawStatusReader(protocol)
        for path in raw_files:
            def on_frame(channel, message, path=path):
                try:
                    raw.add(message.data)
                except Exception as exc:  # noqa: BLE001 - named with its channel
                    raise DatasetError(f"{path}: channel {channel.topic}: a message does not decode "
                                       f"({type(exc).__name__}: {exc})") from exc

            _scan(path, on_frame, (RAW_RX,))
        status_t, status_m = raw.stamps, raw.modes
        source = RAW_RX if raw.stamps else None
    stamps, frames, poses = [], [], []
    for info, layers, grid in paired_map_records(grids, infos, MAP_CHANNELS, DatasetError, files[0], lost=lost):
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
                        np.asarray(poses, dtype=np.float64), cell, origin, t, a,
                        np.asarray(status_t, dtype=np.int64), tuple(status_m), source,
                        status_hold_ns(protocol) if protocol is not None else None)


def _recorded_protocol(records: list[dict], path):
    """The CAN protocol the run recorded (/config/can_protocol), None where it records none (older runs: the
    built-in); a record that no longer builds is named."""
    if not records:
        return None
    from can_dbc.vehicle_protocol import ProtocolError, protocol_from_record

    try:
        return protocol_from_record(records[0])
    except (ProtocolError, KeyError, TypeError) as exc:
        raise DatasetError(f"{path}: channel {CAN_PROTOCOL}: the recorded CAN protocol does not build ({exc})") from exc


def _scan(path: Path, on_message, topics):
    try:
        scan = scan_log(path, on_message, topics=topics)
    except (OSError, ValueError) as exc:
        if isinstance(exc, DatasetError):
            raise
        raise DatasetError(f"{path}: not a readable MCAP log ({exc})") from exc
    return scan  # a killed or damaged log: read up to its last complete record, past what did not read
