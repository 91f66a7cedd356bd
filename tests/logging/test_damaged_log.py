"""One flipped bit anywhere in a runtime log loses at most the chunk it is in (foundation/mcap/log_scan.py):
the reader names the damaged byte range and what was lost, reads on at the next chunk whose CRC holds, and
tells damage from truncation. Both a closed file (with its summary) and a killed writer's (without one): every chunk
repeats the schema and channel records of its messages (foundation/mcap/self_contained_chunks.py), so a flip in
the chunk that first defined a channel costs no attribution of the channel's later messages."""

from __future__ import annotations

import json
import random
import shutil
import time
from collections import Counter

import pytest
from mcap.reader import make_reader

from foundation.mcap.log_scan import scan_log
from vehicle.logging.runtime_log import RuntimeLog

TOPICS = ("/a", "/b", "/c")
N = 3000  # messages, 1000 a topic, message i at log time 1000 + i ns


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """(closed, killed): the same 3000 messages in ~2 KiB chunks; the killed copy taken while the writer was
    open (every chunk committed, a provisional footer and no summary), the closed one after close()."""
    d = tmp_path_factory.mktemp("damaged")
    log = RuntimeLog(d / "logs", chunk_size=2048, fsync=False, flush_period_s=0.05)
    for i in range(N):
        log.write_json(TOPICS[i % 3], "T", {"type": "object"}, {"i": i, "pad": "x" * (i % 17)}, 1_000 + i)
    time.sleep(0.5)  # the writer drains the mailbox and commits the chunks
    killed = d / "killed.mcap"
    shutil.copyfile(log.files[0], killed)
    assert log.close()
    return log.files[0], killed


def test_the_unflipped_files_read_whole(logs):
    closed, killed = logs
    for path in logs:
        scan = scan_log(path)
        assert scan.message_count == N and not scan.damaged and scan.truncated is None
    assert scan_log(closed).has_summary and not scan_log(killed).has_summary


def _chunks(path) -> list[tuple[int, int, range]]:
    """Each chunk of the closed file: its record's bytes [start, end) and the message numbers i it holds (log time
    1000 + i; the messages are written in order, so a chunk holds a run of them)."""
    with open(path, "rb") as fh:
        return [(c.chunk_start_offset, c.chunk_start_offset + c.chunk_length,
                 range(c.message_start_time - 1_000, c.message_end_time - 1_000 + 1))
                for c in make_reader(fh).get_summary().chunk_indexes]


@pytest.mark.parametrize("which", ["closed", "killed"])
def test_one_flipped_bit_anywhere_loses_at_most_its_chunk(logs, tmp_path, which):
    path = logs[0] if which == "closed" else logs[1]
    original = path.read_bytes()
    # the killed copy holds the same chunks at the same places, up to its provisional footer (~60 bytes)
    chunks = [c for c in _chunks(logs[0]) if c[1] <= len(original) - 64]
    assert sum(len(c[2]) for c in chunks) == N  # every message is in one of them, in both files
    # where the chunks' compressed records lie: 53 bytes into each (after the header's fields and "zstd")
    records_at = [(a + 53, b) for a, b, _ in chunks]
    rng = random.Random(20261224)
    flipped_file = tmp_path / "flipped.mcap"
    outcomes = Counter()
    for _ in range(120):  # 120 seeded positions over the whole file, magic to magic
        at = rng.randrange(8, len(original) - 8)
        data = bytearray(original)
        data[at] ^= 1 << rng.randrange(8)
        flipped_file.write_bytes(data)
        recovered: list[int] = []

        def attributed(channel, message, recovered=recovered):
            i = json.loads(message.data)["i"]
            # every message recovered is attributed to its own channel: message i went to TOPICS[i % 3]
            assert channel.topic == TOPICS[i % 3], (at, i, channel.topic)
            recovered.append(i)

        scan = scan_log(flipped_file, on_message=attributed)
        lost = set(range(N)) - set(recovered)
        own = next((c[2] for c in chunks if c[0] <= at < c[1]), range(0))  # the chunk the flip is in, if any
        # no flip loses a message outside its own chunk — the channel records included, which every chunk repeats
        # for its own messages: a flip outside every chunk (header, message index, summary) loses nothing
        assert lost <= set(own), (at, sorted(lost - set(own))[:5], scan.damaged)
        assert len(recovered) == len(set(recovered)) == scan.message_count  # none read twice
        assert scan.lost_unknown_channel == 0, at  # no message read without its channel
        assert scan.truncated is None, (at, scan.truncated)  # damage is not truncation
        if any(a <= at < b for a, b in records_at):
            outcomes["in a chunk's records"] += 1  # its CRC or decompression fails — or the flip changes nothing
        if lost:
            assert scan.damaged and any(d.start <= at < d.end for d in scan.damaged), (at, scan.damaged)
            outcomes["a chunk lost"] += 1
        else:  # in a message index, a chunk's time fields, the summary: named where it does not read, no message lost
            outcomes["no message lost"] += 1
    # the chunks' records are ~40 % of these small-chunk files (the message indexes, 3 × 207 bytes a chunk, most of
    # the rest): a flip lands there 1 time in 2.5 on average, and all but a few of those cost the chunk (a bit of
    # zstd's frame header, such as its checksum flag, can leave the content as it was: then nothing is lost)
    assert outcomes["a chunk lost"] >= outcomes["in a chunk's records"] - 3 >= 30, outcomes
    print(f"{which}: 120 flipped bits: {dict(outcomes)}; at most {max(len(c[2]) for c in chunks)} of {N} messages "
          f"lost each, none outside the flipped chunk, every message read attributed to its channel")


def test_damage_is_named_and_told_from_truncation(logs, tmp_path):
    closed = logs[0]
    with open(closed, "rb") as fh:
        chunks = make_reader(fh).get_summary().chunk_indexes
    third = chunks[2]
    data = bytearray(closed.read_bytes())
    data[third.chunk_start_offset + third.chunk_length // 2] ^= 0x10  # inside the third chunk's compressed data
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(data)
    scan = scan_log(damaged)
    count = third.message_end_time - third.message_start_time + 1
    assert scan.message_count == N - count and scan.truncated is None
    [d] = scan.damaged
    assert d.start == third.chunk_start_offset  # from the chunk record's start to the next chunk's
    assert d.what == "a chunk record that does not read (CRC or content)"
    # the header's time span and the message index's count: 1000 + first … 1000 + last ns
    assert d.lost == (f"messages logged {third.message_start_time / 1e9:.3f}–{third.message_end_time / 1e9:.3f} s, "
                      f"{count} messages (its message index)")
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(closed.read_bytes()[:third.chunk_start_offset + third.chunk_length // 2])
    cut_scan = scan_log(cut)
    assert cut_scan.truncated is not None and not cut_scan.damaged  # cut short: truncation, not damage
    assert cut_scan.message_count == third.message_start_time - 1_000  # every message before the cut chunk


def test_log_info_names_the_damage(logs, tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    closed = logs[0]
    with open(closed, "rb") as fh:
        second = make_reader(fh).get_summary().chunk_indexes[1]
    data = bytearray(closed.read_bytes())
    data[second.chunk_start_offset + 100] ^= 0x01
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(data)
    r = subprocess.run([str(Path(sys.executable).with_name("offroad")), "log", "info", str(damaged)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    count = second.message_end_time - second.message_start_time + 1
    assert "1 damaged byte range skipped, the records after read" in r.stdout
    assert f"damaged:   bytes {second.chunk_start_offset}–" in r.stdout and f"{count} messages (its message index)" \
        in r.stdout
    assert f"messages:  {N - count}" in r.stdout
