"""Plausibility of a well-formed Velodyne packet's content, checked before it is decoded (docs/lidar_packets.md).

A datagram of the right length and block flags can still carry nonsense — random bytes that happen to frame, a
packet of another sensor, an old packet played again — which velodyne-decoder would turn into points. What a
genuine packet of the configured model always satisfies, and a random one does not:

- **Firing sequence** (``azimuth_sequence``): the rotational positions of a packet's firings advance, modulo a
  turn, by no more than ``max_step`` units (0.01°) a firing — the sensor turns one way, at its configured
  resolution: ``max_step`` = 2 × ⌈36000 / azimuth_steps⌉ + 2 (twice the nominal step, for the spin rate's
  wobble, and ±1 for the rounding). A step of 0 is allowed: the last firings of a turn repeat (padding).
  Blocks that fire together carry one position: the HDL-64E's upper and lower block of each firing, and in a
  VLP's dual-return packet each pair of blocks (last, strongest). A VLP-16 block holds two firing sequences,
  so its blocks advance by up to twice ``max_step``. Random positions pass a step with p ≈ max_step / 36000
  (0.2 % at 1024 columns), eleven steps with p < 10⁻²⁹.
- **Time** (``timestamp_back``, ``timestamp_jump``): a packet's time stamp (µs of the hour, circular) is not
  before the last accepted packet's, nor more than ``max_jump_us`` after it. A sensor that paused longer than
  that, or restarted its clock, costs ``REANCHOR_PACKETS`` − 1 packets: that many consecutive datagrams, each
  within ``max_jump_us`` after the one before, start a new timeline at the last of them (a packet rejected for
  any other cause breaks the run). The limit: a replay of that many consecutive self-consistent packets moves
  the timeline too (its packets are still counted, and the genuine stream moves it back as quickly); and the
  first packet of a stream sets the timeline unchecked, so a stray one arriving first costs the genuine stream
  its first three packets.

The checks are a few integer operations on the 12 block positions the header's unpacking already gives (numpy
on so few values cost 5× more: 10–15 µs a packet against 2–3; bench/bench_lidar_plausibility.py); the range of each position (< 36000), the block ids and the VLPs' factory bytes (return mode and
product id) are checked before this, in ``VelodyneStreamDecoder._check``.
"""

from __future__ import annotations

import math

from vehicle.pointcloud.hdl64_packet import AZIMUTH_UNITS_PER_TURN, MICROSECONDS_PER_HOUR

REANCHOR_PACKETS = 4
DEFAULT_MAX_JUMP_US = 1_000_000  # 1 s: ten revolutions at 10 Hz; the simulator stamps a revolution's packets alike
_HALF_HOUR_US = MICROSECONDS_PER_HOUR // 2


class PlausibilityStatus:
    """Rejection reasons of this check (plain strings, as ``StreamStatus``)."""

    AZIMUTH_SEQUENCE = "azimuths do not follow the firing sequence"
    TIMESTAMP_BACK = "time stamp went back"
    TIMESTAMP_JUMP = "time stamp jumped ahead"


def max_firing_step(azimuth_steps: int) -> int:
    """The largest advance of the rotational position between two firings accepted, in 0.01° units."""
    return 2 * math.ceil(AZIMUTH_UNITS_PER_TURN / int(azimuth_steps)) + 2


class FiringSequenceCheck:
    """Whether a packet's block positions follow the firing sequence of ``model`` (see the module docstring)."""

    def __init__(self, model: str, azimuth_steps: int) -> None:
        step = max_firing_step(azimuth_steps)
        self.max_step = step
        # (blocks that must equal their partner, the blocks whose steps are checked, the bound per step)
        self._layouts = {
            False: self._layout(model, dual=False, step=step),
            True: self._layout(model, dual=True, step=step),
        }

    @staticmethod
    def _layout(model: str, dual: bool, step: int) -> tuple[bool, int]:
        """(whether blocks fire in pairs of one position, the bound of a step between firings)."""
        paired = model == "hdl64e" or dual  # upper/lower, or last/strongest
        return paired, step * (2 if model == "vlp16" else 1)

    def ok(self, azimuths: tuple[int, ...], dual: bool = False) -> bool:
        """True where the 12 block positions ``azimuths`` (as the packet's header gives them) advance as the model's
        firings do; ``dual``: a VLP's dual-return packet."""
        paired, bound = self._layouts[dual]
        if paired:
            firings = azimuths[0::2]
            if firings != azimuths[1::2]:
                return False
        else:
            firings = azimuths
        previous = firings[0]
        for a in firings[1:]:
            if (a - previous) % AZIMUTH_UNITS_PER_TURN > bound:
                return False
            previous = a
        return True


class TimestampCheck:
    """The packet time stamp's order (see the module docstring); ``check`` returns None (accepted) or why not."""

    def __init__(self, max_jump_us: int = DEFAULT_MAX_JUMP_US) -> None:
        if not 0 < int(max_jump_us) < _HALF_HOUR_US:
            raise ValueError(f"max_jump_us must be in (0, {_HALF_HOUR_US}) µs, got {max_jump_us}")
        self.max_jump_us = int(max_jump_us)
        self._last: int | None = None
        self._candidate: int | None = None  # the last time-rejected packet's stamp, in a run of ``_run``
        self._run = 0

    def check(self, timestamp_us: int) -> str | None:
        if self._last is None or self._ahead(self._last, timestamp_us):
            self._last, self._candidate, self._run = timestamp_us, None, 0
            return None
        self._run = self._run + 1 if self._candidate is not None and self._ahead(self._candidate, timestamp_us) else 1
        self._candidate = timestamp_us
        if self._run >= REANCHOR_PACKETS:  # a new timeline: the sensor paused or restarted its clock
            self._last, self._candidate, self._run = timestamp_us, None, 0
            return None
        back = _circular_us(timestamp_us - self._last) < 0
        return PlausibilityStatus.TIMESTAMP_BACK if back else PlausibilityStatus.TIMESTAMP_JUMP

    def interrupt(self) -> None:
        """A datagram rejected for another cause: it breaks a run towards a new timeline."""
        self._candidate, self._run = None, 0

    def _ahead(self, reference: int, timestamp_us: int) -> bool:
        return 0 <= _circular_us(timestamp_us - reference) <= self.max_jump_us


def _circular_us(d: int) -> int:
    return (d + _HALF_HOUR_US) % MICROSECONDS_PER_HOUR - _HALF_HOUR_US
