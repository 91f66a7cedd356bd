"""Immobilisation: the tracks drive, the vehicle does not move (beyond the paper).

A tracked vehicle that is high-centred on a crest or dug into sand keeps its tracks turning at the
commanded speed while the hull stands still: the track odometry (VEHICLE_STATUS) reads 1.5 m/s, GNSS
reads 0. No other check sees it — the plan stays fresh and the estimate healthy — so without this
monitor a wedged vehicle keeps driving its tracks, or turns on the spot with its heading fixed, for as
long as the drive lasts (docs/weights.md has such a closed-loop drive on `cross`). Spinning tracks dig a
stuck vehicle in further and heat the drive; the safe answer is to stop and tell the operator.

``ImmobilisationMonitor.step(...) -> ImmobilisationStatus`` compares, each control cycle, the motion
the measured track speeds drive with the motion the vehicle makes:

- forward: v_t = (v_l + v_r) / 2 against the GNSS ground speed |v_g| (the estimator's speed fuses the
  track odometry, so it follows the slipping tracks part of the way and reads a stuck vehicle as moving);
- turning: the track yaw rate ω_t = (v_r − v_l) / gauge against the estimator's yaw rate (gyro).

A component is *driven* when its track speed — |v_t|, or |v_r − v_l| / 2 — is at least
``min_track_speed_mps``; a driven component is *not achieved* when the vehicle's motion is at most
``max_motion_fraction`` of it (forward: also at most ``ground_speed_floor_mps``, GNSS velocity noise).
The vehicle is immobilised once some component is driven and every driven one has gone unachieved for
``after_s`` without a break. A cycle that cannot be judged — GNSS velocity stale for a forward drive, no
yaw rate for a turn — breaks the run: the monitor never stops the vehicle on what it cannot see (the
estimator's and the inputs' own checks do).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from pydantic import Field

from foundation.config import StrictModel


class ImmobilisationConfig(StrictModel):
    after_s: float = Field(
        3.0, ge=0.5, le=60.0,
        description="how long the tracks may drive without the vehicle moving before the gate stops "
                    "(a start from standstill lags the tracks by ~0.2 s; a climb that slips still moves)")
    min_track_speed_mps: float = Field(
        0.3, gt=0.0, le=5.0,
        description="a forward (mean) or turning (half difference) track speed this large is a drive")
    max_motion_fraction: float = Field(
        0.2, gt=0.0, lt=1.0,
        description="a drive is not achieved while the vehicle moves at most this fraction of it (80 % slip)")
    ground_speed_floor_mps: float = Field(
        0.1, ge=0.0, le=1.0,
        description="… or, forward, at most this ground speed: GNSS velocity noise of a vehicle standing still")


@dataclass(frozen=True)
class ImmobilisationStatus:
    immobilised: bool
    detail: str  # what the tracks and the vehicle did, once immobilised; "" otherwise


class ImmobilisationMonitor:
    """Counter ``immobilisations``: runs of ``after_s`` without motion (each counted once)."""

    def __init__(self, config: ImmobilisationConfig, track_gauge_m: float):
        if not (isinstance(track_gauge_m, (int, float)) and math.isfinite(track_gauge_m) and track_gauge_m > 0):
            raise ValueError(f"track_gauge_m must be a positive number, got {track_gauge_m!r}")
        self.config = config
        self.gauge_m = float(track_gauge_m)
        self._since_ns: int | None = None  # first cycle of the current run without motion
        self._reported = False
        self.immobilisations = 0

    def step(self, left_mps: float, right_mps: float, ground_speed_mps: float | None,
             yaw_rate_radps: float | None, now_ns: int) -> ImmobilisationStatus:
        """``left_mps`` / ``right_mps``: the measured track speeds (VEHICLE_STATUS), None when stale;
        ``ground_speed_mps``: the GNSS horizontal speed, None when stale; ``yaw_rate_radps``: the vehicle's,
        None when not known. Any of them unknown where it is needed: no judgement this cycle."""
        c = self.config
        left, right = _number(left_mps), _number(right_mps)
        if left is None or right is None:
            return self._not_immobilised()
        v_t, half_difference = 0.5 * (left + right), 0.5 * (right - left)
        ground, yaw_rate = _number(ground_speed_mps), _number(yaw_rate_radps)
        judged, unachieved = False, True
        if abs(v_t) >= c.min_track_speed_mps:
            if ground is None:
                unachieved = False  # cannot tell: no stop on it
            else:
                judged = True
                unachieved &= abs(ground) <= max(c.max_motion_fraction * abs(v_t), c.ground_speed_floor_mps)
        if abs(half_difference) >= c.min_track_speed_mps:
            omega_t = 2.0 * half_difference / self.gauge_m
            if yaw_rate is None:
                unachieved = False
            else:
                judged = True
                unachieved &= abs(yaw_rate) <= c.max_motion_fraction * abs(omega_t)
        if not (judged and unachieved):
            return self._not_immobilised()
        if self._since_ns is None:
            self._since_ns = now_ns
        held_s = (now_ns - self._since_ns) / 1e9
        if held_s < c.after_s:
            return ImmobilisationStatus(False, "")
        if not self._reported:
            self._reported = True
            self.immobilisations += 1
        moving = f"{abs(ground):.2f} m/s" if ground is not None else "unknown"
        turning = f"{abs(yaw_rate):.2f} rad/s" if yaw_rate is not None else "unknown"
        return ImmobilisationStatus(True, (
            f"tracks at {left:.2f} / {right:.2f} m/s for {held_s:.1f} s, the vehicle moving {moving} and "
            f"turning {turning}"))

    def _not_immobilised(self) -> ImmobilisationStatus:
        """A cycle with motion, or one that cannot be judged: the run without motion ends."""
        self._since_ns, self._reported = None, False
        return ImmobilisationStatus(False, "")


def _number(value) -> float | None:
    """A finite real number as a float; None for anything else (bools and strings included)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return None
    number = float(value)
    return number if math.isfinite(number) else None
