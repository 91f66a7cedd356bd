"""An NMEA byte stream -> ``GnssFix`` and ``HeadingSample``s, with every rejected sentence counted by cause.

The whole decoding chain without I/O or threads — framing (line_framer.py), parsing (sentence_parser.py),
epochs (epoch_assembler.py) — so that a receive thread, a test and a replay of logged bytes run the same
code: ``feed(data, rx_ns)`` with the bytes and their arrival time, ``flush_if_quiet(now_ns)`` to end an
epoch after the line went quiet, ``take()`` for what was produced since the last take.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from dataclasses import dataclass

from vehicle.estimation.estimator_inputs import GnssFix, HeadingSample
from vehicle.gnss.epoch_assembler import EpochAssembler
from vehicle.gnss.grid_north import GridNorth
from vehicle.gnss.line_framer import LineFramer
from vehicle.gnss.nmea_config import NmeaConfig
from vehicle.gnss.nmea_stats import NmeaStats
from vehicle.gnss.sentence_parser import Rejected, SentenceParser


@dataclass(frozen=True)
class NmeaBatch:
    """Fixes and headings in arrival order (each list oldest first); both empty when nothing new came."""

    fixes: tuple[GnssFix, ...] = ()
    headings: tuple[HeadingSample, ...] = ()

    @property
    def newest_fix(self) -> GnssFix | None:
        return self.fixes[-1] if self.fixes else None

    @property
    def newest_heading(self) -> HeadingSample | None:
        return self.headings[-1] if self.headings else None


class NmeaDecoder:
    def __init__(self, config: NmeaConfig, frame):
        """``frame``: the world frame (foundation.geo.LocalUtmFrame): courses and headings become its yaws."""
        self.config = config
        self._framer = LineFramer(config.max_sentence_bytes)
        self._parser = SentenceParser(config.accepted_talkers, config.accept_estimated_heading)
        self._epochs = EpochAssembler(config, GridNorth(frame))
        self._fixes: deque[GnssFix] = deque()
        self._headings: deque[HeadingSample] = deque()
        self._counts = {"bytes": 0, "sentences": 0, "accepted": 0, "fixes": 0, "headings": 0, "superseded": 0,
                        "receive_errors": 0, **{f"rejected_{c}": 0 for c in ("checksum", "parse", "truncated",
                                                                            "unsupported")}}
        self._last_rejection: str | None = None

    def feed(self, data: bytes, rx_ns: int) -> None:
        """Bytes that arrived at ``rx_ns``. Never raises."""
        self._counts["bytes"] += len(data)
        for line in self._framer.feed(data):
            self._counts["sentences"] += 1
            try:
                record = self._parser.parse(line.text, line.cut)
            except Rejected as rejection:
                self._counts[f"rejected_{rejection.cause}"] += 1
                self._last_rejection = f"{rejection.cause}: {rejection.reason}"
                continue
            try:
                produced = self._epochs.add(record, rx_ns)
            except Exception as exc:  # a value the projection cannot take; nothing may raise into the loop
                self._counts["rejected_parse"] += 1
                self._last_rejection = f"parse: {type(record).__name__} not usable: {exc!r}"
                continue
            self._counts["accepted"] += 1
            self._keep(produced)
        self._epochs.heard(rx_ns)

    def flush_if_quiet(self, now_ns: int) -> None:
        """End the pending epoch if the line has been quiet for ``epoch_gap_s`` before ``now_ns``."""
        try:
            produced = self._epochs.flush_if_quiet(now_ns)
        except Exception as exc:  # as in feed: counted, never raised
            self._counts["rejected_parse"] += 1
            self._last_rejection = f"parse: epoch not usable: {exc!r}"
            return
        self._keep(produced)

    def receive_error(self) -> None:
        """Count a socket / serial error of whoever reads the bytes."""
        self._counts["receive_errors"] += 1

    def take(self) -> NmeaBatch:
        """Everything produced since the last take (then forgotten)."""
        batch = NmeaBatch(tuple(self._fixes), tuple(self._headings))
        self._fixes.clear()
        self._headings.clear()
        return batch

    @property
    def stats(self) -> NmeaStats:
        return dataclasses.replace(NmeaStats(**self._counts), last_rejection=self._last_rejection,
                                   headings_invalid=self._epochs.headings_invalid,
                                   epochs_without_gga=self._epochs.epochs_without_gga)

    def _keep(self, produced) -> None:
        for item in produced:
            queue, key = (self._fixes, "fixes") if isinstance(item, GnssFix) else (self._headings, "headings")
            self._counts[key] += 1
            queue.append(item)
            if len(queue) > self.config.max_pending:
                queue.popleft()
                self._counts["superseded"] += 1
