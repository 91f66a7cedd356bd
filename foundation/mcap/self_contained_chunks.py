"""The MCAP writer of the runtime log and the recorder: every chunk carries the Schema and Channel records of the
channels whose messages it holds, so no chunk depends on another.

``mcap.writer.Writer`` puts a channel's Schema and Channel records only into the chunk open when the channel is
registered. A file without summary (a killed writer's) then defines each channel once, in one chunk: a flipped bit
there loses that chunk *and* the attribution of every later message of the channel. Here each chunk repeats,
ahead of a channel's first message in it, that channel's Channel record and its Schema record (identical records:
the MCAP specification lets a writer repeat a schema or channel record, as long as every copy with one id is the
same, and readers keep the first or the last alike). So a reader of any intact chunk knows the channels of its
messages (foundation/mcap/log_scan.py attributes from whichever intact chunk carries the records).

What it costs: the records of the channels in a chunk, once a chunk, compressed with the chunk
(bench/bench_log_chunks.py measures the bytes and the write time against the library's writer).

The swap reaches into the writer for its chunk builder (``Writer.__chunk_builder``): mcap is pinned in
constraints.txt, and the construction checks that the builder is where this expects it, so an mcap release that
moves it fails here at start, by name, rather than writing files without the repetition.
"""

from __future__ import annotations

from typing import IO

from mcap._chunk_builder import ChunkBuilder
from mcap.records import Channel, Message, Schema
from mcap.writer import CompressionType, Writer

_BUILDER_ATTRIBUTE = "_Writer__chunk_builder"  # Writer.__chunk_builder, name-mangled


class SelfContainedChunkBuilder(ChunkBuilder):
    """A chunk builder that writes a channel's Schema and Channel records into the chunk before the channel's
    first message in it, and into every chunk that holds a message of it.

    Registration records nothing in the open chunk (a channel that never carries a message appears only in the
    summary); ``add_message`` writes what the chunk lacks."""

    def __init__(self) -> None:
        super().__init__()
        self._schemas: dict[int, Schema] = {}
        self._channels: dict[int, Channel] = {}
        self._schemas_in_chunk: set[int] = set()
        self._channels_in_chunk: set[int] = set()

    def add_schema(self, schema: Schema) -> None:
        self._schemas[schema.id] = schema

    def add_channel(self, channel: Channel) -> None:
        if channel.schema_id != 0 and channel.schema_id not in self._schemas:
            raise ValueError(f"channel {channel.topic!r} names schema {channel.schema_id}, which was never registered")
        self._channels[channel.id] = channel

    def add_message(self, message: Message) -> None:
        channel_id = message.channel_id
        if channel_id not in self._channels_in_chunk:
            channel = self._channels.get(channel_id)
            if channel is None:
                raise ValueError(f"message on channel {channel_id}, which was never registered")
            schema_id = channel.schema_id
            if schema_id != 0 and schema_id not in self._schemas_in_chunk:
                self._schemas[schema_id].write(self.record_writer)
                self._schemas_in_chunk.add(schema_id)
            channel.write(self.record_writer)
            self._channels_in_chunk.add(channel_id)
        super().add_message(message)  # its message index offset is taken here, after the records above

    def reset(self) -> None:
        super().reset()
        self._schemas_in_chunk.clear()
        self._channels_in_chunk.clear()


def self_contained_writer(stream: IO[bytes], chunk_size: int, compression: CompressionType) -> Writer:
    """An ``mcap.writer.Writer`` on ``stream`` whose every chunk is self-contained (see the module docstring)."""
    writer = Writer(stream, chunk_size=chunk_size, compression=compression)
    if not isinstance(getattr(writer, _BUILDER_ATTRIBUTE, None), ChunkBuilder):
        raise RuntimeError(f"mcap.writer.Writer has no {_BUILDER_ATTRIBUTE} chunk builder in this mcap version: "
                           f"self-contained chunks need the version pinned in constraints.txt")
    setattr(writer, _BUILDER_ATTRIBUTE, SelfContainedChunkBuilder())
    return writer
