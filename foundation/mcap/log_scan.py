"""Read a runtime log linearly, whatever state it was left in.

A file closed by ``RuntimeLog.close()`` has a summary; a file of a killed writer has none (it ends in
a provisional footer) or, if the kill hit a write, ends inside a record. ``scan_log`` reads all three
the same way, record by record from the start, and reports which it was; it never needs the summary.
"""

from __future__ import annotations

from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel, Footer, Header, Message, Metadata, Schema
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
    truncated: str | None = None       # why reading stopped early (kill during a write, corruption); None: read to the end
    clock: dict[str, str] | None = None  # the offroad.clock metadata (monotonic/UTC pair), if any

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


MessageCallback = Callable[[ChannelSummary, Message], None]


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
    schemas: dict[int, str] = {}
    by_id: dict[int, ChannelSummary] = {}
    with open(path, "rb") as fh:
        if fh.read(len(MCAP0_MAGIC)) != MCAP0_MAGIC:
            raise ValueError(f"{path}: not an MCAP file (no MCAP magic at the start)")
        fh.seek(0)
        records = iter(StreamReader(fh, validate_crcs=True).records)
        while True:
            try:
                record = next(records)
            except StopIteration:
                break
            except Exception as exc:  # noqa: BLE001 - any parse failure past the magic is a truncation
                scan.truncated = f"{type(exc).__name__}: {exc}".rstrip(": ")
                break
            if isinstance(record, Message):
                ch = by_id.get(record.channel_id)
                if ch is None:
                    scan.truncated = f"message on unknown channel id {record.channel_id}"
                    break
                _count(scan, ch, record.log_time)
                if on_message is not None and (topics is None or ch.topic in topics):
                    on_message(ch, record)
            elif isinstance(record, Channel):
                ch = scan.channels.get(record.topic)
                if ch is None:
                    ch = scan.channels[record.topic] = ChannelSummary(
                        record.topic, record.message_encoding, schemas.get(record.schema_id, ""))
                by_id[record.id] = ch
            elif isinstance(record, Schema):
                schemas[record.id] = record.name
            elif isinstance(record, Header):
                scan.library = record.library
            elif isinstance(record, Metadata) and record.name == CLOCK_METADATA:
                scan.clock = dict(record.metadata)
            elif isinstance(record, Footer):
                scan.has_footer = True
                scan.has_summary = record.summary_start != 0
    if scan.library == "" and scan.message_count == 0 and scan.truncated:
        raise ValueError(f"{path}: not a readable MCAP file ({scan.truncated})")
    return scan


def _count(scan: LogScan, ch: ChannelSummary, log_ns: int) -> None:
    ch.count += 1
    ch.first_ns = log_ns if ch.first_ns is None else min(ch.first_ns, log_ns)
    ch.last_ns = log_ns if ch.last_ns is None else max(ch.last_ns, log_ns)
    scan.message_count += 1
    scan.start_ns = log_ns if scan.start_ns is None else min(scan.start_ns, log_ns)
    scan.end_ns = log_ns if scan.end_ns is None else max(scan.end_ns, log_ns)
