"""The safety gate: the last stage before the track-speed command (docs/design.md §3), a small explicit state
machine.

``SafetyGate(limits, cycle_s).step(GateInputs, now_ns) -> GateOutput``, once per control cycle.

States (``GATE_STATE`` of the heartbeat) and what each sends:

- DISENGAGED: the inactive command (enable False, 0, 0). Start state.
- ENGAGED: the requested setpoint through the hard caps (vehicle/safety/setpoint_limiter.py), enable True.
- SOFT_STOP: the gate's own ruckig ramp to zero (vehicle/safety/stop_ramp.py) from its last setpoint
  and acceleration, through the same caps, enable True; DISENGAGED in the cycle both tracks reach 0.
- ESTOP: zero at once, enable False (the ECU brakes on its own).

Transitions, evaluated in this order each cycle:

1. any state -> ESTOP on ``estop_active`` (or ``estop_silence``: the e-stop unit silent where its silence
   counts as a press), ``DriveMode.ESTOP`` (or a drive mode outside the DBC
   table), ``bus_alive`` not True, or a vehicle fault (``vehicle_faults`` ∩ STOPPING_VEHICLE_FAULTS: a
   drive, its temperature, the ECU's command timeout — the vehicle already brakes on its own, so the gate
   zeroes rather than ramping down from a setpoint the vehicle no longer follows), or a CAN integrity
   fault (``bus_integrity``: a second sender on a stream's id, or a stream kept rejected — CAN has no
   authentication, so what the bus says can no longer be trusted).
2. ESTOP -> DISENGAGED once none of 1. holds (the only way out of ESTOP) — for an ESTOP entered while
   the vehicle was driving (ENGAGED or SOFT_STOP), only on an operator's ``estop_reset_request`` as well:
   a stop at speed is looked at by a person before anything moves again. One entered while DISENGAGED
   (the bus not up yet at start, an e-stop pressed while parked) clears with its cause; nothing moves
   then without a new engage request anyway. A reset while a cause holds is refused, naming it.
3. DISENGAGED -> ENGAGED on a *rising edge* of ``engage_request`` if the mode is UNMANNED, all inputs
   are valid, the estimator healthy and not degraded, the plan fresh and the request finite; otherwise
   the edge is refused with an ``engage_refused`` event naming every reason. The edge memory starts
   as "pressed", so a request already held at start-up is no edge.
4. ENGAGED -> SOFT_STOP on a stale plan, invalid inputs, an unhealthy or degraded estimator, leaving
   UNMANNED, a non-finite request, the INS roll / pitch beyond ``max_roll_deg`` / ``max_pitch_deg``
   (or not known) — a tip-over guard on what the vehicle measures, behind the planner's roll limit on
   what the map shows (the map can understate a slope, so the map-based limit alone does not bound the
   roll the vehicle reaches) — or
   ``immobilised``: the tracks drive and the vehicle has not moved for seconds (high-centred, dug in).
5. ENGAGED -> SOFT_STOP on an operator's ``disengage_request``.
6. SOFT_STOP -> DISENGAGED when both tracks are at zero. A soft stop is never cancelled: after any stop
   only a new rising edge in DISENGAGED engages again (no automatic re-engage).

A request the state cannot act on (a disengage while not engaged, a reset outside ESTOP) is an
``operator_request_ignored`` event saying why; nothing else changes.

A NaN / inf / non-number request: the request is replaced by zero, a ``request_non_finite`` event and
the REQUEST_NON_FINITE fault are raised, and an ENGAGED gate goes to SOFT_STOP. SOFT_STOP rather than
ESTOP because the gate's own setpoint state is intact: a jerk-limited stop on the path is the safer
reaction for a 3 t vehicle than an abrupt zero command, and it does not use the bad value.

Guarantees (tests/safety): the output is always finite, |v_l|, |v_r| ≤ max_track_speed, |v_r − v_l| ≤
max_track_speed_difference, |v_l + v_r| / 2 ≤ max_speed; in ENGAGED and SOFT_STOP each track changes by
at most max_accel · cycle_s per cycle. ``step`` never raises. ``now_ns`` is not used by the rules
(freshness arrives as flags); it is taken for the stage shape and for replay.
"""

from __future__ import annotations

import math

import numpy as np

from foundation.vehicle_config import VehicleLimits
from vehicle.safety.gate_types import (
    STOPPING_VEHICLE_FAULTS,
    DriveMode,
    GateFault,
    GateInputs,
    GateOutput,
    GateState,
    VehicleFault,
)
from vehicle.safety.limits_check import check_limits
from vehicle.safety.setpoint_limiter import SetpointLimiter
from vehicle.safety.stop_ramp import StopRamp


def _is_true(flag: object) -> bool:
    return flag is True or (isinstance(flag, np.bool_) and bool(flag))


def _is_false(flag: object) -> bool:
    return flag is False or (isinstance(flag, np.bool_) and not bool(flag))


def _finite(value: object) -> float | None:
    """The value as a float, or None when it is not a finite number."""
    if isinstance(value, bool):
        return None
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        return None
    return number if math.isfinite(number) else None


def _degrees(angle_rad: float | None) -> str:
    return "unknown" if angle_rad is None else f"{math.degrees(angle_rad):.1f}°"


_DEFINED_VEHICLE_FAULTS = sum(int(f) for f in VehicleFault)


def _stopping_vehicle_faults(bits: object) -> str:
    """The names of the stopping bits set in VEHICLE_FAULTS ("" for none); not an int in 0…255: "unknown"."""
    if isinstance(bits, bool) or not isinstance(bits, (int, np.integer)) or not 0 <= int(bits) <= 0xFF:
        return f"unknown ({bits!r})"
    set_bits = int(bits) & STOPPING_VEHICLE_FAULTS
    if not set_bits:  # every healthy cycle (100 Hz): no names to build
        return ""
    names = [f.name for f in VehicleFault if set_bits & f]
    other = set_bits & ~_DEFINED_VEHICLE_FAULTS
    return ", ".join(names + ([f"undefined bits 0x{other:02x}"] if other else []))


def _with_detail(reason: str, detail: object) -> str:
    """``reason (detail)`` where the caller said more; a detail that is not a non-empty string is left out."""
    return f"{reason} ({detail})" if isinstance(detail, str) and detail else reason


class SafetyGate:
    """Counters: ``non_finite_requests``, ``limited_requests``, ``refused_engages`` and the limiter's
    ``jerk_yields`` / the ramp's ``errors`` (via ``stop_ramp_errors``)."""

    def __init__(self, limits: VehicleLimits, cycle_s: float = 0.01):
        check_limits(limits)
        if isinstance(cycle_s, bool) or not isinstance(cycle_s, (int, float)) or not (
                math.isfinite(cycle_s) and 0.0 < cycle_s <= 0.1):
            raise ValueError(f"cycle_s must be a number in (0, 0.1] s, got {cycle_s!r}")
        self.limits = limits
        self.cycle_s = float(cycle_s)
        self._max_roll_rad = math.radians(limits.max_roll_deg)
        self._max_pitch_rad = math.radians(limits.max_pitch_deg)
        self.state = GateState.DISENGAGED
        self._limiter = SetpointLimiter(limits, self.cycle_s)
        self._ramp = StopRamp(limits, self.cycle_s)
        self._engage_was_pressed = True
        self._estop_latched = False  # entered while driving: leaves only on an operator's reset
        self._waiting_for_reset = False  # the latched ESTOP's causes have cleared (said once)
        self.non_finite_requests = 0
        self.limited_requests = 0
        self.refused_engages = 0

    @property
    def stop_ramp_errors(self) -> int:
        return self._ramp.errors

    @property
    def jerk_yields(self) -> int:
        return self._limiter.jerk_yields

    def step(self, inputs: GateInputs, now_ns: int) -> GateOutput:
        events: list[tuple[str, str]] = []
        faults = GateFault(0)
        try:
            mode: DriveMode | None = DriveMode(inputs.drive_mode)
        except (ValueError, TypeError):
            mode = None

        estop_reasons = []
        if not _is_false(inputs.estop_active):
            faults |= GateFault.ESTOP_ACTIVE
            estop_reasons.append("e-stop active")
        elif inputs.estop_silence:  # where the e-stop radio is the safety function, its silence is a press
            faults |= GateFault.ESTOP_ACTIVE
            estop_reasons.append(inputs.estop_silence)
        if mode is None:
            faults |= GateFault.DRIVE_MODE_INVALID
            estop_reasons.append(f"invalid drive mode {inputs.drive_mode!r}")
        elif mode == DriveMode.ESTOP:
            faults |= GateFault.DRIVE_MODE_ESTOP
            estop_reasons.append("drive mode ESTOP")
        if not _is_true(inputs.bus_alive):
            faults |= GateFault.BUS_LOST
            estop_reasons.append("CAN bus lost")
        vehicle_faults = _stopping_vehicle_faults(inputs.vehicle_faults)
        if vehicle_faults:
            faults |= GateFault.VEHICLE_FAULT
            estop_reasons.append(_with_detail(f"vehicle fault {vehicle_faults}", inputs.vehicle_fault_detail))
        if inputs.bus_integrity:  # CAN has no authentication: a forged stream is an e-stop, reset by an operator
            faults |= GateFault.BUS_INTEGRITY
            estop_reasons.append(f"CAN integrity: {inputs.bus_integrity}")

        stop_reasons = []
        if not _is_true(inputs.inputs_valid):
            faults |= GateFault.INPUTS_INVALID
            stop_reasons.append(_with_detail("inputs stale or invalid", inputs.inputs_detail))
        if not _is_true(inputs.estimator_healthy):
            faults |= GateFault.ESTIMATOR_UNHEALTHY
            stop_reasons.append(_with_detail("estimator unhealthy", inputs.estimator_detail))
        if not _is_false(inputs.estimator_degraded):
            faults |= GateFault.ESTIMATOR_DEGRADED
            stop_reasons.append("estimator degraded")
        if not _is_true(inputs.plan_fresh):
            faults |= GateFault.PLAN_STALE
            stop_reasons.append(_with_detail("plan stale", inputs.plan_detail))
        if mode is not None and mode != DriveMode.UNMANNED:
            stop_reasons.append(f"drive mode {mode.name}")
        roll, pitch = _finite(inputs.roll_rad), _finite(inputs.pitch_rad)
        if roll is None or pitch is None or abs(roll) > self._max_roll_rad or abs(pitch) > self._max_pitch_rad:
            faults |= GateFault.ATTITUDE_LIMIT
            stop_reasons.append(f"attitude roll {_degrees(roll)}, pitch {_degrees(pitch)} beyond the limits "
                                f"({self.limits.max_roll_deg:g}°, {self.limits.max_pitch_deg:g}°)")
        if not _is_false(inputs.immobilised):
            faults |= GateFault.IMMOBILISED
            stop_reasons.append(_with_detail("immobilised", inputs.immobilised_detail))

        left, right = _finite(inputs.requested_left_mps), _finite(inputs.requested_right_mps)
        if left is None or right is None:
            self.non_finite_requests += 1
            faults |= GateFault.REQUEST_NON_FINITE
            detail = f"left={inputs.requested_left_mps!r} right={inputs.requested_right_mps!r}"
            events.append(("request_non_finite", detail))
            stop_reasons.append(f"non-finite request ({detail})")
            left = right = 0.0

        pressed = _is_true(inputs.engage_request)
        rising_edge = pressed and not self._engage_was_pressed
        self._engage_was_pressed = pressed

        reset = _is_true(inputs.estop_reset_request)
        disengage = _is_true(inputs.disengage_request)
        reset_handled = disengage_handled = False
        if estop_reasons:
            if self.state != GateState.ESTOP:
                self._estop_latched = self.state in (GateState.ENGAGED, GateState.SOFT_STOP)
                self._waiting_for_reset = False
                self._go(GateState.ESTOP, "; ".join(estop_reasons), events)
            elif reset:
                reset_handled = True
                events.append(("estop_reset_refused", "; ".join(estop_reasons)))
        elif self.state == GateState.ESTOP:
            if not self._estop_latched:
                self._go(GateState.DISENGAGED, "e-stop cleared", events)
            elif reset:
                reset_handled, self._estop_latched = True, False
                self._go(GateState.DISENGAGED, "e-stop cleared and reset by the operator", events)
            elif not self._waiting_for_reset:
                self._waiting_for_reset = True
                events.append(("estop_reset_needed", "the e-stop's cause has cleared; an operator reset leaves ESTOP"))
        elif self.state == GateState.ENGAGED and disengage:
            disengage_handled = True
            self._ramp.start(self._limiter.setpoint, self._limiter.acceleration_mps2)
            self._go(GateState.SOFT_STOP, "operator disengage", events)
        elif self.state == GateState.DISENGAGED and rising_edge:
            if stop_reasons:
                self.refused_engages += 1
                events.append(("engage_refused", "; ".join(stop_reasons)))
            else:
                self._limiter.reset()
                self._go(GateState.ENGAGED, "engage request", events)
        elif self.state == GateState.ENGAGED and stop_reasons:
            self._ramp.start(self._limiter.setpoint, self._limiter.acceleration_mps2)
            self._go(GateState.SOFT_STOP, "; ".join(stop_reasons), events)
        elif self.state == GateState.SOFT_STOP and rising_edge:
            self.refused_engages += 1
            events.append(("engage_refused", "soft stop in progress"))

        if reset and not reset_handled:
            events.append(("operator_request_ignored", f"e-stop reset: the gate is {self.state.name}, not a "
                                                       f"latched ESTOP"))
        if disengage and not disengage_handled:
            events.append(("operator_request_ignored", f"disengage: the gate is {self.state.name}, not ENGAGED"))

        if self.state == GateState.ENGAGED:
            return self._drive(left, right, events, faults)
        if self.state == GateState.SOFT_STOP:
            ramp_left, ramp_right, ok = self._ramp.step()
            if not ok:
                faults |= GateFault.STOP_RAMP_ERROR
                events.append(("stop_ramp_error", "ruckig failed; linear ramp"))
            out = self._limiter.limit(ramp_left, ramp_right)
            if out.left_mps == 0.0 and out.right_mps == 0.0:
                self._go(GateState.DISENGAGED, "stopped", events)
                self._limiter.reset()
                return GateOutput(self.state, 0.0, 0.0, False, events, int(faults))
            return GateOutput(self.state, out.left_mps, out.right_mps, True, events, int(faults))
        self._limiter.reset()
        return GateOutput(self.state, 0.0, 0.0, False, events, int(faults))

    def _drive(self, left: float, right: float, events: list, faults: GateFault) -> GateOutput:
        out = self._limiter.limit(left, right)
        if out.limited:
            self.limited_requests += 1
            faults |= GateFault.REQUEST_LIMITED
        return GateOutput(self.state, out.left_mps, out.right_mps, True, events, int(faults))

    def _go(self, state: GateState, why: str, events: list) -> None:
        events.append(("transition", f"{self.state.name} -> {state.name}: {why}"))
        self.state = state
