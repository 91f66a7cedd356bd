"""Every chunk of the runtime log and of the recorder carries the Schema and Channel records of the channels whose
messages it holds (foundation/mcap/self_contained_chunks.py), copies identical to the summary's, and the mcap
library's readers read such files whole, closed or killed."""

from __future__ import annotations

import shutil
import time

import pytest
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from mcap.reader import NonSeekingReader, make_reader
from mcap.records import Channel, Chunk, Footer, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap_protobuf.decoder import DecoderFactory

from foundation.mcap.recorder import McapRecorder
from vehicle.logging.runtime_log import RuntimeLog

N = 600  # messages: 200 on each of two JSON topics and one protobuf topic


def _message(i: int) -> PoseInFrame:
    pose = PoseInFrame(frame_id="map")
    pose.pose.position.x = float(i)
    return pose


@pytest.fixture(scope="module")
def runtime_logs(tmp_path_factory):
    """(closed, killed) runtime log files of the same N messages in ~1 KiB chunks."""
    d = tmp_path_factory.mktemp("chunks")
    log = RuntimeLog(d / "logs", chunk_size=1024, fsync=False, flush_period_s=0.05)
    for i in range(N):
        if i % 3 == 2:
            log.write_proto("/pose", _message(i), 1_000 + i)
        else:
            log.write_json(("/a", "/b")[i % 3], "T", {"type": "object"}, {"i": i}, 1_000 + i)
    deadline = time.monotonic() + 30.0  # the writer drains the mailbox and commits every chunk (flush 50 ms)
    while log.stats().written < N:
        assert time.monotonic() < deadline, f"{log.stats().written} of {N} written in 30 s"
        time.sleep(0.05)
    killed = d / "killed.mcap"
    shutil.copyfile(log.files[0], killed)
    assert log.close()
    return log.files[0], killed


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    path = tmp_path_factory.mktemp("recorded") / "run.mcap"
    with McapRecorder(path, chunk_size=1024) as rec:
        for i in range(N):
            if i % 3 == 2:
                rec.write_proto("/pose", _message(i), 1_000 + i)
            else:
                rec.write_json(("/a", "/b")[i % 3], "T", {"type": "object"}, {"i": i}, 1_000 + i)
    return path


def _chunk_contents(path) -> tuple[list[list], dict[int, Schema], dict[int, Channel]]:
    """Each chunk's inner records in order, and the summary's schemas and channels (empty without summary)."""
    chunks = []
    with open(path, "rb") as fh:
        for record in StreamReader(fh, emit_chunks=True, validate_crcs=True).records:
            if isinstance(record, Chunk):
                chunks.append(list(breakup_chunk(record, validate_crc=True)))
            elif isinstance(record, Footer):
                break
        fh.seek(0)
        summary = make_reader(fh).get_summary()
    return chunks, (summary.schemas if summary else {}), (summary.channels if summary else {})


def _assert_self_contained(path, summary_expected: bool) -> int:
    """Every message's channel record, and that channel's schema record, come before it in its own chunk, and equal
    the summary's copies; returns the chunk count."""
    chunks, schemas, channels = _chunk_contents(path)
    assert bool(channels) == summary_expected
    messages = 0
    for records in chunks:
        seen_schemas: dict[int, Schema] = {}
        seen_channels: dict[int, Channel] = {}
        for r in records:
            if isinstance(r, Schema):
                seen_schemas[r.id] = r
            elif isinstance(r, Channel):
                assert r.schema_id in seen_schemas  # the schema precedes its channel in the chunk
                seen_channels[r.id] = r
            elif isinstance(r, Message):
                assert r.channel_id in seen_channels  # defined in this very chunk
                messages += 1
        assert len(seen_channels) == len({r.channel_id for r in records if isinstance(r, Message)})  # no extras
        for k, ch in seen_channels.items():
            assert not channels or channels[k] == ch  # identical to the summary's copy, as MCAP requires
        for k, sc in seen_schemas.items():
            assert not schemas or schemas[k] == sc
    assert messages == N
    return len(chunks)


def test_every_runtime_log_chunk_defines_its_channels(runtime_logs):
    closed, killed = runtime_logs
    n_closed = _assert_self_contained(closed, summary_expected=True)
    n_killed = _assert_self_contained(killed, summary_expected=False)
    # ~1 KiB chunks of 600 messages of 40–60 bytes each: tens of chunks; the killed copy has every one of them
    assert n_closed == n_killed >= 20


def test_every_recorder_chunk_defines_its_channels(recorded):
    assert _assert_self_contained(recorded, summary_expected=True) >= 20


@pytest.mark.parametrize("which", ["closed", "killed"])
def test_the_mcap_library_reads_the_repeated_records(runtime_logs, which):
    """mcap's seeking reader (closed: from the summary) and its non-seeking one (either) take the repeated
    identical records and read every message, the protobuf ones decoded."""
    path = runtime_logs[0] if which == "closed" else runtime_logs[1]
    with open(path, "rb") as fh:
        decoded = list(make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=["/pose"]))
    with open(path, "rb") as fh:
        seeking = list(make_reader(fh).iter_messages())
    with open(path, "rb") as fh:
        streamed = list(NonSeekingReader(fh, validate_crcs=True).iter_messages())
    assert len(seeking) == len(streamed) == N and len(decoded) == N // 3
    poses = [d.decoded_message.pose.position.x for d in decoded]
    assert poses == [float(i) for i in range(2, N, 3)]  # messages 2, 5, 8, … in order
    assert [c.topic for _, c, m in streamed if m.log_time == 1_000 + 4] == ["/b"]  # message 4: i % 3 == 1
