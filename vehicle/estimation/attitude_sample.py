"""The INS attitude (CAN 0x220, 50 Hz)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class AttitudeSample:
    """Body roll, pitch, yaw (ZYX: R_world_body = Rz(yaw) Ry(pitch) Rx(roll)), radians.

    Yaw is counter-clockwise from east (REP-103); positive pitch is nose down (rotation about body +y).
    Unchecked here; the estimator rejects and counts non-finite or out-of-range values.
    """

    stamp_ns: int
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
