"""The soft-stop ramp: both tracks to zero within the accel and jerk limits, with the gate's own ruckig.

Its own instance (not the controller's retimer) so the stop does not depend on the state of the code
it is stopping. ruckig velocity interface, 2 DoF, target (0, 0) at zero acceleration, started from the
gate's last setpoint and acceleration; ``Phase`` synchronisation scales both tracks by one profile, so
the ratio of the tracks — the curvature — is held while braking (the vehicle stops on its path) and
both reach zero together. From (v, 0) the stop takes v / a + a / j (ruckig's time-optimal profile).

A ruckig failure (an error result or a ``RuckigError``) is counted and answered with a linear
ramp, each track toward zero by a·dt per cycle — no jerk bound, but the accel bound and a stop within
v / a hold; ruckig is tried again from there next cycle.
"""

from __future__ import annotations

import math

from ruckig import ControlInterface, InputParameter, OutputParameter, Result, Ruckig, RuckigError, Synchronization

from foundation.vehicle_config import VehicleLimits


class StopRamp:
    def __init__(self, limits: VehicleLimits, cycle_s: float):
        self.cycle_s = cycle_s
        self.step_cap = limits.max_accel_mps2 * cycle_s
        self.accel_cap = limits.max_accel_mps2
        self._ruckig = Ruckig(2, cycle_s)
        self._input = InputParameter(2)
        self._output = OutputParameter(2)
        inp = self._input
        inp.control_interface = ControlInterface.Velocity
        inp.synchronization = Synchronization.Phase
        inp.max_velocity = [limits.max_track_speed_mps] * 2
        inp.max_acceleration = [limits.max_accel_mps2] * 2
        inp.max_jerk = [limits.max_jerk_mps3] * 2
        inp.target_velocity = [0.0, 0.0]
        inp.target_acceleration = [0.0, 0.0]
        self.errors = 0

    def start(self, velocity_mps: tuple[float, float], acceleration_mps2: tuple[float, float]) -> None:
        """Begin from the given (finite) setpoint state; acceleration is clipped to ±max_accel."""
        self._input.current_velocity = [float(v) for v in velocity_mps]
        self._input.current_acceleration = [max(-self.accel_cap, min(self.accel_cap, float(a)))
                                            for a in acceleration_mps2]
        self._ruckig.reset()

    def step(self) -> tuple[float, float, bool]:
        """Next (left, right) setpoint and whether ruckig produced it (False: linear fallback). Exact
        zeros once the ramp has finished. Never raises."""
        try:
            result = self._ruckig.update(self._input, self._output)
        except RuckigError:
            result = Result.Error
        if result == Result.Finished:
            self._input.current_velocity = [0.0, 0.0]
            self._input.current_acceleration = [0.0, 0.0]
            return 0.0, 0.0, True
        if result == Result.Working:
            self._output.pass_to_input(self._input)
            v = self._input.current_velocity
            return float(v[0]), float(v[1]), True
        self.errors += 1
        old = list(self._input.current_velocity)
        new = [math.copysign(max(abs(v) - self.step_cap, 0.0), v) for v in old]
        self._input.current_velocity = new
        self._input.current_acceleration = [(n - o) / self.cycle_s for n, o in zip(new, old)]
        self._ruckig.reset()
        return new[0], new[1], False
