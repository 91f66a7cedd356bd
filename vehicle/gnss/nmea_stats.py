"""Counters of an NMEA stream: what arrived, what was used, what was rejected and why."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class NmeaStats:
    """A snapshot since the decoder was made.

    bytes: bytes received. sentences: lines framed (rejected ones included). accepted: sentences used.
    rejected_checksum / rejected_parse / rejected_truncated / rejected_unsupported: sentences not used, by
    cause (sentence_parser.py). fixes / headings: GnssFix / HeadingSample produced. headings_invalid: HDT
    / THS that said their heading is not valid (empty, THS mode V). epochs_without_gga: epochs of RMC /
    VTG / GST alone (no fix without the GGA's quality). superseded: fixes or headings dropped because
    more than ``max_pending`` waited for a poll. receive_errors: socket or serial errors (the receive
    thread carries on). last_rejection: why the latest rejected sentence was rejected."""

    bytes: int = 0
    sentences: int = 0
    accepted: int = 0
    rejected_checksum: int = 0
    rejected_parse: int = 0
    rejected_truncated: int = 0
    rejected_unsupported: int = 0
    fixes: int = 0
    headings: int = 0
    headings_invalid: int = 0
    epochs_without_gga: int = 0
    superseded: int = 0
    receive_errors: int = 0
    last_rejection: str | None = None

    @property
    def rejected(self) -> int:
        return self.rejected_checksum + self.rejected_parse + self.rejected_truncated + self.rejected_unsupported
