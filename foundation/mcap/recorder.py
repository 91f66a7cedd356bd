"""One MCAP file: protobuf channels (Foxglove schemas) and JSON channels (our own JSON Schemas).

Times are explicit integer nanoseconds (docs/design.md §8, mcap's habit); a topic keeps the type it was
first written with, and writing another type to it is an error naming both.

Kill-safe as the runtime log is: the writer sits on a CrashSafeSink, and every chunk the writer finishes
is committed at once, in one write followed by a provisional footer. A process killed at any moment
(SIGKILL included) leaves a valid MCAP file holding every chunk finished before the kill — at most the
open chunk (``chunk_size`` bytes uncompressed) is lost — and a kill inside that one write leaves a file
that ``offroad log info`` reads up to its last complete chunk. Every chunk carries the schema and channel
records of its messages (foundation/mcap/self_contained_chunks.py), so a damaged chunk costs its own messages
only, with or without a summary. ``close()`` writes the open chunk, the summary and the footer.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from mcap.writer import CompressionType
from mcap_protobuf.schema import register_schema

from foundation.mcap.crash_safe_sink import CrashSafeSink
from foundation.mcap.self_contained_chunks import self_contained_writer

PROFILE = ""


class McapRecorder:
    """One new MCAP file at ``path``, created exclusively (an existing file is never written over:
    ``FileExistsError``; a command that replaces one records under a temporary name and renames it,
    foundation/output_file.py); see the module docstring.

    ``fsync=True`` makes each committed chunk durable on power loss too (a simulation's log needs only
    the kill safety, which holds without it)."""

    def __init__(self, path: str | Path, chunk_size: int = 4 * 1024 * 1024,
                 compression: CompressionType = CompressionType.ZSTD, fsync: bool = False, live: Any = None):
        self.path = Path(path)
        self._sink = CrashSafeSink(self.path, fsync=fsync)
        try:
            self._writer = self_contained_writer(self._sink, chunk_size, compression)
            self._writer.start(profile=PROFILE, library="offroad-pilot")
            self._sink.commit()  # from here on the file is a valid MCAP, if an empty one
        except BaseException:
            self._sink.abandon()
            raise
        self._channels: dict[str, tuple[int, str]] = {}
        self._json_schemas: dict[str, int] = {}
        self._closed = False
        self.message_counts: dict[str, int] = {}
        self._live = live  # the live view (foundation/mcap/live_view.py): each message served as it is written

    def write_proto(self, topic: str, message: Any, log_time_ns: int) -> None:
        type_name = type(message).DESCRIPTOR.full_name
        channel = self._channels.get(topic)
        if channel is None:
            schema_id = register_schema(self._writer, type(message))
            channel = (self._writer.register_channel(topic, "protobuf", schema_id), type_name)
            self._channels[topic] = channel
        data = message.SerializeToString()
        self._add(topic, channel, type_name, data, log_time_ns)
        if self._live is not None:
            self._live.log(topic, "protobuf", type_name, type(message), data, log_time_ns)

    def write_json(self, topic: str, schema_name: str, schema: dict, payload: dict, log_time_ns: int) -> None:
        channel = self._channels.get(topic)
        if channel is None:
            schema_id = self._json_schemas.get(schema_name)
            if schema_id is None:
                schema_id = self._writer.register_schema(schema_name, "jsonschema", json.dumps(schema).encode())
                self._json_schemas[schema_name] = schema_id
            channel = (self._writer.register_channel(topic, "json", schema_id), schema_name)
            self._channels[topic] = channel
        data = json.dumps(payload, allow_nan=True).encode()
        self._add(topic, channel, schema_name, data, log_time_ns)
        if self._live is not None:
            self._live.log(topic, "json", schema_name, schema, data, log_time_ns)

    def _add(self, topic: str, channel: tuple[int, str], type_name: str, data: bytes, log_time_ns: int) -> None:
        channel_id, channel_type = channel
        if channel_type != type_name:
            raise ValueError(f"topic {topic!r} carries {channel_type}; cannot write a {type_name}")
        if log_time_ns < 0:
            raise ValueError(f"topic {topic!r}: log time {log_time_ns} ns is negative")
        count = self.message_counts.get(topic, 0)
        self._writer.add_message(channel_id, log_time=log_time_ns, data=data, publish_time=log_time_ns, sequence=count)
        self.message_counts[topic] = count + 1
        self._sink.commit()  # a no-op unless that message finished a chunk

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self._writer.add_metadata(name, {k: str(v) for k, v in data.items()})
        self._sink.commit()

    def close(self) -> None:
        """Write the open chunk, the summary and the footer; idempotent. After a failure the file keeps
        its last committed chunk."""
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.finish()
        except BaseException:
            self._sink.abandon()
            raise
        self._sink.close()

    def __enter__(self) -> "McapRecorder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
