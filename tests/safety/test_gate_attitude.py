"""The tip-over guard: the INS roll / pitch beyond the limits (or not known) stops the vehicle and
refuses an engage (VehicleLimits: 25° roll, 38° pitch by default)."""

import math

import pytest

from foundation.vehicle_config import VehicleLimits
from tests.safety.conftest import A_DT, DT, LIMITS, drive_to, engaged_gate, inputs
from vehicle.safety.gate import SafetyGate
from vehicle.safety.gate_types import GateFault, GateState
from vehicle.safety.limits_check import GateLimitsError


@pytest.mark.parametrize("roll_deg, pitch_deg, stops", [
    (24.9, 0.0, False),   # inside 25°
    (25.1, 0.0, True),
    (-25.1, 0.0, True),   # either side
    (0.0, 37.9, False),   # inside 38°
    (0.0, -38.1, True),
])
def test_engaged_gate_soft_stops_beyond_the_attitude_limits(roll_deg, pitch_deg, stops):
    gate = engaged_gate()
    drive_to(gate, 2.0, 2.0, 200)  # 200 cycles at 0.015 m/s per cycle: 2 m/s reached after ~140 (+ jerk ramp)
    out = drive_to(gate, 2.0, 2.0, 1, roll_rad=math.radians(roll_deg), pitch_rad=math.radians(pitch_deg))[0]
    assert (out.state == GateState.SOFT_STOP) is stops
    assert bool(out.faults & GateFault.ATTITUDE_LIMIT) is stops
    if stops:
        assert any(n == "transition" and "ENGAGED -> SOFT_STOP: attitude" in d for n, d in out.events)
        assert 2.0 - out.left_mps <= A_DT + 1e-12  # the ramp starts from the last setpoint within a·dt


@pytest.mark.parametrize("roll", [None, math.nan, math.inf, "level"])
def test_an_unknown_attitude_counts_as_beyond_the_limits(roll):
    gate = SafetyGate(LIMITS, DT)
    gate.step(inputs(roll_rad=roll), 0)
    out = gate.step(inputs(engage_request=True, roll_rad=roll), 0)
    assert out.state == GateState.DISENGAGED and out.faults & GateFault.ATTITUDE_LIMIT
    refused = [d for n, d in out.events if n == "engage_refused"]
    assert len(refused) == 1 and "attitude roll unknown" in refused[0]


def test_engage_refused_on_a_side_slope_names_the_angles():
    gate = SafetyGate(LIMITS, DT)
    gate.step(inputs(roll_rad=math.radians(27.0)), 0)
    out = gate.step(inputs(engage_request=True, roll_rad=math.radians(27.0)), 0)
    refused = [d for n, d in out.events if n == "engage_refused"]
    assert refused == ["attitude roll 27.0°, pitch 0.0° beyond the limits (25°, 38°)"]


def test_the_soft_stop_is_not_cancelled_when_the_vehicle_levels_again():
    gate = engaged_gate()
    drive_to(gate, 1.0, 1.0, 100)
    drive_to(gate, 1.0, 1.0, 1, roll_rad=math.radians(26.0))
    outs = drive_to(gate, 1.0, 1.0, 300)  # level again, request held: ramps to zero, no re-engage
    assert outs[-1].state == GateState.DISENGAGED and (outs[-1].left_mps, outs[-1].right_mps) == (0.0, 0.0)


def test_attitude_limits_beyond_the_absolute_caps_are_refused():
    with pytest.raises(ValueError, match="max_roll_deg"):
        VehicleLimits(max_roll_deg=36.0)  # absolute cap 35°
    with pytest.raises(GateLimitsError, match=r"limits.max_pitch_deg = 41.0 is outside \(0, 40.0\]"):
        SafetyGate(VehicleLimits.model_construct(**{**VehicleLimits().model_dump(), "max_pitch_deg": 41.0}), DT)
