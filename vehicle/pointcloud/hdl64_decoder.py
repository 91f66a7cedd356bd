"""HDL-64E packets -> organised revolutions (pure: no socket, no clock; fed one payload at a time).

Checking a packet. A payload is rejected whole, and counted, when it is not 1206 bytes, when its
block ids are not upper/lower alternating (0xEEFF, 0xDDFF, ...), when a rotational position is
≥ 36000 (0.01° units) or when its time stamp is ≥ one hour of µs. ``add_packet`` returns a
``PacketStatus`` and never raises (ruckig style), so the receive thread cannot die on bad input.

Placing a firing. Each firing (an upper + a lower block) goes to column j of the organised grid
of ``calibration.azimuth_steps`` columns: k = round(α / step) in firing order (clamped to the last
column, so a firing just short of 360° never lands on the revolution's first column), j = (N − k) mod N
because our azimuth runs the other way (hdl64_packet). The point itself uses the packet's own
rotational position, not the column centre: that is what the sensor measured. Two firings in one
column (a real sensor's azimuths drift against a fixed grid): the later one wins.

Padding. A firing whose rotational positions repeat the previous firing's in the same packet and
whose 64 distance/intensity fields are all zero is padding (the simulator's encoder fills the last
packet of a scan whose column count is not a multiple of 6 this way) and is skipped. Dual-return
mode, whose blocks also repeat the azimuth, is not supported.

Cutting revolutions (decision). A revolution ends at the first of:
  1. every column of the grid has received a firing: delivered at once, ``complete``; firings that
     still arrive before the azimuth wraps are counted as ``late_firings`` and discarded (a real
     sensor's drifting azimuths can put one or two there);
  2. the azimuth wraps (a firing more than 180° below the previous one; a smaller step back is an
     out-of-order packet and stays in the revolution);
  3. a gap of more than ``max_packet_gap_us`` between packet time stamps (lost packets or a stopped
     sensor: the next packets must not be mixed into the same revolution; a sensor that restarts
     mid-turn after a completed revolution is not waited for to wrap).
A revolution ended by 2 or 3 with columns missing is delivered with those columns NaN and
``complete`` False, counted as incomplete; with fewer than ``min_column_fraction`` of its columns
(start-up, a long outage) it is not delivered, counted as dropped. Packets that stop mid-revolution
leave it pending: nothing is delivered, and the consumer's staleness check sees no new frame.

Time. A revolution keeps the time stamp of its first packet (µs since the top of the hour); the
full ``stamp_ns`` is recovered against the consumer's clock in ``to_frame`` (hdl64_packet).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from vehicle.pointcloud.hdl64_calibration import Hdl64Calibration
from vehicle.pointcloud.hdl64_packet import (
    AZIMUTH_UNITS_PER_TURN,
    BLOCK_SIZE,
    DISTANCE_UNIT_M,
    EXPECTED_BLOCK_IDS,
    FIRINGS_PER_PACKET,
    HEADER_STRUCT,
    LASERS,
    LASERS_PER_BLOCK,
    MICROSECONDS_PER_HOUR,
    PACKET_DTYPE,
    PACKET_SIZE,
    azimuth_rad_from_rotational_position,
    resolve_timestamp_ns,
)
from vehicle.pointcloud.source import PointCloudFrame

HALF_TURN_UNITS = AZIMUTH_UNITS_PER_TURN // 2
_EMPTY_LASERS = bytes(BLOCK_SIZE - 4)  # one block's 32 distance/intensity fields, all zero


class PacketStatus(enum.Enum):
    OK = "ok"
    WRONG_SIZE = "wrong size"
    BAD_BLOCK_ID = "bad block id"
    BAD_AZIMUTH = "rotational position ≥ 36000"
    BAD_TIMESTAMP = "time stamp ≥ 1 h"


@dataclass
class Hdl64DecoderCounters:
    """Counts since the decoder was made. ``malformed`` = the sum of the four rejection reasons."""

    packets: int = 0
    malformed: int = 0
    wrong_size: int = 0
    bad_block_id: int = 0
    bad_azimuth: int = 0
    bad_timestamp: int = 0
    revolutions: int = 0  # delivered (complete or not)
    incomplete: int = 0  # delivered with missing columns
    dropped: int = 0  # too few columns to deliver
    late_firings: int = 0  # arrived after their revolution was already complete (rule 1)


@dataclass(frozen=True)
class Hdl64Revolution:
    """One decoded revolution, organised like ``PointCloudFrame``; time still µs since the top of the hour."""

    timestamp_us: int
    points_sensor: np.ndarray  # (64 · N, 3) float32, NaN rows = no return or missing column
    ring: np.ndarray  # (64 · N,) uint8
    intensity: np.ndarray  # (64 · N,) uint8, 0 where no return
    missing_columns: int

    @property
    def complete(self) -> bool:
        return self.missing_columns == 0

    def to_frame(self, reference_ns: int) -> PointCloudFrame:
        """As a ``PointCloudFrame``, the hour of the time stamp taken as the one nearest ``reference_ns``."""
        return PointCloudFrame(resolve_timestamp_ns(self.timestamp_us, reference_ns), self.points_sensor,
                               self.ring, self.intensity, self.complete)


@dataclass
class _Pending:
    timestamp_us: int
    azimuth_steps: int
    payloads: list[bytes] = field(default_factory=list)
    firing_masks: list[list[bool]] = field(default_factory=list)
    seen: bytearray = field(init=False)  # per column: bit 1 = upper block seen, bit 2 = lower block seen
    covered: int = 0  # columns with both blocks seen

    def __post_init__(self) -> None:
        self.seen = bytearray(self.azimuth_steps)

    def mark(self, column: int, bit: int) -> None:
        before = self.seen[column]
        self.seen[column] = before | bit
        if before != 3 and self.seen[column] == 3:
            self.covered += 1


class Hdl64Decoder:
    """Assembles HDL-64E packets into revolutions; see the module docstring for every rule."""

    def __init__(self, calibration: Hdl64Calibration, min_column_fraction: float = 0.5,
                 max_packet_gap_us: int = 20_000):
        if not 0.0 < min_column_fraction <= 1.0:
            raise ValueError(f"min_column_fraction must be in (0, 1], got {min_column_fraction}")
        if not 0 < max_packet_gap_us < MICROSECONDS_PER_HOUR // 2:
            raise ValueError(f"max_packet_gap_us must be in (0, 30 min), got {max_packet_gap_us}")
        self.calibration = calibration
        self.min_column_fraction = float(min_column_fraction)
        self.max_packet_gap_us = int(max_packet_gap_us)
        self.counters = Hdl64DecoderCounters()
        n = calibration.azimuth_steps
        self._n = n
        self._cos_el = np.cos(calibration.elevation_rad)[:, None]
        self._sin_el = np.sin(calibration.elevation_rad)[:, None]
        self._ring = np.repeat(np.arange(LASERS, dtype=np.uint8), n)
        self._pending: _Pending | None = None
        self._last_azimuth: int | None = None
        self._last_timestamp_us: int | None = None  # of the last well-formed packet
        self._awaiting_wrap = False
        self._done: list[Hdl64Revolution] = []

    def column_of(self, rotational_position: int) -> int:
        """Organised column of a firing at ``rotational_position`` (0.01°)."""
        k = min(int(rotational_position * self._n / AZIMUTH_UNITS_PER_TURN + 0.5), self._n - 1)
        return (self._n - k) % self._n

    def add_packet(self, payload: bytes) -> PacketStatus:
        """Check one UDP payload and add its firings; completed revolutions wait in ``pop_revolutions``."""
        c = self.counters
        c.packets += 1
        status = self._check(payload)
        if status is not PacketStatus.OK:
            c.malformed += 1
            return status
        fields = HEADER_STRUCT.unpack_from(payload)
        azimuth, timestamp_us = fields[1:24:2], fields[24]
        if (self._last_timestamp_us is not None
                and abs(_circular_us(timestamp_us - self._last_timestamp_us)) > self.max_packet_gap_us):
            self._finish()  # rule 3; and whatever came before the gap says nothing about what follows
            self._awaiting_wrap = False
            self._last_azimuth = None
        self._last_timestamp_us = timestamp_us
        include = [False] * FIRINGS_PER_PACKET
        for f in range(FIRINGS_PER_PACKET):
            a_up, a_lo = azimuth[2 * f], azimuth[2 * f + 1]
            if self._last_azimuth is not None and a_up < self._last_azimuth - HALF_TURN_UNITS:
                self._keep(payload, include)
                include = [False] * FIRINGS_PER_PACKET
                self._finish()
                self._awaiting_wrap = False
            self._last_azimuth = a_up
            if self._awaiting_wrap:
                c.late_firings += 1
                continue
            if f > 0 and a_up == azimuth[2 * f - 2] and a_lo == azimuth[2 * f - 1] and _is_empty(payload, f):
                continue  # padding
            if self._pending is None:
                self._pending = _Pending(timestamp_us, self._n)
            self._pending.mark(self.column_of(a_up), 1)
            self._pending.mark(self.column_of(a_lo), 2)
            include[f] = True
        self._keep(payload, include)
        if self._pending is not None:
            if self._pending.covered == self._n:
                self._finish()
                self._awaiting_wrap = True
        return PacketStatus.OK

    def pop_revolutions(self) -> list[Hdl64Revolution]:
        """Revolutions completed since the last call, oldest first."""
        done, self._done = self._done, []
        return done

    def _check(self, payload: bytes) -> PacketStatus:
        c = self.counters
        if len(payload) != PACKET_SIZE:
            c.wrong_size += 1
            return PacketStatus.WRONG_SIZE
        fields = HEADER_STRUCT.unpack_from(payload)
        if fields[0:24:2] != EXPECTED_BLOCK_IDS:
            c.bad_block_id += 1
            return PacketStatus.BAD_BLOCK_ID
        if max(fields[1:24:2]) >= AZIMUTH_UNITS_PER_TURN:
            c.bad_azimuth += 1
            return PacketStatus.BAD_AZIMUTH
        if fields[24] >= MICROSECONDS_PER_HOUR:
            c.bad_timestamp += 1
            return PacketStatus.BAD_TIMESTAMP
        return PacketStatus.OK

    def _keep(self, payload: bytes, include: list[bool]) -> None:
        if self._pending is not None and any(include):
            self._pending.payloads.append(payload)
            self._pending.firing_masks.append(include)

    def _finish(self) -> None:
        p, self._pending = self._pending, None
        if p is None or not p.payloads:
            return
        c = self.counters
        if p.covered < self.min_column_fraction * self._n:
            c.dropped += 1
            return
        self._done.append(self._decode(p))
        c.revolutions += 1
        if p.covered < self._n:
            c.incomplete += 1

    def _decode(self, p: _Pending) -> Hdl64Revolution:
        """All packets of a revolution at once (one numpy pass instead of 171 small ones)."""
        n = self._n
        blocks = np.frombuffer(b"".join(p.payloads), dtype=PACKET_DTYPE)["blocks"]
        mask = np.array(p.firing_masks, dtype=bool)
        units = np.zeros((LASERS, n), dtype=np.uint16)
        intensity = np.zeros((LASERS, n), dtype=np.uint8)
        azimuth = np.zeros((LASERS, n), dtype=np.int64)
        for half in (0, 1):  # upper blocks (lasers 0–31), lower blocks (32–63)
            b = blocks[:, half::2][mask]  # (firings, ) in arrival order
            k = np.minimum((b["azimuth"].astype(np.int64) * n + AZIMUTH_UNITS_PER_TURN // 2) // AZIMUTH_UNITS_PER_TURN,
                           n - 1)
            col = (n - k) % n
            _, last_first = np.unique(col[::-1], return_index=True)
            keep = len(col) - 1 - last_first  # the last firing of each column wins
            rows = slice(half * LASERS_PER_BLOCK, (half + 1) * LASERS_PER_BLOCK)
            units[rows, col[keep]] = b["lasers"]["distance"][keep].T
            intensity[rows, col[keep]] = b["lasers"]["intensity"][keep].T
            azimuth[rows, col[keep]] = b["azimuth"][keep][None, :]
        r = np.where(units > 0, units * DISTANCE_UNIT_M, np.nan)
        phi = azimuth_rad_from_rotational_position(azimuth)
        horizontal = r * self._cos_el
        points = np.stack([horizontal * np.cos(phi), horizontal * np.sin(phi), r * self._sin_el], axis=-1)
        intensity[units == 0] = 0
        return Hdl64Revolution(p.timestamp_us, points.reshape(-1, 3).astype(np.float32), self._ring.copy(),
                               intensity.reshape(-1), n - p.covered)


def _circular_us(d: int) -> int:
    """A time-stamp difference folded into [−30 min, 30 min) (the stamp wraps every hour)."""
    return (d + MICROSECONDS_PER_HOUR // 2) % MICROSECONDS_PER_HOUR - MICROSECONDS_PER_HOUR // 2


def _is_empty(payload: bytes, firing: int) -> bool:
    """Both blocks of ``firing`` have every distance and intensity zero."""
    o = 2 * firing * BLOCK_SIZE
    return (payload[o + 4:o + BLOCK_SIZE] == _EMPTY_LASERS
            and payload[o + BLOCK_SIZE + 4:o + 2 * BLOCK_SIZE] == _EMPTY_LASERS)
