"""The point-cloud source interface: what perception reads, whatever produced the points.

A source yields one organised frame per sensor revolution. Filled by a real sensor driver
(``UdpPointCloudSource`` decoding Velodyne HDL-64E packets) or by the simulator in the same process
(``InProcessPointCloudSource``). ``poll`` never raises and never blocks: it hands over the newest
revolution that arrived since the previous poll, or None when none did (a consumer that polls
slower than the sensor spins loses the older ones, counted as superseded). Staleness is the
consumer's business: compare ``frame.stamp_ns`` with the rate table (foundation/rates.py).
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PointCloudFrame:
    """One revolution, organised beams × azimuth (row-major: index = ring · azimuth_steps + column).

    ``points_sensor``: (N, 3) float32 in the sensor frame (x forward, y left, z up), a NaN row = no
    return (or, when ``complete`` is False, a column whose packets never arrived).
    ``ring``: (N,) uint8 laser index, 0 = uppermost.
    ``intensity``: (N,) uint8 as the sensor reported it, 0 where no return; None when the source has
    no intensity (the simulator's in-process path).
    ``complete``: False when some azimuth columns of the revolution are missing (lost packets)."""

    stamp_ns: int
    points_sensor: np.ndarray
    ring: np.ndarray
    intensity: np.ndarray | None = None
    complete: bool = True

    def __post_init__(self) -> None:
        p, r = self.points_sensor, self.ring
        if not isinstance(p, np.ndarray) or p.ndim != 2 or p.shape[1] != 3 or p.dtype != np.float32:
            raise ValueError(f"points_sensor must be an N × 3 float32 array, got "
                             f"{getattr(p, 'shape', type(p).__name__)} {getattr(p, 'dtype', '')}")
        if not isinstance(r, np.ndarray) or r.shape != (len(p),) or r.dtype != np.uint8:
            raise ValueError(f"ring must be a ({len(p)},) uint8 array, got "
                             f"{getattr(r, 'shape', type(r).__name__)} {getattr(r, 'dtype', '')}")
        i = self.intensity
        if i is not None and (not isinstance(i, np.ndarray) or i.shape != (len(p),) or i.dtype != np.uint8):
            raise ValueError(f"intensity must be None or a ({len(p)},) uint8 array, got "
                             f"{getattr(i, 'shape', type(i).__name__)} {getattr(i, 'dtype', '')}")
        if not isinstance(self.stamp_ns, int) or self.stamp_ns < 0:
            raise ValueError(f"stamp_ns must be a non-negative integer (ns), got {self.stamp_ns!r}")

    @property
    def valid(self) -> np.ndarray:
        """(N,) bool: rows holding a return."""
        return np.isfinite(self.points_sensor[:, 0])


@dataclass(frozen=True)
class PointCloudStats:
    """Counters since the source was made (a snapshot; the source keeps counting).

    packets: datagrams received (0 for an in-process source), malformed ones included.
    malformed_packets: datagrams rejected whole (wrong size, bad block id, azimuth or time stamp; on the
        velodyne-decoder path also factory bytes and implausible content: packet_plausibility).
    frames: revolutions handed to the queue (complete or not).
    incomplete_frames: of ``frames``, those with missing columns (``complete`` False).
    dropped_frames: revolutions too fragmentary to deliver (fewer columns than the source's minimum:
        typically the partial revolution at start-up, or one cut short by a burst of lost packets).
    superseded_frames: frames replaced by a newer one before a poll took them.
    receive_errors: socket errors in the receive thread (the thread keeps going)."""

    packets: int = 0
    malformed_packets: int = 0
    frames: int = 0
    incomplete_frames: int = 0
    dropped_frames: int = 0
    superseded_frames: int = 0
    receive_errors: int = 0


class PointCloudSource(abc.ABC):
    """Produces ``PointCloudFrame``s; see the module docstring for the contract."""

    @abc.abstractmethod
    def poll(self, now_ns: int) -> PointCloudFrame | None:
        """The newest revolution completed since the last poll, or None if none was.

        ``now_ns`` is the caller's clock, in the sensor's time base: sources whose packets carry a
        truncated time (the HDL-64E's µs since the top of the hour) recover the full stamp from it.
        Never raises, never blocks."""

    @property
    @abc.abstractmethod
    def stats(self) -> PointCloudStats:
        """Counters so far (a consistent snapshot)."""

    @abc.abstractmethod
    def close(self) -> None:
        """Release the sensor (socket, thread). Idempotent; ``poll`` returns None afterwards."""

    def __enter__(self) -> "PointCloudSource":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
