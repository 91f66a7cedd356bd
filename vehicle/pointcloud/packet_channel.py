"""Raw LiDAR packets in the run log, and reading them back (docs/lidar_packets.md "Recording packets").

Channels (JSON message encoding, like every other channel of the runtime log, so Foxglove and
`offroad log export` read them):

- ``/lidar/packets`` (schema ``offroad.LidarPacket``): one message per UDP datagram, log time = its
  receive time (the log's clock, ``time.monotonic_ns()`` on the vehicle), ``{"receive_ns": int,
  "size": int, "data": base64 of the payload}``. Base64 (RFC 4648, standard alphabet, padded)
  because a JSON channel carries text; the log's zstd chunks take back most of the 4/3 growth.
  Every datagram is recorded as it arrived, malformed ones too, so a replay meets what the decoder met.
- ``/lidar/config`` (schema ``offroad.LidarConfig``): once, when the source is made: ``{"config":
  LidarConfig as JSON, "calibration_yaml": the per-laser calibration in velodyne-decoder's YAML
  (what was decoded with, whatever file it came from), "calibration_source": where it came from}``.

``read_packets(path)`` yields ``(receive_ns, payload)`` in log-time order (the order they arrived);
``read_lidar_config(path)`` gives the recorded ``(LidarConfig, LaserCalibration)``, looking in the
run's earlier files too when the log was rotated (the record is in the run's first file).
"""

from __future__ import annotations

import base64
import json
import re
from collections.abc import Iterator
from pathlib import Path

from mcap.reader import make_reader

from vehicle.pointcloud.laser_calibration import LaserCalibration

PACKETS = "/lidar/packets"
LIDAR_CONFIG = "/lidar/config"
PACKET_SCHEMA_NAME = "offroad.LidarPacket"
PACKET_SCHEMA = {"title": PACKET_SCHEMA_NAME, "type": "object", "properties": {
    "receive_ns": {"type": "integer", "description": "receive time, ns, the log's clock"},
    "size": {"type": "integer", "description": "payload bytes"},
    "data": {"type": "string", "contentEncoding": "base64", "description": "the UDP payload"}},
    "required": ["receive_ns", "data"]}
CONFIG_SCHEMA_NAME = "offroad.LidarConfig"
CONFIG_SCHEMA = {"title": CONFIG_SCHEMA_NAME, "type": "object", "properties": {
    "config": {"type": "object"}, "calibration_yaml": {"type": "string"}, "calibration_source": {"type": "string"}}}


class PacketLogError(ValueError):
    """A log whose packets or LiDAR configuration cannot be read; names the file."""


class PacketRecorder:
    """Writes to a ``RuntimeLog`` (or anything with its ``write_json``); never raises for a payload."""

    def __init__(self, log):
        self.log = log
        self.written = 0
        self.refused = 0

    def write_config(self, config, calibration: LaserCalibration, now_ns: int) -> bool:
        return self.log.write_json(LIDAR_CONFIG, CONFIG_SCHEMA_NAME, CONFIG_SCHEMA, {
            "config": config.model_dump(mode="json"), "calibration_yaml": calibration.to_yaml(),
            "calibration_source": calibration.source}, now_ns)

    def write_packet(self, payload: bytes, receive_ns: int) -> bool:
        ok = self.log.write_json(PACKETS, PACKET_SCHEMA_NAME, PACKET_SCHEMA, {
            "receive_ns": receive_ns, "size": len(payload), "data": base64.b64encode(payload).decode("ascii")},
            receive_ns)
        if ok:
            self.written += 1
        else:
            self.refused += 1
        return ok


def read_packets(path: str | Path) -> Iterator[tuple[int, bytes]]:
    """``(receive_ns, payload)`` of every recorded datagram, in log-time order."""
    path = Path(path)
    with open(path, "rb") as fh:
        for _, _, message in make_reader(fh).iter_messages(topics=[PACKETS], log_time_order=True):
            try:
                record = json.loads(message.data)
                yield int(record["receive_ns"]), base64.b64decode(record["data"], validate=True)
            except (ValueError, KeyError, TypeError) as exc:
                raise PacketLogError(f"{path}: {PACKETS} message at {message.log_time} ns is not a packet record: "
                                     f"{exc}") from None


def read_lidar_config(path: str | Path):
    """The recorded ``(LidarConfig, LaserCalibration)``: from ``path`` or the earlier files of its run
    (``<prefix>_<UTC start>_<index>.mcap``); raises ``PacketLogError`` where there is none."""
    from vehicle.pointcloud.lidar_config import LidarConfig

    path = Path(path)
    candidates = [path]
    m = re.fullmatch(r"(.+_\d{8}T\d{6})_(\d{3})\.mcap", path.name)
    if m:
        candidates += [path.with_name(f"{m.group(1)}_{i:03d}.mcap") for i in range(int(m.group(2)) - 1, -1, -1)]
    for candidate in candidates:
        if not candidate.exists():
            continue
        with open(candidate, "rb") as fh:
            for _, _, message in make_reader(fh).iter_messages(topics=[LIDAR_CONFIG]):
                record = json.loads(message.data)
                config = LidarConfig.model_validate(record["config"])
                calibration = LaserCalibration.from_yaml_text(config.model, record["calibration_yaml"],
                                                              record.get("calibration_source", str(candidate)))
                return config, calibration
    raise PacketLogError(f"{path}: no {LIDAR_CONFIG} record in this file or the earlier files of its run "
                         "(recorded with [lidar] record_packets = true?)")
