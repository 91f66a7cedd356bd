"""A timed trajectory: the planner's output (docs/design.md §3), the tracker's input.

Points in the world frame (local UTM, ENU: x east, y north; yaw from east, counter-clockwise), at
times ``t_s`` relative to ``stamp_ns`` (``time.monotonic_ns()`` of the plan). The constructor checks
only the structure (types, shapes, lengths), so that a malformed plan can still travel to the
tracker and the safety gate and be *refused there*, counted, instead of crashing the planner thread;
``problem(limits)`` names the first thing wrong with the contents and is what the real-time path
calls before using a plan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from foundation.vehicle_config import VehicleLimits

NS_PER_S = 1_000_000_000

# A plan spans seconds; a time beyond a day is a unit bug (and keeps stamp + t in int64 ns).
MAX_T_S = 86_400.0
# Coordinates are in a *local* UTM frame (origin near the vehicle, foundation/geo/local_utm.py): a point
# 100 km from the origin is not a plan for a 6 s horizon but a frame or unit bug.
MAX_ABS_COORDINATE_M = 100_000.0
# Yaw may be unwrapped by the planner; a 6 s plan never turns more than a few turns.
MAX_ABS_YAW_RAD = 1_000.0
# The straight-line speed between consecutive points is a lower bound of the speed the plan demands;
# beyond the speed cap by more than this margin the points are inconsistent with the plan's timing.
IMPLIED_SPEED_MARGIN = 1.2
IMPLIED_SPEED_SLACK_MPS = 0.5


class TrajectoryShapeError(ValueError):
    """The arrays of a ``TimedTrajectory`` are not 1-D arrays of one common length, or the stamp is no int."""


@dataclass(frozen=True)
class TimedTrajectory:
    """N timed points. Arrays are stored as read-only float64 copies.

    ``speed_mps`` is signed along the heading (negative: reversing).
    """

    stamp_ns: int
    t_s: np.ndarray  # (N,) seconds after stamp_ns
    x_m: np.ndarray  # (N,) east
    y_m: np.ndarray  # (N,) north
    yaw_rad: np.ndarray  # (N,) heading, from east, counter-clockwise
    speed_mps: np.ndarray  # (N,) signed speed along the heading

    def __post_init__(self) -> None:
        if isinstance(self.stamp_ns, bool) or not isinstance(self.stamp_ns, (int, np.integer)):
            raise TrajectoryShapeError(f"stamp_ns must be an integer nanosecond time, got {self.stamp_ns!r}")
        object.__setattr__(self, "stamp_ns", int(self.stamp_ns))
        lengths = {}
        for name in ("t_s", "x_m", "y_m", "yaw_rad", "speed_mps"):
            try:
                array = np.array(getattr(self, name), dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise TrajectoryShapeError(f"trajectory {name} is not numeric: {exc}") from None
            if array.ndim != 1:
                raise TrajectoryShapeError(f"trajectory {name} must be 1-D, got shape {array.shape}")
            array.setflags(write=False)
            object.__setattr__(self, name, array)
            lengths[name] = len(array)
        if len(set(lengths.values())) != 1:
            raise TrajectoryShapeError(f"trajectory arrays differ in length: {lengths}")

    def __len__(self) -> int:
        return len(self.t_s)

    @property
    def end_ns(self) -> int:
        """Absolute time of the last point (meaningful only for a trajectory without ``problem``)."""
        return self.stamp_ns + int(round(float(self.t_s[-1]) * NS_PER_S))

    def problem(self, limits: VehicleLimits) -> str | None:
        """What is wrong with the contents, or None for a usable plan. Never raises.

        Checked: at least 2 points; every value finite; ``t_s`` strictly increasing and ``t_s[0] >= 0``;
        ``t_s`` within ``MAX_T_S``; |speed| within ``limits.max_speed_mps``; coordinates within ``MAX_ABS_COORDINATE_M`` of the
        local origin; |yaw| within ``MAX_ABS_YAW_RAD``; no jump between consecutive points faster than
        ``IMPLIED_SPEED_MARGIN`` × the speed cap + ``IMPLIED_SPEED_SLACK_MPS``.
        """
        if len(self) < 2:
            return f"trajectory has {len(self)} point(s), at least 2 are needed"
        for name in ("t_s", "x_m", "y_m", "yaw_rad", "speed_mps"):
            bad = ~np.isfinite(getattr(self, name))
            if bad.any():
                return f"trajectory {name} is not finite at index {int(np.argmax(bad))}"
        if self.t_s[0] < 0.0:
            return f"trajectory t_s starts before its stamp (t_s[0] = {self.t_s[0]} s)"
        if np.any(np.abs(self.t_s) > MAX_T_S):
            return f"trajectory t_s beyond {MAX_T_S:g} s"
        dt = np.diff(self.t_s)
        if np.any(dt <= 0.0):
            k = int(np.argmax(dt <= 0.0))
            return f"trajectory t_s not strictly increasing at index {k + 1} ({self.t_s[k]} -> {self.t_s[k + 1]} s)"
        over = np.abs(self.speed_mps) > limits.max_speed_mps
        if over.any():
            k = int(np.argmax(over))
            return f"trajectory speed {self.speed_mps[k]} m/s at index {k} exceeds max_speed_mps {limits.max_speed_mps}"
        for name in ("x_m", "y_m"):
            far = np.abs(getattr(self, name)) > MAX_ABS_COORDINATE_M
            if far.any():
                k = int(np.argmax(far))
                return (f"trajectory {name}[{k}] = {getattr(self, name)[k]} m is more than "
                        f"{MAX_ABS_COORDINATE_M:g} m from the local origin")
        if np.any(np.abs(self.yaw_rad) > MAX_ABS_YAW_RAD):
            return f"trajectory yaw_rad beyond ±{MAX_ABS_YAW_RAD:g} rad"
        implied = np.hypot(np.diff(self.x_m), np.diff(self.y_m)) / dt
        cap = IMPLIED_SPEED_MARGIN * limits.max_speed_mps + IMPLIED_SPEED_SLACK_MPS
        if np.any(implied > cap):
            k = int(np.argmax(implied > cap))
            return (f"trajectory jumps between points {k} and {k + 1}: {implied[k]:.3g} m/s implied, "
                    f"more than {cap:.3g} m/s")
        return None
