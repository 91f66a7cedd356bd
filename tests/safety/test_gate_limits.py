"""The gate's hard caps: construction refused beyond the absolute limits; speed, difference, accel, jerk."""

import math

import numpy as np
import pytest

from can_dbc.database import load_database
from foundation.vehicle_config import VehicleLimits
from tests.safety.conftest import A_DT, DT, LIMITS, drive_to, engaged_gate, inputs
from vehicle.control.track_speed_retimer import TrackSpeedRetimer
from vehicle.safety.gate import SafetyGate
from vehicle.safety.gate_types import GateFault, GateState
from vehicle.safety.limits_check import COMMAND_RANGE_MPS, GateLimitsError


@pytest.mark.parametrize("field, value", [
    ("max_speed_mps", 12.5),  # ABSOLUTE_MAX_SPEED_MPS = 12
    ("max_track_speed_mps", 10.5),  # within 12 but beyond the ±10 m/s command signal
    ("max_accel_mps2", 4.5),  # ABSOLUTE_MAX_ACCEL_MPS2 = 4
    ("max_jerk_mps3", 25.0),  # ABSOLUTE_MAX_JERK_MPS3 = 20
    ("max_track_speed_difference_mps", 9.0),  # ABSOLUTE_MAX_TRACK_SPEED_DIFFERENCE_MPS = 8
    ("max_accel_mps2", math.nan),
    ("max_jerk_mps3", 0.0),
    ("max_speed_mps", "fast"),
])
def test_refuses_limits_beyond_the_absolute_caps(field, value):
    # model_construct skips pydantic's validation: the gate must not rely on it.
    limits = VehicleLimits.model_construct(**{**LIMITS.model_dump(), field: value})
    with pytest.raises(GateLimitsError, match=f"limits.{field}"):
        SafetyGate(limits)


@pytest.mark.parametrize("cycle_s", [0.0, -0.01, math.inf, 0.5, True])
def test_refuses_a_bad_cycle(cycle_s):
    with pytest.raises(ValueError, match="cycle_s"):
        SafetyGate(LIMITS, cycle_s)


def test_command_range_matches_the_dbc():
    message = load_database().get_message_by_name("TRACK_SPEED_CMD")
    for name in ("LEFT_SPEED_CMD", "RIGHT_SPEED_CMD"):
        signal = message.get_signal_by_name(name)
        assert (signal.minimum, signal.maximum) == (-COMMAND_RANGE_MPS, COMMAND_RANGE_MPS)


def test_speed_cap_and_accel_cap():
    gate = engaged_gate()
    outs = drive_to(gate, 1e308, 1e308, 800)
    v = np.array([0.0] + [o.left_mps for o in outs])
    assert v.max() == pytest.approx(30.0 / 3.6) and v.max() <= 30.0 / 3.6  # T = 8.333 m/s, never above
    assert np.max(np.abs(np.diff(v))) <= A_DT + 1e-12
    assert all(o.faults & GateFault.REQUEST_LIMITED for o in outs)


def test_difference_cap_keeps_the_mean():
    gate = engaged_gate()
    outs = drive_to(gate, -5.0, 5.0, 600)
    # |r − l| = 10 > D = 4: shrunk toward the mean 0 -> (−2, 2)
    assert (outs[-1].left_mps, outs[-1].right_mps) == pytest.approx((-2.0, 2.0))
    assert max(abs(o.right_mps - o.left_mps) for o in outs) <= 4.0 + 1e-12


def test_mean_speed_cap_scales_both_tracks():
    limits = VehicleLimits(max_speed_mps=5.0, max_track_speed_mps=8.0)
    gate = engaged_gate(limits)
    outs = drive_to(gate, 8.0, 6.0, 800)
    # mean 7 > S = 5: scaled by 5/7 -> (5.714, 4.286), the ratio 8 : 6 kept
    assert (outs[-1].left_mps, outs[-1].right_mps) == pytest.approx((40.0 / 7.0, 30.0 / 7.0))


def test_a_step_request_is_never_overshot():
    # 8 -> 0 as a step while cruising: the jerk clamp ramps the decel up but never passes 0 (no reversing).
    gate = engaged_gate()
    drive_to(gate, 8.0, 8.0, 700)
    outs = drive_to(gate, 0.0, 0.0, 700)
    v = np.array([8.0] + [o.left_mps for o in outs])
    assert v.min() == 0.0 and v[-1] == 0.0
    assert np.max(np.abs(np.diff(v))) <= A_DT + 1e-12
    # the decel ramps in at j: first step 8 − 0.0005 (Δv = j dt² = 0.0005)
    assert v[1] == pytest.approx(8.0 - 0.0005)


def test_a_retimed_request_passes_unchanged():
    # The retimer's output respects a and j already: the gate must not add lag (output == request).
    gate = engaged_gate()
    retimer = TrackSpeedRetimer(LIMITS, DT)
    targets = [(6.0, 4.0)] * 300 + [(-1.0, 1.0)] * 300 + [(0.0, 0.0)] * 300
    for target in targets:
        r = retimer.step(*target)
        out = gate.step(inputs(engage_request=True, requested_left_mps=r.left_mps, requested_right_mps=r.right_mps), 0)
        assert (out.left_mps, out.right_mps) == pytest.approx((r.left_mps, r.right_mps), abs=1e-9)
        assert not out.faults & GateFault.REQUEST_LIMITED
    assert out.state == GateState.ENGAGED


def test_non_finite_request_is_a_fault_event_and_a_soft_stop():
    gate = engaged_gate()
    drive_to(gate, 3.0, 3.0, 400)
    out = gate.step(inputs(engage_request=True, requested_left_mps=3.0, requested_right_mps=math.nan), 0)
    assert out.state == GateState.SOFT_STOP and out.faults & GateFault.REQUEST_NON_FINITE
    assert ("request_non_finite", "left=3.0 right=nan") in out.events
    assert out.left_mps == pytest.approx(3.0, abs=A_DT) and math.isfinite(out.right_mps)
    assert gate.non_finite_requests == 1
