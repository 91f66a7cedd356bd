"""Jerk-limited retiming of track-speed targets with ruckig's velocity interface (docs/design.md §3).

Two degrees of freedom (left, right track), ``ControlInterface.Velocity``: ruckig plans, from the
current (velocity, acceleration) of each track, the time-optimal jerk-limited profile to the target
velocity at zero acceleration, and ``Ruckig.update`` is called exactly once per control cycle; the
new state is passed back as the next input (ruckig's online style). No intermediate waypoints.

Synchronisation is ``Phase``: both tracks follow scaled copies of one profile, so the (v_l, v_r)
setpoint moves on the straight line from the current to the target pair — the ratio of the tracks
(the curvature) changes monotonically instead of swinging, and a bound such as |v_r − v_l| ≤ cap
that holds at both ends holds all the way. Where ruckig cannot phase-synchronise it falls back to
time synchronisation on its own.

Hot loop: no exceptions escape ``step``. A non-finite target is a counted rejection (target 0:
decelerate). A ruckig error (``Result.Error*`` or a ``RuckigError`` raised by the bindings) is
counted and answered by *hold-and-decelerate*: each track's speed moves toward zero by at most
``max_accel · cycle`` per cycle and its acceleration is reported as that step — the safe reaction
when no valid profile exists; the next cycle tries ruckig again from that state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ruckig import ControlInterface, InputParameter, OutputParameter, Result, Ruckig, RuckigError, Synchronization

from foundation.vehicle_config import VehicleLimits

DOFS = 2  # left, right


@dataclass(frozen=True)
class RetimerOutput:
    """One cycle's setpoint. ``result`` is ruckig's: ``Working`` (on the way), ``Finished`` (at the
    target), or an ``Error*`` member when this cycle's setpoint came from hold-and-decelerate."""

    left_mps: float
    right_mps: float
    left_accel_mps2: float
    right_accel_mps2: float
    result: Result


class TrackSpeedRetimer:
    """``step(target_left_mps, target_right_mps) -> RetimerOutput``, one call per ``cycle_s``.

    Counters: ``rejected_targets`` (non-finite targets, replaced by 0), ``clamped_targets`` (targets
    beyond ±max_track_speed, clamped), ``errors`` (ruckig failures answered by hold-and-decelerate).
    """

    def __init__(self, limits: VehicleLimits, cycle_s: float = 0.01):
        if not (math.isfinite(cycle_s) and 0.0 < cycle_s <= 0.1):
            raise ValueError(f"cycle_s must be in (0, 0.1] s, got {cycle_s}")
        self.limits = limits
        self.cycle_s = cycle_s
        self._ruckig = Ruckig(DOFS, cycle_s)
        self._input = InputParameter(DOFS)
        self._output = OutputParameter(DOFS)
        inp = self._input
        inp.control_interface = ControlInterface.Velocity
        inp.synchronization = Synchronization.Phase
        inp.max_velocity = [limits.max_track_speed_mps] * DOFS  # unused by the velocity interface
        inp.max_acceleration = [limits.max_accel_mps2] * DOFS
        inp.max_jerk = [limits.max_jerk_mps3] * DOFS
        inp.target_acceleration = [0.0] * DOFS
        self.rejected_targets = 0
        self.clamped_targets = 0
        self.errors = 0
        self.reset(0.0, 0.0)

    @property
    def velocity_mps(self) -> tuple[float, float]:
        """The current (left, right) setpoint."""
        v = self._input.current_velocity
        return float(v[0]), float(v[1])

    @property
    def acceleration_mps2(self) -> tuple[float, float]:
        a = self._input.current_acceleration
        return float(a[0]), float(a[1])

    def reset(self, left_mps: float, right_mps: float) -> None:
        """Restart from (left, right) at zero acceleration, e.g. from the command actually sent while the
        safety gate was not ENGAGED. Non-finite values raise ValueError (this is not the hot loop)."""
        if not (math.isfinite(left_mps) and math.isfinite(right_mps)):
            raise ValueError(f"reset speeds must be finite, got ({left_mps}, {right_mps})")
        cap = self.limits.max_track_speed_mps
        self._input.current_velocity = [_clamp(left_mps, cap), _clamp(right_mps, cap)]
        self._input.current_acceleration = [0.0] * DOFS
        self._input.target_velocity = list(self._input.current_velocity)
        self._ruckig.reset()

    def step(self, target_left_mps: float, target_right_mps: float) -> RetimerOutput:
        """Advance one cycle toward the targets. Never raises."""
        targets = [self._sanitise(target_left_mps), self._sanitise(target_right_mps)]
        self._input.target_velocity = targets
        try:
            result = self._ruckig.update(self._input, self._output)
        except RuckigError:
            result = Result.Error
        if result in (Result.Working, Result.Finished):
            self._output.pass_to_input(self._input)
        else:
            self.errors += 1
            self._hold_and_decelerate()
        v, a = self._input.current_velocity, self._input.current_acceleration
        return RetimerOutput(float(v[0]), float(v[1]), float(a[0]), float(a[1]), result)

    def _sanitise(self, target: float) -> float:
        if not math.isfinite(target):
            self.rejected_targets += 1
            return 0.0
        cap = self.limits.max_track_speed_mps
        if abs(target) > cap:
            self.clamped_targets += 1
            return _clamp(target, cap)
        return float(target)

    def _hold_and_decelerate(self) -> None:
        step = self.limits.max_accel_mps2 * self.cycle_s
        v = list(self._input.current_velocity)
        new_v = [math.copysign(max(abs(x) - step, 0.0), x) for x in v]
        self._input.current_acceleration = [(n - o) / self.cycle_s for n, o in zip(new_v, v)]
        self._input.current_velocity = new_v
        self._ruckig.reset()


def _clamp(value: float, cap: float) -> float:
    return max(-cap, min(cap, float(value)))
