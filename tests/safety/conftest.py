"""Gate inputs with every condition for driving met, overridden per test."""

from foundation.vehicle_config import VehicleLimits
from vehicle.safety.gate import SafetyGate
from vehicle.safety.gate_types import DriveMode, GateInputs, GateState

LIMITS = VehicleLimits()  # T = S = 8.333 m/s, a = 1.5 m/s², j = 5 m/s³, D = 4 m/s
DT = 0.01
A_DT = 1.5 * DT  # 0.015 m/s: the most a track may change per cycle


def inputs(**override) -> GateInputs:
    fields = dict(drive_mode=DriveMode.UNMANNED, inputs_valid=True, estimator_healthy=True,
                  estimator_degraded=False, plan_fresh=True, estop_active=False, bus_alive=True,
                  engage_request=False, requested_left_mps=0.0, requested_right_mps=0.0, roll_rad=0.0, pitch_rad=0.0,
                  immobilised=False, vehicle_faults=0)
    fields.update(override)
    return GateInputs(**fields)


def engaged_gate(limits=LIMITS) -> SafetyGate:
    """A gate just engaged (button released, then pressed), at standstill."""
    gate = SafetyGate(limits, DT)
    gate.step(inputs(), 0)
    out = gate.step(inputs(engage_request=True), 10_000_000)
    assert out.state == GateState.ENGAGED, out.events
    return gate


def drive_to(gate: SafetyGate, left: float, right: float, cycles: int, **override):
    """Step the gate with a constant request (engage held); returns the outputs."""
    return [gate.step(inputs(engage_request=True, requested_left_mps=left, requested_right_mps=right, **override), 0)
            for _ in range(cycles)]
