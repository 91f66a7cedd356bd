"""Self-contained chunks (foundation/mcap/self_contained_chunks.py) against the mcap library's writer (the peer): the
bytes each chunk's repeated Schema and Channel records add, and the write time per message.

    python bench/bench_log_chunks.py DEMO_LOG [--seconds 10] [--rounds 7] [--chunk-kib 256]

DEMO_LOG is a runtime log of `offroad demo` (or `offroad run`); its first ``--seconds`` of messages (schemas,
channels, payloads as recorded) are read into memory, then written ``--rounds`` times by each writer in turn, as
the runtime log writes them (a CrashSafeSink on a temporary file, committed after every message, zstd, the runtime
log's default 256 KiB chunks). Prints the size of each file, the overhead in bytes per chunk and in % of the
file, and µs per message p50/p99 over the rounds for each writer.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from foundation.mcap.crash_safe_sink import CrashSafeSink
from foundation.mcap.self_contained_chunks import self_contained_writer


def load(path: Path, seconds: float):
    """(schemas by id, channels by id, [(channel id, log time, data)]) of the log's first ``seconds``."""
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        start = None
        messages = []
        for _, channel, message in reader.iter_messages(log_time_order=False):
            start = message.log_time if start is None else start
            if message.log_time - start > seconds * 1e9:
                break
            messages.append((channel.id, message.log_time, message.data))
    if summary is None:
        sys.exit(f"{path}: no summary (a killed log); give a closed one")
    return summary.schemas, summary.channels, messages


def write(make_writer, directory: Path, name: str, schemas, channels, messages, chunk_size: int):
    """Write the messages as LogFile does; returns (seconds, file bytes, chunks)."""
    path = directory / name
    sink = CrashSafeSink(path, fsync=False)
    writer = make_writer(sink, chunk_size)
    writer.start(profile="", library="offroad-pilot")
    sink.commit()
    ids: dict[int, int] = {}
    schema_ids: dict[int, int] = {}
    t0 = time.perf_counter()
    for channel_id, log_time, data in messages:
        new_id = ids.get(channel_id)
        if new_id is None:  # registered at its first message, as LogFile registers a topic
            ch = channels[channel_id]
            if ch.schema_id not in schema_ids:
                sc = schemas[ch.schema_id]
                schema_ids[ch.schema_id] = writer.register_schema(sc.name, sc.encoding, sc.data)
            new_id = ids[channel_id] = writer.register_channel(ch.topic, ch.message_encoding, schema_ids[ch.schema_id])
        writer.add_message(new_id, log_time=log_time, data=data, publish_time=log_time)
        sink.commit()
    writer.finish()
    sink.close()
    seconds = time.perf_counter() - t0
    with open(path, "rb") as fh:
        chunks = len(make_reader(fh).get_summary().chunk_indexes)
    size = path.stat().st_size
    path.unlink()
    return seconds, size, chunks


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("log", type=Path)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--chunk-kib", type=int, default=256)
    args = ap.parse_args()
    schemas, channels, messages = load(args.log, args.seconds)
    chunk_size = args.chunk_kib * 1024
    writers = {
        "mcap Writer (peer)": lambda s, c: Writer(s, chunk_size=c, compression=CompressionType.ZSTD),
        "self-contained": lambda s, c: self_contained_writer(s, c, CompressionType.ZSTD),
    }
    times = {k: [] for k in writers}
    sizes = {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds + 1):  # round 0 warms up, untimed
            for k, make in writers.items():
                seconds, size, chunks = write(make, Path(tmp), f"{r}.mcap", schemas, channels, messages, chunk_size)
                sizes[k] = (size, chunks)
                if r:
                    times[k].append(seconds / len(messages) * 1e6)
    print(f"{args.log.name}: first {args.seconds:g} s, {len(messages)} messages on "
          f"{len({m[0] for m in messages})} channels, {args.chunk_kib} KiB chunks, zstd")
    for k in writers:
        t = np.array(times[k])
        size, chunks = sizes[k]
        print(f"  {k:20s} {size:>12,d} bytes  {chunks:5d} chunks  write {np.percentile(t, 50):6.2f} µs/msg p50  "
              f"{np.percentile(t, 99):6.2f} p99")
    (peer, peer_chunks), (ours, _) = sizes["mcap Writer (peer)"], sizes["self-contained"]
    p50 = {k: np.percentile(times[k], 50) for k in writers}
    print(f"  overhead: {ours - peer:+,d} bytes = {(ours - peer) / peer_chunks:,.0f} bytes/chunk = "
          f"{100 * (ours - peer) / peer:.3f} % of the file; write time {p50['self-contained'] / p50['mcap Writer (peer)']:.3f}× "
          f"the peer's (p50)")


if __name__ == "__main__":
    main()
