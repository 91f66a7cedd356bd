"""Replay one recorded frame through the map builder: scan + ego + route from an MCAP log -> MapStack.

Reads frame N (the N-th /lidar/points message, from 0 — or, in a log with raw LiDAR packets on
/lidar/packets and no /lidar/points, the N-th revolution decoded from them with the configuration
and calibration recorded on /lidar/config, vehicle/pointcloud/packet_channel.py),
the /perception/map_info written with it
(ego state, sensor mount), the route on /route and the run's map configuration (the onboard run
context /perception/map_config of `offroad demo` / `collect` / `run` logs, else the metadata of
`offroad sim` logs, else the defaults), and
rebuilds the maps. The recorded Grid of that frame comes back too, so the two can be compared: a
replay gives exactly what was recorded.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from foxglove_schemas_protobuf.Grid_pb2 import Grid
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from mcap.exceptions import McapError
from mcap.reader import make_reader

from foundation.mcap.foxglove_messages import grid_layers
from foundation.mcap.run_context import MAP_CONFIG
from perception.map_builder import MapBuilder, MapInputs
from perception.map_channels import CONFIG_METADATA, MAP_INFO, MAPS, ego_from_info
from perception.map_config import MapConfig
from perception.map_stack import MapStack
from vehicle.pointcloud.lidar_config import packet_decoder
from vehicle.pointcloud.packet_channel import PACKETS, PacketLogError, read_lidar_config, read_packets
from vehicle.pointcloud.source import PointCloudFrame

LIDAR, ROUTE = "/lidar/points", "/route"
SCAN_MATCH_NS = 50_000_000  # a decoded revolution's map_info: the same scan stamp, else the nearest within this


class RecordingError(ValueError):
    """A log that cannot be replayed: not MCAP, or missing what the replay needs. Names the file."""


@dataclass(frozen=True)
class ReplayedFrame:
    frame: int
    frames_in_file: int
    stack: MapStack
    route_world_xy_m: np.ndarray
    recorded_layers: dict[str, np.ndarray] | None  # the Grid recorded for this scan, if any


def cloud_points(message: PointCloud) -> np.ndarray:
    """x, y, z (float32, N × 3) of a PointCloud with float32 x/y/z fields at any offsets and stride."""
    offsets = {f.name: f.offset for f in message.fields}
    missing = {"x", "y", "z"} - set(offsets)
    if missing:
        raise RecordingError(f"point cloud lacks fields {sorted(missing)}")
    raw = np.frombuffer(message.data, dtype=np.uint8).reshape(-1, message.point_stride)
    return np.stack([raw[:, offsets[a]:offsets[a] + 4].copy().view("<f4")[:, 0] for a in "xyz"], axis=1)


@dataclass
class _RunContext:
    """What a run records beside its scans: the map grids by log time, the map info by scan stamp, the
    route and the onboard builder's map configuration (where the run recorded it)."""

    infos: dict = field(default_factory=dict)
    grids: dict = field(default_factory=dict)
    route: np.ndarray | None = None
    config: MapConfig | None = None

    def take(self, topic: str, message) -> None:
        if topic == ROUTE:
            r = json.loads(message.data)
            self.route = np.column_stack([r["x_m"], r["y_m"]])
        elif topic == MAP_INFO:
            info = json.loads(message.data)
            self.infos[info["scan_stamp_ns"]] = info
        elif topic == MAPS:
            self.grids[message.log_time] = Grid.FromString(message.data)
        elif topic == MAP_CONFIG:
            self.config = MapConfig.model_validate(json.loads(message.data))


def _recorded_map_config(path: Path, reader, counts: dict) -> MapConfig:
    """The map configuration the recording's metadata names (the defaults where none), after checking the
    run recorded what a replay needs."""
    for topic in (MAP_INFO, ROUTE):
        if not counts.get(topic):
            raise RecordingError(f"{path}: no {topic} channel (record with [recording] maps = true)")
    config = MapConfig()
    for record in reader.iter_metadata():
        if record.name == CONFIG_METADATA:
            config = MapConfig.model_validate(json.loads(record.metadata["json"]))
    return config


def replay_frame(path: str | Path, frame: int) -> ReplayedFrame:
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such recording")
    try:
        with open(path, "rb") as fh:
            reader = make_reader(fh)
            summary = reader.get_summary()
            if summary is None:
                raise RecordingError(f"{path}: MCAP file has no summary (was the recording cut short?)")
            counts = {summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()}
            n_frames = counts.get(LIDAR, 0)
            if not n_frames and counts.get(PACKETS):
                return _replay_from_packets(path, frame, reader, counts)
            if not n_frames:
                raise RecordingError(f"{path}: no LiDAR scans on {LIDAR} (and no raw packets on {PACKETS})")
            if not 0 <= frame < n_frames:
                raise RecordingError(f"{path}: frame {frame} out of range: the file holds {n_frames} scans "
                                     f"(frames 0–{n_frames - 1})")
            config = _recorded_map_config(path, reader, counts)
            wants_context = bool(counts.get(MAP_CONFIG))
            run = _RunContext()
            cloud, scan_ns = None, None
            k = 0
            for _, channel, message in reader.iter_messages(topics=[LIDAR, MAP_INFO, ROUTE, MAPS, MAP_CONFIG]):
                if channel.topic == LIDAR:
                    if k == frame:
                        pc = PointCloud.FromString(message.data)
                        cloud, scan_ns = cloud_points(pc), pc.timestamp.seconds * 1_000_000_000 + pc.timestamp.nanos
                    k += 1
                else:
                    run.take(channel.topic, message)
                if cloud is not None and scan_ns in run.infos and run.route is not None and (
                        run.config is not None or not wants_context) and (
                        run.infos[scan_ns]["stamp_ns"] in run.grids or k > frame + 1):
                    break
    except RecordingError:
        raise
    except McapError as exc:
        raise RecordingError(f"{path}: not a readable MCAP file: {exc}") from None
    except Exception as exc:  # noqa: BLE001 - a damaged chunk: zstd, lz4, protobuf and UTF-8 errors alike
        raise RecordingError(f"{path}: damaged MCAP data (a corrupt chunk or message?): "
                             f"{type(exc).__name__}: {str(exc).strip()}") from None
    config = run.config if run.config is not None else config
    infos, grids, route = run.infos, run.grids, run.route
    info = infos.get(scan_ns)
    if info is None:
        raise RecordingError(f"{path}: no {MAP_INFO} for scan {frame} (stamp {scan_ns})")
    ego, mount = ego_from_info(info)
    stack = MapBuilder(config, mount).step(MapInputs(cloud, ego, route), info["stamp_ns"])
    grid = grids.get(info["stamp_ns"])
    return ReplayedFrame(frame, n_frames, stack, route, grid_layers(grid) if grid is not None else None)


def decoded_frames(path: str | Path) -> Iterator[PointCloudFrame]:
    """The revolutions of the raw packets on /lidar/packets, decoded with the recorded configuration and
    calibration, in order; each stamped against the receive time of the packet that completed it (the
    clock the onboard consumer polled with)."""
    try:
        config, calibration = read_lidar_config(path)
        decoder = packet_decoder(config, calibration)
        for receive_ns, payload in read_packets(path):
            decoder.add_packet(payload)
            for revolution in decoder.pop_revolutions():
                yield revolution.to_frame(receive_ns)
    except PacketLogError as exc:
        raise RecordingError(str(exc)) from None


def _replay_from_packets(path: Path, frame: int, reader, counts: dict) -> ReplayedFrame:
    config = _recorded_map_config(path, reader, counts)
    run = _RunContext()
    for _, channel, message in reader.iter_messages(topics=[MAP_INFO, ROUTE, MAPS, MAP_CONFIG]):
        run.take(channel.topic, message)
    config = run.config if run.config is not None else config
    infos, grids, route = run.infos, run.grids, run.route
    chosen, n_frames = None, 0
    for k, decoded in enumerate(decoded_frames(path)):  # every revolution: the count is part of the answer
        if k == frame:
            chosen = decoded
        n_frames = k + 1
    if not n_frames:
        raise RecordingError(f"{path}: the packets on {PACKETS} hold no complete revolution")
    if chosen is None:
        raise RecordingError(f"{path}: frame {frame} out of range: the packets hold {n_frames} revolutions "
                             f"(frames 0–{n_frames - 1})")
    info = infos.get(chosen.stamp_ns)
    if info is None and infos:
        nearest = min(infos, key=lambda s: abs(s - chosen.stamp_ns))
        info = infos[nearest] if abs(nearest - chosen.stamp_ns) <= SCAN_MATCH_NS else None
    if info is None:
        raise RecordingError(f"{path}: no {MAP_INFO} for decoded revolution {frame} (stamp {chosen.stamp_ns})")
    ego, mount = ego_from_info(info)
    stack = MapBuilder(config, mount).step(MapInputs(chosen.points_sensor, ego, route), info["stamp_ns"])
    grid = grids.get(info["stamp_ns"])
    return ReplayedFrame(frame, n_frames, stack, route, grid_layers(grid) if grid is not None else None)
