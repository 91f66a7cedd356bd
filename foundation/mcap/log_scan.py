"""Read a runtime log linearly, whatever state it was left in — closed, killed, cut short or damaged.

A file closed by ``RuntimeLog.close()`` has a summary; a file of a killed writer has none (it ends in
a provisional footer) or, if the kill hit a write, ends inside a record. ``scan_log`` reads all of them
the same way, record by record from the start, and reports which it was.

It also reads past damage. Each top-level record is framed (opcode, length) and read on its own, each
chunk checked against its CRC; a record that does not read — a flipped bit in a chunk, a length that
runs past the end — is set aside as a ``DamagedRange`` naming its bytes, what it was and what was lost
(the messages its message index lists, the time span its header gives), and reading goes on at the next
record that reads: the next chunk whose CRC holds (searched byte by byte where the length itself is
damaged), or the data's end. So one flipped bit costs the chunk it is in, not the rest of the file.
Damage is told from truncation: a file that ends inside its last record, with nothing readable after
it, is ``truncated``; bytes that do not read with readable records after them are ``damaged``.

Messages are attributed from whichever intact record defines their channel. This project's writers repeat a
channel's Schema and Channel records in every chunk that holds its messages
(foundation/mcap/self_contained_chunks.py), so each intact chunk defines its own channels and a damaged one
costs no attribution elsewhere, with or without a summary; the repeated records are identical and are taken
again as they come. For files of other writers, which define a channel once, the channel definitions a closed
file repeats in its summary are read first, so messages whose channel's record was lost are still attributed;
in a file without summary such messages are counted in ``lost_unknown_channel``.
"""

from __future__ import annotations

import io
import mmap
import struct
from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel, DataEnd, Footer, Header, Message, MessageIndex, Metadata, Schema
from mcap.exceptions import EndOfFile
from mcap.stream_reader import StreamReader
from mcap.writer import MCAP0_MAGIC

CLOCK_METADATA = "offroad.clock"  # the metadata record pairing a log-time (monotonic) instant with UTC


NS_PER_S = 1_000_000_000


@dataclass
class ChannelSummary:
    """One topic of a log. Times are log times in integer ns; None until a message is seen."""

    topic: str
    message_encoding: str
    schema_name: str
    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None

    @property
    def rate_hz(self) -> float | None:
        """(count − 1) / (last − first): the mean rate over the channel's span; None below 2 messages."""
        if self.count < 2 or self.last_ns == self.first_ns:
            return None
        return (self.count - 1) * NS_PER_S / (self.last_ns - self.first_ns)


@dataclass
class LogScan:
    """What a linear read of a file found."""

    path: Path
    size_bytes: int
    library: str = ""
    channels: dict[str, ChannelSummary] = field(default_factory=dict)   # by topic, in order of appearance
    message_count: int = 0
    start_ns: int | None = None
    end_ns: int | None = None
    has_footer: bool = False           # the file ends in a footer (closed, or killed between chunks)
    has_summary: bool = False          # closed by its writer: summary section present
    truncated: str | None = None       # why the file ends inside a record (a kill during a write); None: it does not
    clock: dict[str, str] | None = None  # the offroad.clock metadata (monotonic/UTC pair), if any
    damaged: list[DamagedRange] = field(default_factory=list)  # bytes that did not read, readable records after
    lost_unknown_channel: int = 0      # messages read whose channel's definition was lost with a damaged record

    @property
    def duration_s(self) -> float | None:
        if self.start_ns is None:
            return None
        return (self.end_ns - self.start_ns) / NS_PER_S

    def wall_time_ns(self, log_ns: int) -> int | None:
        """UTC ns for a log time, through the file's clock record; None if the file has none."""
        if not self.clock:
            return None
        return log_ns - int(self.clock["monotonic_ns"]) + int(self.clock["wall_time_ns"])


@dataclass(frozen=True)
class DamagedRange:
    """Bytes ``[start, end)`` of a file that did not read; ``what``: the record found there and why it did not
    read; ``lost``: what it held, as far as its own header and message index say (words)."""

    start: int
    end: int
    what: str
    lost: str

    def __str__(self) -> str:
        return f"bytes {self.start}–{self.end} ({self.end - self.start} bytes): {self.what}; lost {self.lost}"


MessageCallback = Callable[[ChannelSummary, Message], None]
_RECORD_HEADER = struct.Struct("<BQ")  # opcode, length
_CHUNK_TIMES = struct.Struct("<QQ")  # a chunk's message_start_time, message_end_time
_OPCODES = frozenset(range(0x01, 0x10))  # MCAP's record opcodes, header to data end


def scan_log(path: str | Path, on_message: MessageCallback | None = None,
             topics: Collection[str] | None = None) -> LogScan:
    """Read ``path`` from start to end (or to where it breaks off), counting every message.

    ``on_message(channel, message)`` is called for each message, in file order, on ``topics`` only if
    given. Raises FileNotFoundError for a missing file and ValueError (naming the file) for one that is
    not MCAP at all. A file that breaks off after a valid start is *not* an error: see ``truncated``.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file")
    if not path.is_file():
        raise ValueError(f"{path}: not a regular file")
    scan = LogScan(path=path, size_bytes=path.stat().st_size)
    if scan.size_bytes == 0:
        raise ValueError(f"{path}: not an MCAP file (empty)")
    with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:
        if data[:len(MCAP0_MAGIC)] != MCAP0_MAGIC:
            raise ValueError(f"{path}: not an MCAP file (no MCAP magic at the start)")
        _Scanner(scan, data, on_message, topics).run()
    if scan.library == "" and scan.message_count == 0 and (scan.truncated or scan.damaged):
        raise ValueError(f"{path}: not a readable MCAP file ({scan.truncated or scan.damaged[0]})")
    return scan


class _Scanner:
    """One pass over the mapped file (see the module docstring)."""

    def __init__(self, scan: LogScan, data, on_message: MessageCallback | None, topics: Collection[str] | None):
        self.scan, self.data, self.size = scan, data, len(data)
        self.on_message, self.topics = on_message, topics
        self.schemas: dict[int, str] = {}
        self.by_id: dict[int, ChannelSummary] = {}
        self.summary_channels: dict[int, Channel] = {}
        self.summary_schemas: dict[int, str] = {}

    def run(self) -> None:
        self._channels_from_summary()
        pos = len(MCAP0_MAGIC)
        while pos < self.size:
            if self.size - pos == len(MCAP0_MAGIC) and self.data[pos:] == MCAP0_MAGIC:
                return  # the trailing magic: the end
            end = self._record_end(pos)
            records = self._read(pos, end) if end is not None and self._framed(pos, end) else None
            if records is not None:
                for record in records:
                    self._take(record)
                pos = end
                continue
            nxt = self._resync(pos + 1)
            if nxt is None:  # nothing readable after it: the file was cut short inside this record
                self.scan.truncated = self._why(pos, end)
                return
            self.scan.damaged.append(DamagedRange(pos, nxt, self._why(pos, end), self._lost(pos, end, nxt)))
            pos = nxt

    # -- framing ---------------------------------------------------------------------------------------
    def _record_end(self, pos: int) -> int | None:
        """Where the record at ``pos`` ends by its own length; None where its header does not fit the file."""
        if self.size - pos < _RECORD_HEADER.size:
            return None
        _, length = _RECORD_HEADER.unpack_from(self.data, pos)
        end = pos + _RECORD_HEADER.size + length
        return end if end <= self.size else None

    def _read(self, pos: int, end: int) -> list | None:
        """The records of ``[pos, end)`` (a chunk's inner records, CRC checked), or None where it does not read."""
        buffer = io.BytesIO(self.data[pos:end])
        out = []
        try:
            for record in StreamReader(buffer, skip_magic=True, validate_crcs=True).records:
                out.append(record)
        except EndOfFile:  # the reader asks for the next record past this one's end: done, if all was read
            return out if out and buffer.tell() == end - pos else None
        except Exception:  # noqa: BLE001 - any failure to read is damage, reported with its range
            return None
        return out

    def _resync(self, start: int) -> int | None:
        """The next position at or after ``start`` where a record reads: a chunk whose CRC holds, the data's end,
        or the trailing magic; None when there is none."""
        data, size = self.data, self.size
        chunk, data_end = bytes([0x06]), bytes([0x0F])
        pos = start
        while pos < size:
            c = data.find(chunk, pos)
            d = data.find(data_end, pos)
            candidates = [x for x in (c, d) if x != -1]
            if not candidates:
                break
            pos = min(candidates)
            end = self._record_end(pos)
            if end is not None and self._plausible(pos, end):
                records = self._read(pos, end)
                if records and (isinstance(records[0], DataEnd) or data[pos] == 0x06):
                    return pos
            pos += 1
        tail = size - len(MCAP0_MAGIC)
        return tail if tail >= start and data[tail:] == MCAP0_MAGIC and self.scan.message_count else None

    def _framed(self, pos: int, end: int) -> bool:
        """Whether the record at ``pos`` ends where the next begins: a record start or the trailing magic after
        it, and a message index exactly as long as its entries (it has no CRC: a flipped length bit would read,
        and send the reading into the middle of later records, past chunks that are whole)."""
        data = self.data
        if end != self.size - len(MCAP0_MAGIC) and (end >= self.size or data[end] not in _OPCODES):
            return end == self.size and self.size - pos >= _RECORD_HEADER.size  # a file cut after a record
        if data[pos] == 0x07 and end - pos >= _RECORD_HEADER.size + 6:
            (entries,) = struct.unpack_from("<I", data, pos + _RECORD_HEADER.size + 2)
            return end - pos == _RECORD_HEADER.size + 6 + entries
        return True

    def _plausible(self, pos: int, end: int) -> bool:
        """A resynchronisation candidate that is what it seems: a chunk with a CRC (this writer always writes one:
        a chunk without is never taken for one), a compression mcap knows and ordered times; a data end of its
        4 bytes; either followed by a record start or the trailing magic."""
        data = self.data
        if end != self.size - len(MCAP0_MAGIC) and (end >= self.size or data[end] not in _OPCODES):
            return False
        if data[pos] == 0x0F:
            return end - pos == _RECORD_HEADER.size + 4
        body = pos + _RECORD_HEADER.size
        if end - body < 32:
            return False
        t0, t1, size, crc, n = struct.unpack_from("<QQQII", data, body)
        return crc != 0 and t0 <= t1 and size < 1 << 32 and n <= 8 and \
            bytes(data[body + 32:body + 32 + n]) in (b"", b"zstd", b"lz4")

    # -- records ---------------------------------------------------------------------------------------
    def _take(self, record) -> None:
        scan = self.scan
        if isinstance(record, Message):
            ch = self.by_id.get(record.channel_id)
            if ch is None:
                known = self.summary_channels.get(record.channel_id)
                if known is None:
                    scan.lost_unknown_channel += 1
                    return
                self.schemas.setdefault(known.schema_id, self.summary_schemas.get(known.schema_id, ""))
                self._channel(known)
                ch = self.by_id[record.channel_id]
            _count(scan, ch, record.log_time)
            if self.on_message is not None and (self.topics is None or ch.topic in self.topics):
                self.on_message(ch, record)
        elif isinstance(record, Channel):
            self._channel(record)
        elif isinstance(record, Schema):
            self.schemas[record.id] = record.name
        elif isinstance(record, Header):
            scan.library = record.library
        elif isinstance(record, Metadata) and record.name == CLOCK_METADATA:
            scan.clock = dict(record.metadata)
        elif isinstance(record, Footer):
            scan.has_footer = True
            scan.has_summary = record.summary_start != 0

    def _channel(self, record: Channel) -> None:
        """Map a channel record's id to its topic's summary; a repeated record (every chunk carries its own) maps
        it again, and names the schema where an earlier copy's schema record was lost."""
        ch = self.scan.channels.get(record.topic)
        if ch is None:
            ch = self.scan.channels[record.topic] = ChannelSummary(
                record.topic, record.message_encoding, self.schemas.get(record.schema_id, ""))
        elif not ch.schema_name:
            ch.schema_name = self.schemas.get(record.schema_id, "")
        self.by_id[record.id] = ch

    def _channels_from_summary(self) -> None:
        """A closed file's summary repeats its schemas and channels: read them first, so a message whose
        channel record was lost with damaged bytes is still attributed (its topic joins the scan, in file
        order, at its first message)."""
        footer_at = self.size - len(MCAP0_MAGIC) - _RECORD_HEADER.size - 20
        if footer_at <= 0 or self.data[footer_at] != 0x02:
            return
        records = self._read(footer_at, self.size - len(MCAP0_MAGIC))
        if not records or not isinstance(records[0], Footer) or not 0 < records[0].summary_start < footer_at:
            return
        pos, schemas = records[0].summary_start, {}
        while pos < footer_at:
            end = self._record_end(pos)
            summary = self._read(pos, end) if end is not None else None
            if not summary:
                return
            for r in summary:
                if isinstance(r, Schema):
                    schemas[r.id] = r.name
                elif isinstance(r, Channel):
                    self.summary_channels[r.id] = r
            pos = end
        self.summary_schemas = schemas

    # -- words -----------------------------------------------------------------------------------------
    def _why(self, pos: int, end: int | None) -> str:
        opcode = self.data[pos]
        names = {0x01: "header", 0x02: "footer", 0x03: "schema", 0x04: "channel", 0x05: "message", 0x06: "chunk",
                 0x07: "message index", 0x08: "chunk index", 0x0C: "metadata", 0x0F: "data end"}
        name = names.get(opcode, f"opcode 0x{opcode:02X}")
        if end is None:
            return f"a {name} record whose length runs past the end of the file"
        return f"a {name} record that does not read (CRC or content)"

    def _lost(self, pos: int, end: int | None, nxt: int) -> str:
        """What the damaged bytes held: a chunk's time span (from its header, where plausible) and the messages
        its message index lists (the index records between its end and ``nxt``)."""
        words = []
        if self.data[pos] == 0x06 and pos + _RECORD_HEADER.size + _CHUNK_TIMES.size <= self.size:
            t0, t1 = _CHUNK_TIMES.unpack_from(self.data, pos + _RECORD_HEADER.size)
            known = [x for x in (self.scan.start_ns, self.scan.end_ns) if x is not None]
            if t0 <= t1 and (not known or (t1 - t0 < 3600 * NS_PER_S and abs(t0 - known[-1]) < 3600 * NS_PER_S)):
                words.append(f"messages logged {t0 / NS_PER_S:.3f}–{t1 / NS_PER_S:.3f} s")
        counted, at = 0, end
        while at is not None and at < nxt and self.data[at] == 0x07:
            index_end = self._record_end(at)
            index = self._read(at, index_end) if index_end is not None else None
            if not index or not isinstance(index[0], MessageIndex):
                break
            counted += len(index[0].records)
            at = index_end
        if counted:
            words.append(f"{counted} messages (its message index)")
        return ", ".join(words) or "what it held (no readable header or index)"


def _count(scan: LogScan, ch: ChannelSummary, log_ns: int) -> None:
    ch.count += 1
    ch.first_ns = log_ns if ch.first_ns is None else min(ch.first_ns, log_ns)
    ch.last_ns = log_ns if ch.last_ns is None else max(ch.last_ns, log_ns)
    scan.message_count += 1
    scan.start_ns = log_ns if scan.start_ns is None else min(scan.start_ns, log_ns)
    scan.end_ns = log_ns if scan.end_ns is None else max(scan.end_ns, log_ns)
