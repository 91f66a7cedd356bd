"""RuntimeLog: rotation, accounting of every message, channels, bad input, age-based chunk flush."""

from __future__ import annotations

import json
import re
import time

import can
import pytest
from cantools.database.namedsignalvalue import NamedSignalValue
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from mcap.reader import make_reader

from foundation.mcap.foxglove_messages import pose_in_frame
from foundation.mcap.log_scan import scan_log
from vehicle.logging.runtime_log import RuntimeLog

STATE_SCHEMA = {"type": "object", "properties": {"i": {"type": "integer"}}}
FIXED_WALL_NS = 1_736_942_400_000_000_000  # 2025-01-15T12:00:00Z


def _messages(path):
    with open(path, "rb") as fh:
        return list(make_reader(fh).iter_messages())


def test_rotation_gives_complete_files_that_together_hold_every_message_once(tmp_path):
    log = RuntimeLog(tmp_path, prefix="rot", max_file_bytes=16 * 1024, chunk_size=4 * 1024, fsync=False,
                     wall_clock_ns=lambda: FIXED_WALL_NS)
    n = 3000
    for i in range(n):
        log.write_can_frame(can.Message(arbitration_id=0x100, is_extended_id=False, data=i.to_bytes(4, "big")),
                            "rx", 10_000 + 10 * i)
        if i % 3 == 0:
            log.write_json("/state", "offroad.State", STATE_SCHEMA, {"i": i}, 10_000 + 10 * i)
        if i % 100 == 0:  # keep the queue from overflowing, this test counts exact totals
            time.sleep(0.002)
    assert log.close()
    stats = log.stats()
    assert stats.dropped_queue_full == 0 and stats.rejected == 0 and stats.lost_io == 0
    assert stats.written == stats.accepted == n + n // 3  # 3000 frames + 1000 states (i = 0, 3, …, 2997)
    files = log.files
    assert len(files) >= 3
    assert [p.name for p in files] == [f"rot_20250115T120000_{k:03d}.mcap" for k in range(len(files))]
    sequences: dict[str, list[int]] = {"/can/rx": [], "/state": []}
    for path in files:
        with open(path, "rb") as fh:
            summary = make_reader(fh).get_summary()
        assert summary is not None  # each file closed with its own summary …
        assert {s.name for s in summary.schemas.values()} >= {"offroad.CanFrame"}  # … and its own schemas
        msgs = _messages(path)
        assert summary.statistics.message_count == len(msgs)
        for _, channel, m in msgs:
            sequences[channel.topic].append(m.sequence)
            if channel.topic == "/can/rx":  # frame i carries i in its data and is logged at 10000 + 10 i ns
                assert int(json.loads(m.data)["data"], 16) * 10 + 10_000 == m.log_time
    # per-topic sequence numbers across files: each exactly once, in order
    assert sequences["/can/rx"] == list(range(n))
    assert sequences["/state"] == list(range(n // 3))
    # a file is closed at the first chunk boundary past 16 KiB, so only the last one may be smaller
    assert all(p.stat().st_size >= 16 * 1024 for p in files[:-1])


def test_queue_overflow_is_counted_and_shows_as_sequence_gaps(tmp_path):
    log = RuntimeLog(tmp_path, queue_size=16, fsync=False)
    n = 20_000
    results = [log.write_json("/t", "T", STATE_SCHEMA, {"i": i}, i) for i in range(n)]
    assert log.close()
    stats = log.stats()
    dropped = results.count(False)
    assert dropped > 0  # 20 000 writes in a burst against a 16-deep queue
    assert stats.dropped_queue_full == dropped and stats.accepted == n - dropped and stats.written == n - dropped
    seqs = [m.sequence for _, _, m in _messages(log.files[0])]
    assert len(seqs) == n - dropped
    assert len(set(range(n)) - set(seqs)) == dropped  # every drop is a missing sequence number
    kept = [i for i, ok in enumerate(results) if ok]
    assert seqs == kept


def test_bad_input_is_rejected_and_counted_never_raised(tmp_path):
    log = RuntimeLog(tmp_path, fsync=False)
    frame = can.Message(arbitration_id=0x10, is_extended_id=False, data=b"\x01")
    assert log.write_can_frame(frame, "up", 1) is False                       # bad direction
    assert log.write_can_frame(frame, "rx", 1.5) is False                     # float time
    assert log.write_json("/s", "S", {}, {"x": object()}, 1) is False        # not JSON
    assert log.write_json("/s", "S", {}, {"x": 1}, -5) is False              # negative time
    assert log.write_proto("/p", {"not": "proto"}, 1) is False                # not a protobuf message
    assert log.write_decoded("BAD NAME", {}, 0, 1) is False                   # not a DBC identifier
    assert log.write_json("/s", "S", {}, {"x": 1}, 2) is True
    assert log.write_json("/s", "Other", {}, {"x": 1}, 3) is False           # topic already carries "S"
    assert log.write_proto("/s", pose_in_frame((0, 0, 0), (0, 0, 0, 1), "world", 4), 4) is False
    assert log.write_json("/nan", "S", {}, {"x": float("nan")}, 5) is True   # NaN is data, recorded (as null)
    assert log.close()
    assert log.write_json("/s", "S", {}, {"x": 1}, 6) is False               # after close
    stats = log.stats()
    assert stats.rejections == {"bad_can_frame": 2, "bad_payload": 4, "type_conflict": 2, "closed": 1}
    assert stats.rejected == 9 and stats.written == 2
    assert "'/s'" in stats.last_error


def test_channels_decode_back_to_what_was_written(tmp_path):
    log = RuntimeLog(tmp_path, fsync=False)
    ext = can.Message(arbitration_id=0x18FF50E5, is_extended_id=True, data=b"\xde\xad\xbe\xef", channel="can0")
    log.write_can_frame(ext, "rx", 100)
    log.write_decoded("VEHICLE_STATUS", {"left_track_speed_mps": 1.25,
                                         "drive_mode": NamedSignalValue(1, "UNMANNED")}, 7, 110)
    pose = pose_in_frame((1.0, 2.0, 3.0), (0.0, 0.0, 0.6, 0.8), "world", 120)
    log.write_proto("/ego/pose", pose, 120)
    assert log.close()
    msgs = {c.topic: (s, m) for s, c, m in _messages(log.files[0])}
    schema, m = msgs["/can/rx"]
    assert schema.name == "offroad.CanFrame" and schema.encoding == "jsonschema"
    assert json.loads(m.data) == {"stamp_ns": 100, "arbitration_id": 0x18FF50E5, "is_extended_id": True, "dlc": 4,
                                  "data": "deadbeef", "direction": "rx", "channel": "can0"}
    schema, m = msgs["/can/decoded/VEHICLE_STATUS"]
    assert schema.name == "offroad.CanDecoded"
    assert json.loads(m.data) == {"stamp_ns": 110, "counter": 7,
                                  "signals": {"left_track_speed_mps": 1.25, "drive_mode": "UNMANNED"}}
    schema, m = msgs["/ego/pose"]
    assert schema.name == "foxglove.PoseInFrame" and schema.encoding == "protobuf" and m.log_time == 120
    assert PoseInFrame.FromString(m.data) == pose


def test_an_old_open_chunk_is_written_without_close(tmp_path):
    log = RuntimeLog(tmp_path, chunk_size=1024 * 1024, flush_period_s=0.05, fsync=False)
    for i in range(3):
        log.write_json("/t", "T", STATE_SCHEMA, {"i": i}, i)
    deadline = time.monotonic() + 5.0
    while log.stats().written < 3 and time.monotonic() < deadline:
        time.sleep(0.01)
    # three messages far below the 1 MiB chunk size reach the disk once their chunk is 50 ms old
    assert log.stats().written == 3
    scan = scan_log(log.files[0])  # read while the writer is still open, as after a crash
    assert scan.message_count == 3 and scan.has_footer and not scan.has_summary
    assert log.close()
    assert scan_log(log.files[0]).has_summary


def test_file_clock_record_pairs_monotonic_and_utc(tmp_path):
    log = RuntimeLog(tmp_path, fsync=False, wall_clock_ns=lambda: FIXED_WALL_NS, monotonic_ns=lambda: 5_000_000_000)
    log.write_json("/t", "T", STATE_SCHEMA, {"i": 0}, 6_000_000_000)
    assert log.close()
    scan = scan_log(log.files[0])
    assert scan.clock["session"] == "20250115T120000" and scan.clock["file_index"] == "0"
    # log time 6 s is 1 s after the pair (5 s monotonic = 12:00:00 UTC) → 12:00:01 UTC
    assert scan.wall_time_ns(6_000_000_000) == FIXED_WALL_NS + 1_000_000_000


def test_an_existing_file_is_never_overwritten(tmp_path):
    (tmp_path / "offroad_20250115T120000_000.mcap").write_bytes(b"from an earlier run")
    log = RuntimeLog(tmp_path, fsync=False, wall_clock_ns=lambda: FIXED_WALL_NS)
    assert log.close()
    assert log.files[0].name == "offroad_20250115T120000_001.mcap"
    assert (tmp_path / "offroad_20250115T120000_000.mcap").read_bytes() == b"from an earlier run"


@pytest.mark.parametrize("kwargs, message", [
    ({"max_file_bytes": 0}, "max_file_bytes must be a positive integer, got 0"),
    ({"queue_size": 2.5}, "queue_size must be a positive integer, got 2.5"),
    ({"flush_period_s": 0.0}, "flush_period_s must be > 0"),
    ({"prefix": "a/b"}, "prefix must be a non-empty file-name part"),
])
def test_bad_arguments_are_named(tmp_path, kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        RuntimeLog(tmp_path, **kwargs)


def test_an_unusable_directory_fails_at_start(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(OSError, match="file"):
        RuntimeLog(blocker / "logs")


def test_deferred_records_are_built_on_the_writer_thread_and_their_failures_counted(tmp_path):
    import threading

    log = RuntimeLog(tmp_path, fsync=False)
    built_on = []

    def make(i):
        def build():
            built_on.append(threading.current_thread().name)
            return {"i": i}
        return build

    assert log.write_json_deferred("/d", "D", STATE_SCHEMA, make(0), 10) is True
    assert log.write_json_deferred("/d", "D", STATE_SCHEMA, lambda: 1 / 0, 11) is True  # fails on the writer
    assert log.write_json_deferred("/d", "D", STATE_SCHEMA, make(2), 12) is True
    assert log.write_proto_deferred("/p", PoseInFrame, lambda: pose_in_frame((1, 2, 3), (0, 0, 0, 1), "w", 13), 13)
    assert log.write_proto_deferred("/p", PoseInFrame, lambda: {"not": "a pose"}, 14) is True  # wrong type built
    assert log.write_json_deferred("/d", "D", STATE_SCHEMA, "not callable", 15) is False  # refused at once
    assert log.close()
    stats = log.stats()
    # 5 accepted at the call, 2 of them failed on the writer: taken back out of accepted, counted as rejected
    assert stats.accepted == 3 and stats.written == 3
    assert stats.rejections == {"deferred_bad_payload": 2, "bad_payload": 1}
    msgs = [(c.topic, m.sequence, m.data) for _, c, m in _messages(log.files[0])]
    d = [(seq, json.loads(data)) for topic, seq, data in msgs if topic == "/d"]
    assert d == [(0, {"i": 0}), (2, {"i": 2})]  # the failed record is the gap at sequence 1
    assert set(built_on) == {"runtime-log-writer"}
    poses = [data for topic, _, data in msgs if topic == "/p"]
    assert len(poses) == 1 and PoseInFrame.FromString(poses[0]).pose.position.y == 2.0
