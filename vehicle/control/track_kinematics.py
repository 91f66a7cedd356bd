"""Skid-steer kinematics of a tracked vehicle and a curvature-keeping saturation.

Body twist (v forward, ω counter-clockwise) and track speeds for a track gauge B (centre-to-centre):
``v_l = v − ω B / 2``, ``v_r = v + ω B / 2``; inversely ``v = (v_l + v_r) / 2``, ``ω = (v_r − v_l) / B``.
Slip is not modelled here: the ECU closes the track-speed loops, the tracker's feedback absorbs slip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class TrackSpeeds:
    """Left and right track speeds; ``scale`` is the factor the saturation applied (1.0: untouched)."""

    left_mps: float
    right_mps: float
    scale: float = 1.0


def tracks_from_twist(v_mps: float, omega_radps: float, track_gauge_m: float) -> tuple[float, float]:
    """(v, ω) -> (v_left, v_right)."""
    half = 0.5 * omega_radps * track_gauge_m
    return v_mps - half, v_mps + half


def twist_from_tracks(left_mps: float, right_mps: float, track_gauge_m: float) -> tuple[float, float]:
    """(v_left, v_right) -> (v, ω)."""
    return 0.5 * (left_mps + right_mps), (right_mps - left_mps) / track_gauge_m


def saturate_tracks(left_mps: float, right_mps: float, max_track_speed_mps: float,
                    max_difference_mps: float) -> TrackSpeeds:
    """Scale both tracks by one factor k ∈ [0, 1] so that |v_l|, |v_r| ≤ ``max_track_speed_mps`` and
    |v_r − v_l| ≤ ``max_difference_mps``.

    One common factor keeps the ratio v_r : v_l and with it the curvature κ = ω / v =
    2 (v_r − v_l) / (B (v_r + v_l)): the vehicle slows down on the same path instead of leaving it
    (clipping one track alone would straighten a turn). A turn on the spot (v_l = −v_r) stays one.
    Non-finite input is the caller's to reject; here it gives (0, 0) with scale 0 rather than NaN.
    """
    if not (math.isfinite(left_mps) and math.isfinite(right_mps)):
        return TrackSpeeds(0.0, 0.0, 0.0)
    k = 1.0
    peak = max(abs(left_mps), abs(right_mps))
    if peak > max_track_speed_mps:
        k = max_track_speed_mps / peak
    difference = abs(right_mps - left_mps)
    if difference * k > max_difference_mps:
        k = max_difference_mps / difference
    if k >= 1.0:
        return TrackSpeeds(left_mps, right_mps, 1.0)
    return TrackSpeeds(left_mps * k, right_mps * k, k)
