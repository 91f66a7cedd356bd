"""RecordBatch: a cycle's records queued as one entry give the log the individual writes would, counted alike."""

from __future__ import annotations

import can
from cantools.database.namedsignalvalue import NamedSignalValue
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from mcap.reader import make_reader

from foundation.mcap.foxglove_messages import pose_in_frame
from vehicle.logging.runtime_log import RuntimeLog

SCHEMA = {"type": "object", "properties": {"i": {"type": "integer"}}}
FRAME = can.Message(arbitration_id=0x18FF50E5, is_extended_id=True, data=b"\xde\xad\xbe\xef", channel="can0")


def _records(log):
    out = []
    for path in log.files:
        with open(path, "rb") as fh:
            out += [(c.topic, s.name, m.log_time, m.sequence, m.data) for s, c, m in make_reader(fh).iter_messages()]
    return out


def _write(sink, t):
    sink.write_can_frame(FRAME, "rx", t)
    sink.write_decoded("VEHICLE_STATUS", {"speed": 1.25, "mode": NamedSignalValue(1, "UNMANNED")}, 7, t)
    sink.write_json_deferred("/state", "S", SCHEMA, lambda: {"i": t}, t)
    sink.write_proto_deferred("/pose", PoseInFrame, lambda: pose_in_frame((1.0, 2.0, 0.0), (0, 0, 0, 1), "world", t), t)
    sink.write_json("/events", "E", SCHEMA, {"i": -t}, t)
    sink.write_can_frame(FRAME, "tx", t)


def test_a_batch_writes_what_the_single_writes_would(tmp_path):
    one, batched = RuntimeLog(tmp_path / "one", fsync=False), RuntimeLog(tmp_path / "batch", fsync=False)
    for t in (100, 200, 300):
        _write(one, t)
        b = batched.batch()
        _write(b, t)
        assert len(b) == 6 and b.send() and len(b) == 0
    assert one.close() and batched.close()
    assert _records(batched) == _records(one)  # topics, schemas, times, sequence numbers, payload bytes, order
    assert batched.stats().accepted == batched.stats().written == 18 and batched.stats().queued == 0


def test_bad_input_is_refused_at_the_write_and_counted_as_the_log_would(tmp_path):
    log = RuntimeLog(tmp_path, fsync=False)
    b = log.batch()
    assert b.write_can_frame(FRAME, "up", 1) is False                  # bad direction
    assert b.write_can_frame(FRAME, "rx", 1.5) is False                # float time
    assert b.write_decoded("BAD NAME", {}, 0, 1) is False              # not a DBC identifier
    assert b.write_json("/s", "S", {}, {"x": object()}, 1) is False   # not JSON
    assert b.write_json_deferred("/s", "S", {}, "not callable", 1) is False
    assert b.write_json("/s", "S", {}, {"x": 1}, 2) is True
    assert b.write_json("/s", "Other", {}, {"x": 1}, 3) is False      # topic already carries "S"
    assert b.write_can_frame("not a frame", "rx", 4) is True           # read on the writer thread …
    assert b.send() and log.close()
    stats = log.stats()
    assert stats.rejections == {"bad_can_frame": 2, "bad_payload": 3, "type_conflict": 1, "deferred_bad_payload": 1}
    assert stats.accepted == stats.written == 1                        # … where it is refused, counted


def test_a_full_queue_drops_the_whole_batch_leaving_sequence_gaps(tmp_path):
    log = RuntimeLog(tmp_path, fsync=False, queue_size=16, writer_period_s=1.0)
    sent = []
    for t in range(10):
        b = log.batch()
        for _ in range(5):
            b.write_json("/s", "S", SCHEMA, {"i": t}, t)
        sent.append(b.send())
    assert log.close()
    stats = log.stats()
    assert sent.count(False) > 0 and stats.dropped_queue_full == 5 * sent.count(False)
    sequences = [r[3] for r in _records(log)]
    assert len(sequences) == stats.written == 5 * sent.count(True)
    assert sequences == sorted(sequences) and len(set(range(50)) - set(sequences)) == stats.dropped_queue_full


def test_a_batch_after_close_is_refused(tmp_path):
    log = RuntimeLog(tmp_path, fsync=False)
    b = log.batch()
    b.write_json("/s", "S", SCHEMA, {"i": 1}, 1)
    assert log.close()
    assert b.send() is False and log.stats().rejections == {"closed": 1}
    assert log.batch().send() is True  # nothing to queue
