"""One file of the runtime log: an MCAP writer on a CrashSafeSink with its own schemas and channels.

Each rotated file is complete on its own (its schemas and channels are registered again), so any file
can be opened without the others; and each chunk is too (it repeats the schema and channel records of its
messages, foundation/mcap/self_contained_chunks.py), so a damaged chunk costs its own messages only. Used from the RuntimeLog writer thread only (not thread-safe).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mcap.writer import CompressionType
from mcap_protobuf.schema import register_schema

from foundation.mcap.crash_safe_sink import CrashSafeSink
from foundation.mcap.log_scan import CLOCK_METADATA
from foundation.mcap.self_contained_chunks import self_contained_writer

LIBRARY = "offroad-pilot"


class LogFile:
    """An open MCAP file. ``add`` buffers a message; ``commit`` makes finished chunks durable."""

    def __init__(self, path: Path, chunk_size: int, compression: CompressionType, fsync: bool,
                 clock: dict[str, str]):
        self.path = path
        self.sink = CrashSafeSink(path, fsync=fsync)
        try:
            self.writer = self_contained_writer(self.sink, chunk_size, compression)
            self.writer.start(profile="", library=LIBRARY)
            # Pairs a log-time (monotonic) instant with UTC, so tools can print wall-clock times.
            self.writer.add_metadata(CLOCK_METADATA, clock)
            self.sink.commit()
        except BaseException:
            self.sink.abandon()
            raise
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}

    def add(self, topic: str, encoding: str, schema_name: str, schema: Any, data: bytes, log_ns: int,
            sequence: int) -> None:
        """Add one message; ``schema`` is JSON Schema bytes (encoding "json") or a protobuf class.

        Registering a new schema or channel writes nothing into the open chunk (the chunk that first holds a
        message of the channel carries its records), so it never finalises a chunk."""
        channel_id = self._channels.get(topic)
        if channel_id is None:
            schema_id = self._schemas.get(schema_name)
            if schema_id is None:
                if encoding == "protobuf":
                    schema_id = register_schema(self.writer, schema)
                else:
                    schema_id = self.writer.register_schema(schema_name, "jsonschema", schema)
                self._schemas[schema_name] = schema_id
            channel_id = self.writer.register_channel(topic, encoding, schema_id)
            self._channels[topic] = channel_id
        self.writer.add_message(channel_id, log_time=log_ns, data=data, publish_time=log_ns, sequence=sequence)

    @property
    def chunk_written(self) -> bool:
        """True when the last ``add``/``flush_chunk`` finalised a chunk that is not yet committed."""
        return self.sink.has_pending

    def flush_chunk(self) -> None:
        """Finalise the open chunk (if it has messages) and commit it."""
        self.writer.flush()
        self.sink.commit()

    def commit(self) -> None:
        self.sink.commit()

    @property
    def size_bytes(self) -> int:
        return self.sink.tell()

    def finish(self) -> None:
        """Write the last chunk, the summary and the footer; close the file."""
        self.writer.finish()
        self.sink.close()

    def abandon(self) -> None:
        """After an error: close without writing more; the file keeps its last committed chunk."""
        self.sink.abandon()
