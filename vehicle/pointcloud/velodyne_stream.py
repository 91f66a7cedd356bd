"""Velodyne HDL-64E / VLP-16 / VLP-32C packets -> organised revolutions, decoded by velodyne-decoder.

The path for a real sensor with the vendor's calibration (docs/lidar_packets.md "Models"): this module
checks each datagram, cuts revolutions, and hands each revolution's packets to velodyne-decoder's
``ScanDecoder``, which applies every per-laser correction of the calibration (vertical and rotational
angle, distance and offset corrections, the per-laser firing-time azimuth interpolation of the
VLP-16 / VLP-32C). The points are then placed in the organised grid: row = ring (lasers in
elevation order, 0 = uppermost, ``LaserCalibration.ring_of_laser``), column from the firing's
rotational position exactly as ``Hdl64Decoder`` does (k = round(α / step), j = (N − k) mod N).
Pure: no socket, no clock; ``add_packet`` never raises.

Checks (a failing datagram is rejected whole and counted by reason): size 1206; block ids
(HDL-64E: upper/lower alternating; VLP: every block 0xEEFF); rotational position < 36000; time
stamp < 1 h of µs; for the VLPs the factory bytes: return-mode byte 0x37 strongest / 0x38 last /
0x39 dual and product id 0x22 (VLP-16) / 0x28 (VLP-32C); and that the packet can give the return
the configuration asks for (``wrong_return_mode``: "last" from a sensor sending strongest, "dual"
from a single-return sensor). Then the content's plausibility (vehicle/pointcloud/packet_plausibility.py):
the block positions following the model's firing sequence (``azimuth_sequence``), and the time stamp neither
before the last accepted packet's (``timestamp_back``) nor more than ``max_timestamp_jump_us`` after it
(``timestamp_jump``; a sensor that paused longer costs three packets, the fourth restarts the timeline).

Returns. strongest / last from dual-return packets: the points velodyne-decoder labels strongest
(return type bit 1) / last (bit 2). dual: the frame holds two organised grids one after the
other — rows [0, L·N) the strongest return, rows [L·N, 2·L·N) the last return where it is a
different point (NaN where the last return is the strongest one) — ring repeated for both.
The HDL-64E's own dual-return format is not decoded (configuration refuses it).

Revolutions end as in ``Hdl64Decoder``: every column filled (delivered at once), the azimuth
wrapping (> 180° back), or a time-stamp gap > ``max_packet_gap_us``; fewer than
``min_column_fraction`` of the columns: dropped and counted.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

import numpy as np
import velodyne_decoder as vd

from vehicle.pointcloud.hdl64_decoder import Hdl64DecoderCounters, Hdl64Revolution, PacketStatus
from vehicle.pointcloud.hdl64_packet import (
    AZIMUTH_UNITS_PER_TURN,
    LOWER_BLOCK_ID,
    MICROSECONDS_PER_HOUR,
    PACKET_SIZE,
    UPPER_BLOCK_ID,
)
from vehicle.pointcloud.laser_calibration import LaserCalibration
from vehicle.pointcloud.packet_plausibility import (
    DEFAULT_MAX_JUMP_US,
    FiringSequenceCheck,
    PlausibilityStatus,
    TimestampCheck,
)

HALF_TURN_UNITS = AZIMUTH_UNITS_PER_TURN // 2
HEADER = struct.Struct("<" + "HH96x" * 12 + "IBB")
RETURN_MODE_BYTE = {"strongest": 0x37, "last": 0x38, "dual": 0x39}
PRODUCT_ID = {"vlp16": 0x22, "vlp32c": 0x28}
VD_MODEL = {"hdl64e": vd.Model.HDL64E_S3, "vlp16": vd.Model.VLP16, "vlp32c": vd.Model.VLP32C}
# Firings (azimuth columns of all lasers) per block in single-return mode.
FIRINGS_PER_BLOCK = {"hdl64e": 0.5, "vlp16": 2, "vlp32c": 1}
_STRONGEST, _LAST = 1, 2  # velodyne-decoder's return_type bits
DECODE_CHUNK_PACKETS = 16


class StreamStatus:
    """Rejection reasons beyond ``PacketStatus`` (plain strings: ``PacketStatus`` is closed)."""

    WRONG_MODEL = "wrong product id"
    BAD_FACTORY = "unknown return-mode byte"
    WRONG_RETURN_MODE = "packet cannot give the configured return"


@dataclass
class VelodyneDecoderCounters(Hdl64DecoderCounters):
    """The HDL-64E decoder's counts, the three rejections only a stream of any model can have, and the
    plausibility of a well-formed packet's content (vehicle/pointcloud/packet_plausibility.py); ``malformed``
    counts them all."""

    wrong_model: int = 0
    bad_factory: int = 0
    wrong_return_mode: int = 0
    azimuth_sequence: int = 0  # positions that do not follow the firing sequence (packet_plausibility)
    timestamp_back: int = 0    # a time stamp before the last accepted packet's
    timestamp_jump: int = 0    # a time stamp beyond max_timestamp_jump_us after it


@dataclass
class _Pending:
    timestamp_us: int
    n: int
    payloads: list[bytes] = field(default_factory=list)
    masks: list[list[bool]] = field(default_factory=list)
    azimuths: list[list[int]] = field(default_factory=list)
    seen: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.seen = np.zeros(self.n, dtype=bool)


class VelodyneStreamDecoder:
    """Assembles one model's packets into organised revolutions; see the module docstring."""

    def __init__(self, calibration: LaserCalibration, azimuth_steps: int, return_mode: str = "strongest",
                 min_column_fraction: float = 0.5, max_packet_gap_us: int = 20_000,
                 max_timestamp_jump_us: int = DEFAULT_MAX_JUMP_US):
        if return_mode not in RETURN_MODE_BYTE:
            raise ValueError(f"return_mode must be strongest, last or dual, got {return_mode!r}")
        if calibration.model == "hdl64e" and return_mode == "dual":
            raise ValueError("the HDL-64E's dual-return packets are not decoded; use strongest or last")
        if not 6 <= int(azimuth_steps) <= 36000:
            raise ValueError(f"azimuth_steps must be in [6, 36000], got {azimuth_steps}")
        if not 0.0 < min_column_fraction <= 1.0:
            raise ValueError(f"min_column_fraction must be in (0, 1], got {min_column_fraction}")
        self.calibration = calibration
        self.model = calibration.model
        self.return_mode = return_mode
        self.azimuth_steps = self._n = int(azimuth_steps)
        self.min_column_fraction = float(min_column_fraction)
        self.max_packet_gap_us = int(max_packet_gap_us)
        self.counters = VelodyneDecoderCounters()
        self._lasers = calibration.n_lasers
        config = vd.Config(model=VD_MODEL[self.model], calibration=vd.Calibration.from_string(calibration.to_yaml()))
        config.min_range, config.max_range = 0.001, 1000.0
        self._vd = vd.ScanDecoder(config)
        self._ring_flip = self._lasers - 1  # velodyne-decoder numbers rings from the lowest laser
        self._expected_ids = ((UPPER_BLOCK_ID, LOWER_BLOCK_ID) * 6 if self.model == "hdl64e"
                              else (UPPER_BLOCK_ID,) * 12)
        self._firing_sequence = FiringSequenceCheck(self.model, self._n)
        self._timestamps = TimestampCheck(max_timestamp_jump_us)
        self._pending: _Pending | None = None
        self._last_azimuth: int | None = None
        self._last_timestamp_us: int | None = None
        self._awaiting_wrap = False
        self._done: list[Hdl64Revolution] = []

    @property
    def rows_per_frame(self) -> int:
        return self._lasers * self._n * (2 if self.return_mode == "dual" else 1)

    def column_of(self, rotational_position: int) -> int:
        k = min(int(rotational_position * self._n / AZIMUTH_UNITS_PER_TURN + 0.5), self._n - 1)
        return (self._n - k) % self._n

    # ------------------------------------------------------------------ packets
    def add_packet(self, payload: bytes) -> PacketStatus | str:
        c = self.counters
        c.packets += 1
        status, fields = self._check(payload)
        if status is not PacketStatus.OK:
            c.malformed += 1
            if status not in (PlausibilityStatus.TIMESTAMP_BACK, PlausibilityStatus.TIMESTAMP_JUMP):
                self._timestamps.interrupt()
            return status
        azimuth, timestamp_us, mode = fields[1:24:2], fields[24], fields[25]
        if (self._last_timestamp_us is not None
                and abs(_circular_us(timestamp_us - self._last_timestamp_us)) > self.max_packet_gap_us):
            self._finish()
            self._awaiting_wrap = False
            self._last_azimuth = None
        self._last_timestamp_us = timestamp_us
        firing_az = self._firing_azimuths(azimuth, dual=self.model != "hdl64e" and mode == RETURN_MODE_BYTE["dual"])
        include = [False] * len(firing_az)
        for f, a in enumerate(firing_az):
            if self._last_azimuth is not None and a < self._last_azimuth - HALF_TURN_UNITS:
                self._keep(payload, include, firing_az)
                include = [False] * len(firing_az)
                self._finish()
                self._awaiting_wrap = False
            self._last_azimuth = a
            if self._awaiting_wrap:
                c.late_firings += 1
                continue
            if f > 0 and a == firing_az[f - 1]:
                continue  # padding (the encoder's) or a repeated firing: the first one counts
            if self._pending is None:
                self._pending = _Pending(timestamp_us, self._n)
            self._pending.seen[self.column_of(a)] = True
            include[f] = True
        self._keep(payload, include, firing_az)
        if self._pending is not None and self._pending.seen.all():
            self._finish()
            self._awaiting_wrap = True
        return PacketStatus.OK

    def pop_revolutions(self) -> list[Hdl64Revolution]:
        done, self._done = self._done, []
        return done

    def _check(self, payload: bytes):
        c = self.counters
        if len(payload) != PACKET_SIZE:
            c.wrong_size += 1
            return PacketStatus.WRONG_SIZE, None
        fields = HEADER.unpack_from(payload)
        if fields[0:24:2] != self._expected_ids:
            c.bad_block_id += 1
            return PacketStatus.BAD_BLOCK_ID, None
        if max(fields[1:24:2]) >= AZIMUTH_UNITS_PER_TURN:
            c.bad_azimuth += 1
            return PacketStatus.BAD_AZIMUTH, None
        if fields[24] >= MICROSECONDS_PER_HOUR:
            c.bad_timestamp += 1
            return PacketStatus.BAD_TIMESTAMP, None
        if self.model != "hdl64e":
            mode, product = fields[25], fields[26]
            if product != PRODUCT_ID[self.model]:
                c.wrong_model += 1
                return StreamStatus.WRONG_MODEL, None
            if mode not in RETURN_MODE_BYTE.values():
                c.bad_factory += 1
                return StreamStatus.BAD_FACTORY, None
            wanted = RETURN_MODE_BYTE[self.return_mode]
            if mode != RETURN_MODE_BYTE["dual"] and mode != wanted:
                c.wrong_return_mode += 1
                return StreamStatus.WRONG_RETURN_MODE, None
        dual = self.model != "hdl64e" and fields[25] == RETURN_MODE_BYTE["dual"]
        if not self._firing_sequence.ok(fields[1:24:2], dual):
            c.azimuth_sequence += 1
            return PlausibilityStatus.AZIMUTH_SEQUENCE, None
        late = self._timestamps.check(fields[24])  # last: a packet rejected above moves no timeline
        if late is not None:
            if late is PlausibilityStatus.TIMESTAMP_BACK:
                c.timestamp_back += 1
            else:
                c.timestamp_jump += 1
            return late, None
        return PacketStatus.OK, fields

    def _firing_azimuths(self, block_az: tuple, dual: bool) -> list[int]:
        """Rotational position of each firing of a packet, in velodyne-decoder's column order."""
        if self.model == "hdl64e":
            return list(block_az[0::2])
        blocks = list(block_az[0::2]) if dual else list(block_az)
        if self.model == "vlp32c":
            return blocks
        out = []  # VLP-16: two firing sequences per block, the second half-way to the next block
        for b, a in enumerate(blocks):
            nxt = blocks[b + 1] if b + 1 < len(blocks) else None
            step = ((nxt - a) % AZIMUTH_UNITS_PER_TURN if nxt is not None
                    else (a - blocks[b - 1]) % AZIMUTH_UNITS_PER_TURN)
            out += [a, (a + step // 2) % AZIMUTH_UNITS_PER_TURN]
        return out

    def _keep(self, payload: bytes, include: list[bool], firing_az: list[int]) -> None:
        if self._pending is not None and any(include):
            self._pending.payloads.append(payload)
            self._pending.masks.append(include)
            self._pending.azimuths.append(firing_az)

    def _finish(self) -> None:
        p, self._pending = self._pending, None
        if p is None or not p.payloads:
            return
        c = self.counters
        covered = int(p.seen.sum())
        if covered < self.min_column_fraction * self._n:
            c.dropped += 1
            return
        try:
            revolution = self._decode(p, covered)
        except Exception:  # noqa: BLE001 - a decoder failure on sensor data is a dropped revolution, never a crash
            c.dropped += 1
            return
        self._done.append(revolution)
        c.revolutions += 1
        if covered < self._n:
            c.incomplete += 1

    def _decode(self, p: _Pending, covered: int) -> Hdl64Revolution:
        # velodyne-decoder holds the GIL while it decodes (≈ 60 µs per HDL-64E packet): a few packets at a
        # time, so the control loop's thread gets the interpreter back within about a millisecond
        parts, first_firing = [], 0
        for start in range(0, len(p.payloads), DECODE_CHUNK_PACKETS):
            packets = vd.PacketVector()
            for payload in p.payloads[start:start + DECODE_CHUNK_PACKETS]:
                packets.append(vd.VelodynePacket(0.0, payload))
            _, chunk = self._vd.decode(packets)
            chunk = np.array(chunk, dtype=np.float32, copy=True).reshape(-1, 8)
            chunk[:, 5] += first_firing
            parts.append(chunk)
            first_firing += sum(len(az) for az in p.azimuths[start:start + DECODE_CHUNK_PACKETS])
        pts = np.concatenate(parts) if parts else np.zeros((0, 8), np.float32)
        az_units = np.array([a for az in p.azimuths for a in az], dtype=np.int64)
        k = np.minimum((az_units * self._n + AZIMUTH_UNITS_PER_TURN // 2) // AZIMUTH_UNITS_PER_TURN, self._n - 1)
        firing_col = (self._n - k) % self._n
        included = np.array([m for mask in p.masks for m in mask], dtype=bool)
        n, lasers = self._n, self._lasers
        grids = 2 if self.return_mode == "dual" else 1
        points = np.full((grids, lasers, n, 3), np.nan, dtype=np.float32)
        intensity = np.zeros((grids, lasers, n), dtype=np.uint8)
        if len(pts):
            column = pts[:, 5].astype(np.int64)
            ok = (column >= 0) & (column < len(included))
            ok[ok] &= included[column[ok]]
            pts, column = pts[ok], column[ok]
            ring = self._ring_flip - pts[:, 6].astype(np.int64)
            col = firing_col[column]
            kind = pts[:, 7].astype(np.int64)
            if self.model == "hdl64e":  # single return: every point, whatever label it carries
                selections = [np.ones(len(kind), dtype=bool)]
            elif self.return_mode == "dual":
                selections = [(kind & _STRONGEST) != 0, ((kind & _LAST) != 0) & ((kind & _STRONGEST) == 0)]
            else:  # single-return packets of the configured mode carry that return only
                single = (kind & (_STRONGEST | _LAST)) == 0
                selections = [single | ((kind & (_LAST if self.return_mode == "last" else _STRONGEST)) != 0)]
            for g, sel in enumerate(selections):
                points[g, ring[sel], col[sel]] = pts[sel, :3]
                intensity[g, ring[sel], col[sel]] = np.clip(np.rint(pts[sel, 3]), 0, 255).astype(np.uint8)
        ring_ids = np.tile(np.repeat(np.arange(lasers, dtype=np.uint8), n), grids)
        return Hdl64Revolution(p.timestamp_us, points.reshape(-1, 3), ring_ids, intensity.reshape(-1),
                               n - covered)


def _circular_us(d: int) -> int:
    return (d + MICROSECONDS_PER_HOUR // 2) % MICROSECONDS_PER_HOUR - MICROSECONDS_PER_HOUR // 2
