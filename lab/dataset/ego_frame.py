"""The future and the past of the ego in its own frame at a sample's time (paper §3.2: "the start point
as the origin and the heading as the axis") — from the estimator's track, interpolated."""

from __future__ import annotations

import numpy as np

MAX_TRACK_GAP_NS = 200_000_000  # a gap in the 100 Hz track longer than this: no sample across it


def track_window(stamp_ns: np.ndarray, track: np.ndarray, times_ns: np.ndarray) -> np.ndarray | None:
    """The track (x, y, yaw, speed, yaw rate) linearly interpolated at ``times_ns``, or None where a time
    lies outside the track or across a gap longer than MAX_TRACK_GAP_NS (the estimator was not healthy)."""
    if len(stamp_ns) < 2 or times_ns[0] < stamp_ns[0] or times_ns[-1] > stamp_ns[-1]:
        return None
    lo = np.searchsorted(stamp_ns, times_ns[0], side="right") - 1
    hi = np.searchsorted(stamp_ns, times_ns[-1], side="left")
    if np.any(np.diff(stamp_ns[lo:hi + 1]) > MAX_TRACK_GAP_NS):
        return None
    return np.stack([np.interp(times_ns, stamp_ns, track[:, j]) for j in range(track.shape[1])], axis=1)


def world_to_ego(xy_world: np.ndarray, pose) -> np.ndarray:
    """(k, 2) world points in the frame of ``pose`` = (x, y, yaw): origin at the ego, x along its heading."""
    x0, y0, yaw = pose
    c, s = np.cos(yaw), np.sin(yaw)
    d = np.asarray(xy_world, dtype=np.float64) - (x0, y0)
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)
