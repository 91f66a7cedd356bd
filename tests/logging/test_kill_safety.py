"""kill -9 loses at most the open chunk: the file stays readable up to the last complete chunk."""

from __future__ import annotations

import io
import json

from mcap.reader import make_reader

from foundation.mcap.log_scan import scan_log
from vehicle.logging.runtime_log import RuntimeLog


class NonSeekable(io.RawIOBase):
    """A file seen as a pipe: make_reader picks its non-seeking (linear) reader."""

    def __init__(self, fh):
        self._fh = fh

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return False

    def readinto(self, b) -> int:
        data = self._fh.read(len(b))
        b[:len(data)] = data
        return len(data)


def _frame_numbers(messages) -> list[int]:
    out = []
    for _, channel, message in messages:
        assert channel.topic == "/can/tx"
        frame = json.loads(message.data)
        number = int.from_bytes(bytes.fromhex(frame["data"]), "little")
        # the writer: frame i is sent at 1 s + i ms with sequence i
        assert frame["stamp_ns"] == message.log_time == 1_000_000_000 + number * 1_000_000
        assert message.sequence == number
        assert frame["arbitration_id"] == 0x120 and frame["dlc"] == 8 and frame["direction"] == "tx"
        out.append(number)
    return out


def test_killed_file_reads_linearly_up_to_its_last_chunk(killed_log):
    with open(killed_log.path, "rb") as fh:
        numbers = _frame_numbers(make_reader(NonSeekable(fh)).iter_messages(log_time_order=False))
    # every message the writer had reported on disk is there, in order, none missing or repeated
    assert len(numbers) >= killed_log.written_before_kill
    assert numbers == list(range(len(numbers)))


def test_killed_file_ends_in_a_valid_footer_without_summary(killed_log):
    scan = scan_log(killed_log.path)
    # the commit that was in progress (if any) completed: the provisional trailer is in place
    assert scan.truncated is None and scan.has_footer and not scan.has_summary
    assert scan.message_count >= killed_log.written_before_kill
    # …so even the seeking reader (file opened normally) reads it: it finds no summary and reads linearly
    with open(killed_log.path, "rb") as fh:
        reader = make_reader(fh)
        assert reader.get_summary() is None
        numbers = _frame_numbers(reader.iter_messages())
    assert numbers == list(range(scan.message_count))


def test_a_write_cut_mid_chunk_loses_only_that_chunk(tmp_path):
    """What a kill *during* the write of a chunk leaves: the file breaks off inside the chunk record."""
    log = RuntimeLog(tmp_path, chunk_size=2048, fsync=False)
    for i in range(600):
        log.write_json("/t", "T", {"type": "object"}, {"i": i}, 1_000 + i)  # log time 1000 + i ns
    assert log.close()
    path = log.files[0]
    with open(path, "rb") as fh:
        chunks = make_reader(fh).get_summary().chunk_indexes
    assert len(chunks) >= 4
    last = chunks[-2]  # cut inside the second-to-last chunk: it and everything after it are gone
    data = path.read_bytes()[:last.chunk_start_offset + last.chunk_length // 2]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data)
    scan = scan_log(cut)
    assert scan.truncated is not None and not scan.has_footer
    # message i has log time 1000 + i, so the complete chunks hold the messages before that chunk's start
    expected = last.message_start_time - 1_000
    assert scan.message_count == expected and scan.channels["/t"].count == expected
    assert scan.end_ns == 1_000 + expected - 1
