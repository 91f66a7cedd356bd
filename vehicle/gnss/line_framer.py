"""Bytes from a serial line or datagrams -> whole NMEA sentences, and the cut ones counted.

A sentence runs from ``$`` to its line end (CR LF; a bare LF is accepted). The receive side sees bytes
in arbitrary pieces — a serial read returns what the UART buffered, a datagram may hold several
sentences or part of one — so the framer keeps the unfinished tail between calls. A sentence is cut
when it does not start with ``$`` (the reader opened the port mid-sentence, bytes were lost), when a
``$`` starts a new sentence before the previous one ended (its end was lost), or when it grows past
``max_bytes`` without an end. Cut pieces are returned as such, so the parser counts them by their cause.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Line:
    """One line: ``text`` without its line end; ``cut`` when its framing shows it incomplete."""

    text: bytes
    cut: bool


class LineFramer:
    def __init__(self, max_bytes: int = 256):
        self._max = max_bytes
        self._tail = bytearray()
        self._overflowed = False  # the current line is already reported as cut: drop it up to its end

    def feed(self, data: bytes) -> list[Line]:
        """The lines that ``data`` completes (empty lines are skipped)."""
        out: list[Line] = []
        buf = self._tail
        buf += data
        start = 0
        while True:
            end = buf.find(b"\n", start)
            if end < 0:
                break
            self._emit(bytes(buf[start:end]).rstrip(b"\r"), out)
            start = end + 1
        del buf[:start]
        if len(buf) > self._max:
            if not self._overflowed:
                out.append(Line(bytes(buf[: self._max]), True))
            self._overflowed = True
            buf.clear()
        return out

    def _emit(self, line: bytes, out: list[Line]) -> None:
        if self._overflowed:  # the end of a line already counted as cut
            self._overflowed = False
            return
        if not line.strip():
            return
        pieces = line.split(b"$")
        head = pieces[0]
        if head.strip():
            # before the first $: the end of a sentence whose start was lost (or a ! encapsulation sentence
            # such as AIS, whole but of a type the parser does not take)
            out.append(Line(head, not head.lstrip().startswith(b"!")))
        for i, piece in enumerate(pieces[1:], start=1):
            last = i == len(pieces) - 1
            out.append(Line(b"$" + piece, not last))  # a $ that follows before the line end cut this one
