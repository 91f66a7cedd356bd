"""One GNSS epoch as the receiver reports it (CAN 0x230–0x232, 10 Hz)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


class FixType(IntEnum):
    """NMEA GGA fix quality. Values 3 (PPS), 6 (dead reckoning), 7 (manual) and 8 (simulation) exist in
    the standard but are never a position measurement; the estimator treats them as no fix."""

    NO_FIX = 0
    GPS = 1
    DGPS = 2
    PPS = 3
    RTK_FIXED = 4
    RTK_FLOAT = 5
    DEAD_RECKONING = 6
    MANUAL = 7
    SIMULATION = 8


@dataclass(frozen=True)
class GnssFix:
    """WGS84 position of the antenna with the receiver's own quality figures.

    ``horizontal_std_m`` is the receiver's 1σ horizontal accuracy; without a fix (``fix_type`` 0) the
    position fields may be NaN. Unchecked here; the estimator rejects and counts malformed fixes.
    """

    stamp_ns: int
    latitude_deg: float
    longitude_deg: float
    altitude_m: float
    horizontal_std_m: float
    fix_type: int
    satellites: int
    hdop: float
    velocity_east_mps: float = float("nan")  # the receiver's horizontal velocity (NaN: not reported)
    velocity_north_mps: float = float("nan")
