"""Measured track (belt) speeds from the drive sprockets (CAN vehicle status, 50 Hz)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class TrackSpeeds:
    """Left and right track speeds, m/s, positive forward. These are belt speeds: on slip they differ
    from the ground speed, which is why the estimator weights them less in turns."""

    stamp_ns: int
    left_mps: float
    right_mps: float
