"""The byte sink under the MCAP writers of the runtime log and the recorder: a file that is a valid MCAP
after every commit.

``mcap.writer.Writer`` writes to this object as to a stream. Nothing reaches the disk until
``commit()``, which writes everything buffered since the last commit in one ``pwrite`` at the end of
the committed data, followed by a provisional trailer (DataEnd + Footer with ``summary_start = 0`` +
magic). The next commit overwrites that trailer. So a process killed with SIGKILL between commits
leaves a complete MCAP file without a summary, which every reader opens (a seeking reader finds the
footer, sees there is no summary and reads linearly). A kill *during* the one ``pwrite`` of a commit
can leave a partly written chunk in place of the trailer: readers then stop at the last complete
record (``foundation.mcap.log_scan`` reports the file as truncated), so the loss is that one chunk.

``close()`` is for a file whose writer has finished: it writes the rest (summary, real footer) and
truncates to the written length.
"""

from __future__ import annotations

import os
from pathlib import Path

from mcap.data_stream import RecordBuilder
from mcap.records import DataEnd, Footer
from mcap.writer import MCAP0_MAGIC


def _provisional_trailer() -> bytes:
    """DataEnd (no data CRC) + Footer (no summary) + magic: what makes the committed prefix a valid file."""
    builder = RecordBuilder()
    DataEnd(data_section_crc=0).write(builder)
    Footer(summary_start=0, summary_offset_start=0, summary_crc=0).write(builder)
    return builder.end() + MCAP0_MAGIC


PROVISIONAL_TRAILER = _provisional_trailer()


class CrashSafeSink:
    """Write-only stream for ``mcap.writer.Writer``; see the module docstring for the guarantee.

    The file is created exclusively: an existing file is never overwritten (``FileExistsError``; a
    command that replaces one writes a new file under a temporary name and renames it when it is closed,
    foundation/output_file.py). ``fsync=True`` makes every commit durable on power loss too, not only on
    a process kill.
    """

    def __init__(self, path: str | Path, fsync: bool = True):
        self.path = Path(path)
        self._fsync = fsync
        self._fd: int | None = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o644)
        self._committed = 0
        self._pending = bytearray()

    # --- the stream interface the MCAP writer uses -------------------------------------------------
    def write(self, data: bytes) -> int:
        self._pending += data
        return len(data)

    def tell(self) -> int:
        """Logical position: bytes committed plus bytes buffered (the trailer is not counted)."""
        return self._committed + len(self._pending)

    def flush(self) -> None:
        """No-op: the writer's ``flush()`` finalises a chunk; making it durable is ``commit()``'s job."""

    # --- ours ---------------------------------------------------------------------------------------
    @property
    def committed_bytes(self) -> int:
        return self._committed

    @property
    def has_pending(self) -> bool:
        return bool(self._pending)

    def commit(self) -> None:
        """Write the buffered bytes plus the provisional trailer; no-op when nothing is buffered."""
        if self._pending:
            self._write_at_end(bytes(self._pending) + PROVISIONAL_TRAILER)

    def close(self) -> None:
        """Write what is buffered (the finished writer's summary and footer), truncate, close. Idempotent."""
        if self._fd is None:
            return
        try:
            self._write_at_end(bytes(self._pending))
            os.ftruncate(self._fd, self._committed)
            if self._fsync:
                os.fsync(self._fd)
        finally:
            self.abandon()

    def abandon(self) -> None:
        """Close the descriptor without writing (after an I/O error); the file keeps its last commit."""
        if self._fd is not None:
            fd, self._fd = self._fd, None
            os.close(fd)

    def _write_at_end(self, blob: bytes) -> None:
        if self._fd is None:
            raise ValueError(f"{self.path}: sink is closed")
        view = memoryview(blob)
        offset = self._committed
        while view:
            n = os.pwrite(self._fd, view, offset)
            view, offset = view[n:], offset + n
        if self._fsync:
            os.fsync(self._fd)
        self._committed += len(self._pending)
        self._pending.clear()
