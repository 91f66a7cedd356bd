"""The onboard runtime log (docs/design.md §3 "everything ─► MCAP log"): size-rotated, kill-safe MCAP capture.

The real-time threads (100 Hz control loop, CAN receive) only *enqueue*: every ``write_*`` method
snapshots its input (serialises JSON/protobuf, copies CAN bytes), appends it to a bounded mailbox and
returns at once; it never blocks on disk, never wakes the writer and never raises for bad input. A full
mailbox or bad input is a counted drop/rejection (``stats()``), visible in the log itself as a gap in
the per-topic ``sequence`` numbers. (A ``queue.Queue`` would notify the writer on every put: ~12 records
per 100 Hz cycle cost the loop a lock handshake and a GIL hand-over each; the writer instead drains the
mailbox every ``writer_period_s``.)

One writer thread turns the mailbox into MCAP files named ``<prefix>_<UTC YYYYmmddTHHMMSS>_<index:03d>.mcap``
(the UTC time the RuntimeLog was created, the same for all files of one run; the index counts files),
e.g. ``offroad_20261224T131112_000.mcap``: letters, digits, '_', '.' and '-' only, so a name never holds
a ':' (not allowed on Windows or FAT, a host separator to scp) — ``file_name_part`` makes such a prefix.
Each file is complete on its own (own schemas, channels, summary). A file is closed at the first chunk
boundary at or past ``max_file_bytes``. Chunks are written when they reach ``chunk_size`` (uncompressed)
or are ``flush_period_s`` old, each as one write that leaves a valid MCAP file behind it
(see crash_safe_sink), so ``kill -9`` loses at most the open chunk plus what was still queued.

Clocks: log times are whatever the caller passes (``time.monotonic_ns()`` on the vehicle, docs/design.md §4);
each file carries an ``offroad.clock`` metadata record pairing a monotonic instant with UTC.
"""

from __future__ import annotations

import itertools
import json
import operator
import os
import re
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import can
import orjson
from mcap.writer import CompressionType
from pydantic import Field

from foundation.config import StrictModel
from foundation.realtime.thread_scheduling import ThreadRole, enter_thread
from vehicle.logging.can_channels import (
    CAN_FRAME_SCHEMA,
    CAN_FRAME_SCHEMA_NAME,
    CAN_TOPICS,
    DECODED_SCHEMA,
    DECODED_SCHEMA_NAME,
    can_frame_fields,
    can_frame_json,
    decoded_json,
    decoded_topic,
)
from vehicle.logging.log_file import LogFile
from vehicle.logging.mailbox import Batch as _Batch
from vehicle.logging.mailbox import Deferred as _Deferred
from vehicle.logging.record_batch import MAX_LOG_NS, RecordBatch

MIB = 1024 * 1024
KIB = 1024
REOPEN_PERIOD_S = 1.0  # after an I/O error, how long to wait before trying a new file
PREFIX_PATTERN = r"^[A-Za-z0-9_.-]+$"  # a log file name's prefix: safe on every file system and in scp


def log_file_name(prefix: str, session_stamp: str, index: int) -> str:
    """``<prefix>_<YYYYmmddTHHMMSS>_<index:03d>.mcap``."""
    return f"{prefix}_{session_stamp}_{index:03d}.mcap"


def file_name_part(text: str) -> str:
    """``text`` as a log file prefix: each run of characters outside ``PREFIX_PATTERN`` becomes one '_'
    (a DEM scenario ``dem:hills.npz`` -> ``dem_hills.npz``)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text)


@dataclass(frozen=True)
class RuntimeLogStats:
    """A snapshot of the log's counters. Every message handed to ``write_*`` ends in exactly one of:
    ``written``, ``dropped_queue_full``, ``rejected``, ``lost_io``, or is still ``queued``/in the open chunk."""

    accepted: int                 # enqueued by write_* (returned True)
    written: int                  # in a committed chunk on disk
    dropped_queue_full: int       # refused because the queue was full (returned False)
    rejected: int                 # refused as bad input or after close (returned False); see rejections
    rejections: dict[str, int]    # reason -> count
    lost_io: int                  # accepted, then lost to a file error (see last_error)
    io_errors: int
    last_error: str | None        # the latest rejection or I/O error, in words
    queued: int                   # waiting for the writer thread
    files: tuple[Path, ...]       # every file opened, in order


@dataclass(frozen=True)
class _Topic:
    encoding: str                 # "json" or "protobuf"
    schema_name: str
    schema: Any                   # JSON Schema bytes, or the protobuf message class
    sequence: Iterator[int]       # per-topic message number, assigned at enqueue (gaps = drops)


class RuntimeLog:
    """Size-rotated MCAP capture fed from real-time threads; see the module docstring.

    ``directory`` is created if missing; the first file is opened here, so a bad directory is an
    OSError at start, not a silent loss later. ``close()`` writes everything queued and the summary;
    without it (a crash) the files still hold everything up to the last written chunk.
    """

    def __init__(self, directory: str | Path, prefix: str = "offroad", max_file_bytes: int = 256 * MIB,
                 chunk_size: int = 256 * KIB, flush_period_s: float = 1.0, queue_size: int = 20_000,
                 fsync: bool = True, compression: CompressionType = CompressionType.ZSTD,
                 writer_period_s: float = 0.02,
                 wall_clock_ns: Callable[[], int] = time.time_ns,
                 monotonic_ns: Callable[[], int] = time.monotonic_ns,
                 live: Any = None):
        for name, value, low in (("max_file_bytes", max_file_bytes, 1), ("chunk_size", chunk_size, 1),
                                 ("queue_size", queue_size, 1)):
            if not isinstance(value, int) or value < low:
                raise ValueError(f"RuntimeLog {name} must be a positive integer, got {value!r}")
        if not flush_period_s > 0:
            raise ValueError(f"RuntimeLog flush_period_s must be > 0, got {flush_period_s!r}")
        if not 0 < writer_period_s <= 1.0:
            raise ValueError(f"RuntimeLog writer_period_s must be in (0, 1] s, got {writer_period_s!r}")
        if not isinstance(prefix, str) or not re.fullmatch(PREFIX_PATTERN, prefix):
            raise ValueError(f"RuntimeLog prefix must be a non-empty file-name part of letters, digits, '_', '.' "
                             f"and '-' (no ':' or '{os.sep}'), got {prefix!r}")
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self._prefix, self._max_file_bytes, self._chunk_size = prefix, max_file_bytes, chunk_size
        self._flush_period_s, self._fsync, self._compression = flush_period_s, fsync, compression
        self._wall_clock_ns, self._monotonic_ns = wall_clock_ns, monotonic_ns
        # the live view (foundation/mcap/live_view.py): each record's bytes served as written, on this writer thread
        self._live = live
        self._session = time.strftime("%Y%m%dT%H%M%S", time.gmtime(wall_clock_ns() // 1_000_000_000))
        self._mailbox: deque = deque()
        self._queue_size = queue_size
        # records put in the mailbox (callers, under _lock) and taken out (the writer thread only): a batch
        # is one mailbox entry of many records, and the queue bound counts records
        self._records_in = self._records_out = 0
        self._writer_period_s = writer_period_s
        self._stop = threading.Event()
        self._topics: dict[str, _Topic] = {}
        self._decoded_topics: dict[str, str] = {}
        self._lock = threading.Lock()           # caller-side counters and topic registration
        self._closed = False
        # caller-side counters (under _lock)
        self._accepted = self._dropped = 0
        self._rejections: dict[str, int] = {}
        # writer-side counters (writer thread only; read unlocked for stats)
        self._written = self._lost_io = self._io_errors = 0
        self._last_error: str | None = None
        self._files: list[Path] = []
        self._next_index = 0
        self._open_count = 0                    # messages in the open (uncommitted) chunk
        self._chunk_started: float | None = None
        self._retry_at = 0.0
        self._file: LogFile | None = self._open_next_file()   # raises at start: bad directory, permissions
        self.progress_ns: int | None = None  # the writer's last turn, monotonic ns (the watchdog's, notifier.watch)
        self._thread = threading.Thread(target=self._run, name="runtime-log-writer", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ the real-time side (enqueue only)
    def write_can_frame(self, msg: can.Message, direction: str, now_ns: int) -> bool:
        """Queue a raw frame for ``/can/rx`` or ``/can/tx`` (``direction`` "rx"/"tx"). False: dropped or rejected."""
        try:
            fields = can_frame_fields(msg, direction, self._check_time(now_ns))
        except (ValueError, TypeError, AttributeError) as exc:
            return self._reject("bad_can_frame", f"CAN frame ({direction!r}): {exc}")
        topic = CAN_TOPICS[direction]
        info = self._topic(topic, "json", CAN_FRAME_SCHEMA_NAME, CAN_FRAME_SCHEMA)
        if info is None:
            return False
        return self._enqueue((topic, info, fields, fields[0], next(info.sequence)))

    def write_decoded(self, name: str, signals: Mapping[str, Any], counter: int | None, now_ns: int) -> bool:
        """Queue a DBC-decoded message on ``/can/decoded/<name>``. False: dropped or rejected."""
        topic = self._decoded_topics.get(name)
        try:
            if topic is None:
                topic = self._decoded_topics.setdefault(name, decoded_topic(name))
            now_ns = self._check_time(now_ns)
            data = decoded_json(signals, None if counter is None else operator.index(counter), now_ns)
        except (ValueError, TypeError) as exc:
            return self._reject("bad_payload", f"decoded {name!r}: {exc}")
        info = self._topic(topic, "json", DECODED_SCHEMA_NAME, DECODED_SCHEMA)
        if info is None:
            return False
        return self._enqueue((topic, info, data, now_ns, next(info.sequence)))

    def write_json(self, topic: str, schema_name: str, schema: Mapping[str, Any], payload: Mapping[str, Any],
                   log_ns: int) -> bool:
        """Queue ``payload`` (serialised now, so the caller may mutate it after) on a JSON channel."""
        try:
            log_ns = self._check_time(log_ns)
            data = orjson.dumps(payload, option=orjson.OPT_SERIALIZE_NUMPY)
        except (ValueError, TypeError) as exc:  # orjson.JSONEncodeError is a TypeError
            return self._reject("bad_payload", f"topic {topic!r}: {exc}")
        info = self._topic(topic, "json", schema_name, schema)
        if info is None:
            return False
        return self._enqueue((topic, info, data, log_ns, next(info.sequence)))

    def write_proto(self, topic: str, message: Any, log_ns: int) -> bool:
        """Queue a protobuf message (e.g. a Foxglove PoseInFrame), serialised now."""
        try:
            log_ns = self._check_time(log_ns)
            type_name = type(message).DESCRIPTOR.full_name
            data = message.SerializeToString()
        except Exception as exc:  # noqa: BLE001 - any failure of a foreign object is a counted rejection
            return self._reject("bad_payload", f"topic {topic!r}: cannot serialise {type(message).__name__}: {exc}")
        info = self._topic(topic, "protobuf", type_name, type(message))
        if info is None:
            return False
        return self._enqueue((topic, info, data, log_ns, next(info.sequence)))

    def write_json_deferred(self, topic: str, schema_name: str, schema: Mapping[str, Any],
                            make_payload: Callable[[], Mapping[str, Any]], log_ns: int) -> bool:
        """Queue a JSON record that the writer thread builds and serialises: ``make_payload`` is called
        there, so it must read only values that do not change after this call (frozen snapshots, e.g.
        the cycle's EstimatorOutput). Takes the 100 Hz loop's record building off its thread. A payload
        that fails to build or serialise there is counted as a rejection (``deferred_bad_payload``) and
        taken back out of ``accepted``; its sequence number stays a gap."""
        try:
            log_ns = self._check_time(log_ns)
        except (ValueError, TypeError) as exc:
            return self._reject("bad_payload", f"topic {topic!r}: {exc}")
        return self._enqueue_deferred(topic, "json", schema_name, schema, _Deferred(make_payload, None), log_ns)

    def write_proto_deferred(self, topic: str, message_type: type, make_message: Callable[[], Any],
                             log_ns: int) -> bool:
        """``write_proto`` with the message built and serialised on the writer thread (see
        ``write_json_deferred``); ``message_type`` registers the channel's schema now."""
        try:
            log_ns = self._check_time(log_ns)
            type_name = message_type.DESCRIPTOR.full_name
        except Exception as exc:  # noqa: BLE001
            return self._reject("bad_payload", f"topic {topic!r}: not a protobuf message type ({exc})")
        return self._enqueue_deferred(topic, "protobuf", type_name, message_type, _Deferred(make_message, message_type),
                                      log_ns)

    def batch(self) -> RecordBatch:
        """A batch of records (the control cycle's frames, decoded messages and records) with this log's
        ``write_*`` methods, queued as one mailbox entry by its ``send()``: the checks, topics and sequence
        numbers at each write, every payload built and serialised on the writer thread (record_batch.py)."""
        return RecordBatch(self)

    def _enqueue_deferred(self, topic: str, encoding: str, schema_name: str, schema: Any, deferred: "_Deferred",
                          log_ns: int) -> bool:
        if not callable(deferred.make):
            return self._reject("bad_payload", f"topic {topic!r}: the record builder is not callable")
        info = self._topic(topic, encoding, schema_name, schema)
        if info is None:
            return False
        return self._enqueue((topic, info, deferred, log_ns, next(info.sequence)))

    def stats(self) -> RuntimeLogStats:
        with self._lock:
            accepted, dropped, rejections = self._accepted, self._dropped, dict(self._rejections)
        return RuntimeLogStats(accepted=accepted, written=self._written, dropped_queue_full=dropped,
                               rejected=sum(rejections.values()), rejections=rejections, lost_io=self._lost_io,
                               io_errors=self._io_errors, last_error=self._last_error,
                               queued=self._records_in - self._records_out, files=tuple(self._files))

    @property
    def files(self) -> tuple[Path, ...]:
        return tuple(self._files)

    # ------------------------------------------------------------------ shutdown
    def close(self, timeout_s: float | None = 30.0) -> bool:
        """Stop accepting writes, write everything queued, finish the file (summary). Idempotent.

        Blocks up to ``timeout_s`` (None: forever) for the writer; returns False if it did not finish
        in time (the files then keep their last written chunk)."""
        with self._lock:
            already, self._closed = self._closed, True
        if not already:
            self._stop.set()
        self._thread.join(timeout_s)
        return not self._thread.is_alive()

    def __enter__(self) -> "RuntimeLog":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ caller-side helpers
    @staticmethod
    def _check_time(log_ns: Any) -> int:
        t = operator.index(log_ns)  # TypeError for floats/None: times are integer nanoseconds
        if not 0 <= t <= MAX_LOG_NS:
            raise ValueError(f"log time {t} ns is outside 0 … 2**64-1")
        return t

    def _topic(self, topic: str, encoding: str, schema_name: str, schema: Any) -> _Topic | None:
        info = self._topics.get(topic)
        if info is None:
            if encoding == "json":
                try:
                    schema = json.dumps(schema).encode()
                except (TypeError, ValueError) as exc:
                    self._reject("bad_schema", f"topic {topic!r}: schema {schema_name!r} is not JSON: {exc}")
                    return None
            with self._lock:
                info = self._topics.setdefault(topic, _Topic(encoding, schema_name, schema, itertools.count()))
        if info.encoding != encoding or info.schema_name != schema_name:
            self._reject("type_conflict", f"topic {topic!r} carries {info.encoding} {info.schema_name}; "
                                          f"cannot write a {encoding} {schema_name}")
            return None
        return info

    def _enqueue(self, item: tuple) -> bool:
        with self._lock:  # uncontended but for stats(): the check, append and count are one step
            if not self._closed:
                if self._records_in - self._records_out >= self._queue_size:
                    self._dropped += 1
                    return False
                self._mailbox.append(item)
                self._records_in += 1
                self._accepted += 1
                return True
        return self._reject("closed", f"topic {item[0]!r}: write after close()")

    def _enqueue_batch(self, items: list) -> bool:
        """Queue ``items`` (mailbox items) as one entry; all or none (a full queue drops them all, counted)."""
        n = len(items)
        if n == 0:
            return True
        with self._lock:
            if not self._closed:
                if self._records_in - self._records_out + n > self._queue_size:
                    self._dropped += n
                    return False
                self._mailbox.append(_Batch(items))
                self._records_in += n
                self._accepted += n
                return True
        return self._reject("closed", f"a batch of {n} records ({items[0][0]!r} …): write after close()")

    def _reject(self, reason: str, text: str) -> bool:
        with self._lock:
            self._rejections[reason] = self._rejections.get(reason, 0) + 1
            self._last_error = text
        return False

    # ------------------------------------------------------------------ the writer thread
    def _run(self) -> None:
        enter_thread(ThreadRole.LOG_WRITER)  # its scheduling under [realtime]
        period_s = min(self._flush_period_s, self._writer_period_s)
        self.progress_ns = time.monotonic_ns()
        while not self._stop.wait(period_s):
            self._drain()
            self._flush_if_old()
            self.progress_ns = time.monotonic_ns()  # a turn done, the chunk's compression and fsync included
        self._drain()  # everything accepted before close() (no write is accepted after it)
        self._finish_file()

    def _drain(self) -> None:
        box = self._mailbox
        while box:
            item = box.popleft()
            if type(item) is _Batch:
                for record in item.items:
                    self._write(record)
                self._records_out += len(item.items)
            else:
                self._write(item)
                self._records_out += 1

    def _write(self, item: tuple) -> None:
        topic, info, payload, log_ns, sequence = item
        if self._file is None:
            if time.monotonic() < self._retry_at:
                self._lost_io += 1
                return
            try:
                self._file = self._open_next_file()
            except OSError as exc:
                self._io_error(f"cannot open a new log file in {self.directory}: {exc}")
                self._lost_io += 1
                return
        f = self._file
        if isinstance(payload, bytes):
            data = payload
        elif isinstance(payload, _Deferred):
            data = self._serialise_deferred(topic, payload)
            if data is None:
                return
        else:
            data = can_frame_json(payload)
        if self._live is not None:
            self._live.log(topic, info.encoding, info.schema_name, info.schema, data, log_ns)
        try:
            f.add(topic, info.encoding, info.schema_name, info.schema, data, log_ns, sequence)
            self._open_count += 1
            if f.chunk_written:
                f.commit()
                self._chunk_committed()
            elif self._chunk_started is None:
                self._chunk_started = time.monotonic()
        except Exception as exc:  # noqa: BLE001 - disk full, EIO, ...: the thread must survive
            self._file_failed(f"{f.path}: {exc}")
            return
        if f.size_bytes >= self._max_file_bytes:
            self._finish_file()

    def _serialise_deferred(self, topic: str, d: "_Deferred") -> bytes | None:
        try:
            value = d.make(*d.args)
            if d.message_type is None:
                return orjson.dumps(value, option=orjson.OPT_SERIALIZE_NUMPY)
            if d.message_type is bytes:
                if not isinstance(value, bytes):
                    raise TypeError(f"built a {type(value).__name__}, not the serialised bytes")
                return value
            if not isinstance(value, d.message_type):
                raise TypeError(f"built a {type(value).__name__}, the channel carries {d.message_type.__name__}")
            return value.SerializeToString()
        except Exception as exc:  # noqa: BLE001 - the writer must survive any caller's builder
            with self._lock:
                self._accepted -= 1
            self._reject("deferred_bad_payload", f"topic {topic!r}: deferred record failed: "
                                                 f"{type(exc).__name__}: {exc}")
            return None

    def _flush_if_old(self) -> None:
        if self._file is None or self._chunk_started is None:
            return
        if time.monotonic() - self._chunk_started >= self._flush_period_s:
            try:
                self._file.flush_chunk()
                self._chunk_committed()
            except Exception as exc:  # noqa: BLE001
                self._file_failed(f"{self._file.path}: {exc}")

    def _chunk_committed(self) -> None:
        self._written += self._open_count
        self._open_count = 0
        self._chunk_started = None

    def _finish_file(self) -> None:
        if self._file is None:
            return
        try:
            self._file.finish()
            self._chunk_committed()
            self._file = None
        except Exception as exc:  # noqa: BLE001
            self._file_failed(f"{self._file.path}: cannot finish: {exc}")

    def _file_failed(self, text: str) -> None:
        self._io_error(text)
        self._lost_io += self._open_count
        self._open_count = 0
        self._chunk_started = None
        if self._file is not None:
            try:
                self._file.abandon()
            except OSError:
                pass
            self._file = None

    def _io_error(self, text: str) -> None:
        self._io_errors += 1
        self._last_error = text
        self._retry_at = time.monotonic() + REOPEN_PERIOD_S

    def _open_next_file(self) -> LogFile:
        clock = {"monotonic_ns": str(self._monotonic_ns()), "wall_time_ns": str(self._wall_clock_ns()),
                 "session": self._session}
        for _ in range(1000):
            path = self.directory / log_file_name(self._prefix, self._session, self._next_index)
            self._next_index += 1
            try:
                f = LogFile(path, self._chunk_size, self._compression, self._fsync,
                            {**clock, "file_index": str(self._next_index - 1)})
            except FileExistsError:
                continue  # a previous run in the same second: never overwrite, take the next index
            self._files.append(path)
            return f
        raise OSError(f"{self.directory}: no free log file name for session {self._session}")


MIB = 1024 * 1024
KIB = 1024


class LoggingConfig(StrictModel):
    """Where and how the onboard controller records everything it sees and sends (docs/design.md §3, §4)."""

    directory: str = Field("/var/log/offroad-pilot", min_length=1)
    prefix: str = Field("offroad", min_length=1, pattern=PREFIX_PATTERN)
    max_file_bytes: int = Field(256 * MIB, ge=64 * KIB, le=64 * 1024 * MIB,
                                description="a file is closed at the first chunk boundary at or past this size")
    chunk_size_bytes: int = Field(256 * KIB, ge=1 * KIB, le=64 * MIB,
                                  description="uncompressed chunk size: the most a kill -9 can lose (with flush_period_s)")
    flush_period_s: float = Field(1.0, gt=0.0, le=60.0,
                                  description="an open chunk older than this is written even if not full")
    queue_size: int = Field(20_000, ge=16, le=10_000_000,
                            description="messages waiting for the writer thread; beyond it writes are dropped and counted")
    fsync: bool = Field(True, description="fsync every chunk, so power loss (not only a kill) loses at most one chunk")
    point_cloud_every: int = Field(10, ge=0, le=1_000_000,
                                   description="record every n-th LiDAR revolution on /lidar/points (foxglove.PointCloud, "
                                               "built on the perception thread's side of the log, never the 100 Hz "
                                               "loop's); 0: none")
