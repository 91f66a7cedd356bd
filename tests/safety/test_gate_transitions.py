"""Every transition of the gate, the refused engages, and no automatic re-engage."""

import math

import numpy as np
import pytest

from tests.safety.conftest import A_DT, DT, LIMITS, drive_to, engaged_gate, inputs
from vehicle.safety.gate import SafetyGate
from vehicle.safety.gate_types import DriveMode, GateFault, GateState, VehicleFault


def test_starts_disengaged_and_sends_the_inactive_command():
    gate = SafetyGate(LIMITS, DT)
    out = gate.step(inputs(requested_left_mps=5.0, requested_right_mps=5.0), 0)
    assert (out.state, out.left_mps, out.right_mps, out.enable, out.faults) == (GateState.DISENGAGED, 0.0, 0.0, False, 0)


def test_a_request_held_since_start_up_is_no_rising_edge():
    gate = SafetyGate(LIMITS, DT)
    assert gate.step(inputs(engage_request=True), 0).state == GateState.DISENGAGED
    assert gate.step(inputs(engage_request=False), 0).state == GateState.DISENGAGED
    out = gate.step(inputs(engage_request=True, requested_left_mps=1.0, requested_right_mps=1.0), 0)
    assert out.state == GateState.ENGAGED and out.enable
    assert ("transition", "DISENGAGED -> ENGAGED: engage request") in out.events
    # first cycle from rest: accel may rise by j·dt per cycle, so Δv ≤ j dt² = 5 · 0.0001 = 0.0005 m/s
    assert (out.left_mps, out.right_mps) == pytest.approx((0.0005, 0.0005))


@pytest.mark.parametrize("override, reason", [
    (dict(drive_mode=DriveMode.MANNED), "drive mode MANNED"),
    (dict(plan_fresh=False), "plan stale"),
    (dict(estimator_degraded=True), "estimator degraded"),
    (dict(estimator_healthy=False), "estimator unhealthy"),
    (dict(inputs_valid=False), "inputs stale or invalid"),
    (dict(requested_left_mps=math.nan), "non-finite request"),
    (dict(immobilised=True), "immobilised"),
    (dict(immobilised=None), "immobilised"),  # a hazard flag: anything but False counts as set
])
def test_engage_refused(override, reason):
    gate = SafetyGate(LIMITS, DT)
    gate.step(inputs(**override), 0)
    out = gate.step(inputs(engage_request=True, **override), 0)
    assert out.state == GateState.DISENGAGED and not out.enable and (out.left_mps, out.right_mps) == (0.0, 0.0)
    refused = [d for n, d in out.events if n == "engage_refused"]
    assert len(refused) == 1 and reason in refused[0] and gate.refused_engages == 1
    # the condition clears while the button is still held: no edge, no engage
    assert gate.step(inputs(engage_request=True), 0).state == GateState.DISENGAGED


def test_engage_refused_lists_every_reason():
    gate = SafetyGate(LIMITS, DT)
    out = gate.step(inputs(engage_request=False, plan_fresh=False, estimator_degraded=True), 0)
    assert out.faults == GateFault.PLAN_STALE | GateFault.ESTIMATOR_DEGRADED  # 8 | 4 = 12
    out = gate.step(inputs(engage_request=True, plan_fresh=False, estimator_degraded=True), 0)
    assert [d for n, d in out.events if n == "engage_refused"] == ["estimator degraded; plan stale"]


@pytest.mark.parametrize("override, reason", [
    (dict(plan_fresh=False), "plan stale"),
    (dict(inputs_valid=False), "inputs stale or invalid"),
    (dict(estimator_degraded=True), "estimator degraded"),
    (dict(estimator_healthy=False), "estimator unhealthy"),
    (dict(drive_mode=DriveMode.MANNED), "drive mode MANNED"),
    (dict(requested_left_mps=math.inf), "non-finite request"),
    (dict(immobilised=True), "immobilised"),
])
def test_engaged_to_soft_stop_then_disengaged(override, reason):
    gate = engaged_gate()
    drive_to(gate, 2.0, 2.0, 300)  # 2 m/s reached: 2/1.5 + 0.3 = 1.63 s < 3 s
    fields = dict(requested_left_mps=2.0, requested_right_mps=2.0)
    fields.update(override)
    out = gate.step(inputs(engage_request=True, **fields), 0)
    assert out.state == GateState.SOFT_STOP and out.enable
    assert any(n == "transition" and d.startswith("ENGAGED -> SOFT_STOP") and reason in d for n, d in out.events)
    outs = [gate.step(inputs(engage_request=True, **fields), 0) for _ in range(200)]
    # from 2 m/s: 2 / 1.5 + 0.3 = 1.633 s = 164 cycles, then DISENGAGED with the inactive command
    assert outs[-1].state == GateState.DISENGAGED and not outs[-1].enable
    assert (outs[-1].left_mps, outs[-1].right_mps) == (0.0, 0.0)


def test_soft_stop_from_8_mps_within_the_limits_and_in_time():
    gate = engaged_gate()
    outs = drive_to(gate, 8.0, 8.0, 700)  # 8/1.5 + 0.3 = 5.63 s < 7 s
    assert outs[-1].left_mps == 8.0
    stop = [gate.step(inputs(engage_request=True, plan_fresh=False, requested_left_mps=8.0, requested_right_mps=8.0), 0)
            for _ in range(600)]
    speeds = np.array([8.0] + [o.left_mps for o in stop])
    at_zero = int(np.argmax([o.state == GateState.DISENGAGED for o in stop])) + 1  # cycles until DISENGAGED
    # v/a + a/j + one cycle = 8/1.5 + 1.5/5 + 0.01 = 5.6433 s = 564.3 cycles
    assert at_zero * DT <= 8.0 / 1.5 + 1.5 / 5.0 + DT
    assert np.max(np.abs(np.diff(speeds))) <= A_DT + 1e-9  # never more than a·dt = 0.015 m/s per cycle
    accel = np.diff(speeds) / DT
    assert np.max(np.abs(np.diff(accel[:at_zero - 1]))) <= 5.0 * DT + 1e-6  # jerk ≤ j: Δa ≤ 0.05 m/s² per cycle
    assert np.all(speeds[:at_zero + 1] >= 0.0) and speeds[at_zero] == 0.0  # no reversing


def test_soft_stop_keeps_the_curvature():
    gate = engaged_gate()
    drive_to(gate, 6.0, 3.0, 600)
    stop = [gate.step(inputs(plan_fresh=False), 0) for _ in range(500)]
    moving = [o for o in stop if o.state == GateState.SOFT_STOP and o.right_mps > 1e-6]
    assert len(moving) > 100
    assert [o.left_mps / o.right_mps for o in moving] == pytest.approx([2.0] * len(moving), rel=1e-6)  # 6 : 3


def test_soft_stop_is_not_cancelled_and_no_auto_re_engage():
    gate = engaged_gate()
    drive_to(gate, 3.0, 3.0, 400)
    assert gate.step(inputs(engage_request=True, plan_fresh=False), 0).state == GateState.SOFT_STOP
    # the plan is fresh again and the button is released and pressed: the stop goes on
    gate.step(inputs(engage_request=False), 0)
    out = gate.step(inputs(engage_request=True, requested_left_mps=3.0, requested_right_mps=3.0), 0)
    assert out.state == GateState.SOFT_STOP and ("engage_refused", "soft stop in progress") in out.events
    outs = drive_to(gate, 3.0, 3.0, 400)  # button held, everything healthy
    assert outs[-1].state == GateState.DISENGAGED and (outs[-1].left_mps, outs[-1].right_mps) == (0.0, 0.0)
    gate.step(inputs(engage_request=False), 0)
    assert gate.step(inputs(engage_request=True), 0).state == GateState.ENGAGED  # only a new edge


@pytest.mark.parametrize("override, fault", [
    (dict(estop_active=True), GateFault.ESTOP_ACTIVE),
    (dict(drive_mode=DriveMode.ESTOP), GateFault.DRIVE_MODE_ESTOP),
    (dict(bus_alive=False), GateFault.BUS_LOST),
    (dict(drive_mode=3), GateFault.DRIVE_MODE_INVALID),  # 2-bit field value outside the DBC table
    (dict(estop_active=None), GateFault.ESTOP_ACTIVE),  # fail-safe: not exactly False is active
    (dict(bus_alive=None), GateFault.BUS_LOST),  # fail-safe: not exactly True is lost
    (dict(vehicle_faults=int(VehicleFault.COMMAND_TIMEOUT)), GateFault.VEHICLE_FAULT),  # the ECU zeroed itself
    (dict(vehicle_faults=int(VehicleFault.DRIVE_LEFT)), GateFault.VEHICLE_FAULT),
    (dict(vehicle_faults=None), GateFault.VEHICLE_FAULT),  # fail-safe: not known counts as every fault
])
def test_estop_is_zero_at_once_and_leaves_only_to_disengaged(override, fault):
    gate = engaged_gate()
    drive_to(gate, 8.0, 8.0, 700)
    out = gate.step(inputs(engage_request=True, requested_left_mps=8.0, requested_right_mps=8.0, **override), 0)
    assert (out.state, out.left_mps, out.right_mps, out.enable) == (GateState.ESTOP, 0.0, 0.0, False)
    assert out.faults & fault
    held = drive_to(gate, 8.0, 8.0, 5, **override)
    assert all(o.state == GateState.ESTOP and (o.left_mps, o.right_mps) == (0.0, 0.0) for o in held)
    # a reset while the cause holds is refused, naming it
    out = gate.step(inputs(engage_request=True, estop_reset_request=True, **override), 0)
    assert out.state == GateState.ESTOP and [n for n, _ in out.events] == ["estop_reset_refused"]
    # entered while driving, the ESTOP holds after its cause clears, until an operator resets it
    out = gate.step(inputs(engage_request=True, requested_left_mps=8.0, requested_right_mps=8.0), 0)
    assert (out.state, out.enable) == (GateState.ESTOP, False) and [n for n, _ in out.events] == ["estop_reset_needed"]
    assert drive_to(gate, 8.0, 8.0, 3)[-1].state == GateState.ESTOP  # said once, held
    out = gate.step(inputs(engage_request=True, estop_reset_request=True), 0)
    assert out.state == GateState.DISENGAGED and not out.enable  # reset: disengaged, not engaged
    assert ("transition", "ESTOP -> DISENGAGED: e-stop cleared and reset by the operator") in out.events
    assert drive_to(gate, 8.0, 8.0, 3)[-1].state == GateState.DISENGAGED  # held button: no re-engage


def test_estop_overrides_a_soft_stop():
    gate = engaged_gate()
    drive_to(gate, 4.0, 4.0, 400)
    assert gate.step(inputs(plan_fresh=False), 0).state == GateState.SOFT_STOP
    out = gate.step(inputs(plan_fresh=False, estop_active=True), 0)
    assert (out.state, out.left_mps, out.enable) == (GateState.ESTOP, 0.0, False)


def test_numpy_bools_count_as_bools():
    gate = SafetyGate(LIMITS, DT)
    gate.step(inputs(), 0)
    out = gate.step(inputs(engage_request=np.True_, bus_alive=np.True_, estop_active=np.False_), 0)
    assert out.state == GateState.ENGAGED


def test_a_stop_says_which_input_and_why_the_estimator_is_unhealthy():
    gate = engaged_gate()
    out = gate.step(inputs(engage_request=True, inputs_valid=False, estimator_healthy=False,
                           inputs_detail="IMU_RATES 41 ms old (limit 30 ms)", estimator_detail="stale: imu"), 0)
    # at standstill the stop ramp is done at once: SOFT_STOP, then DISENGAGED in the same cycle
    assert [d for n, d in out.events if n == "transition"] == [
        "ENGAGED -> SOFT_STOP: inputs stale or invalid (IMU_RATES 41 ms old (limit 30 ms)); "
        "estimator unhealthy (stale: imu)", "SOFT_STOP -> DISENGAGED: stopped"]


def test_a_detail_never_permits_motion_and_garbage_is_left_out():
    gate = SafetyGate(LIMITS, DT)
    gate.step(inputs(), 0)
    # a detail on a valid input changes nothing; a non-string detail is dropped from the words
    assert gate.step(inputs(engage_request=True, inputs_detail="ignored"), 0).state == GateState.ENGAGED
    out = gate.step(inputs(engage_request=True, estimator_healthy=False, estimator_detail=None), 0)
    assert [d for n, d in out.events if n == "transition"][0] == "ENGAGED -> SOFT_STOP: estimator unhealthy"


def test_an_immobilised_vehicle_stops_with_what_the_tracks_and_the_vehicle_did():
    gate = engaged_gate()
    detail = "tracks at 1.45 / 1.88 m/s for 3.0 s, the vehicle moving 0.02 m/s and turning 0.00 rad/s"
    out = gate.step(inputs(engage_request=True, immobilised=True, immobilised_detail=detail), 0)
    assert out.faults == GateFault.IMMOBILISED == 1 << 12  # bit 12 of CONTROLLER_HEARTBEAT.FAULTS
    assert [d for n, d in out.events if n == "transition"][0] == f"ENGAGED -> SOFT_STOP: immobilised ({detail})"


def test_a_vehicle_fault_names_each_bit_and_a_rejected_command_crc_alone_does_not_stop():
    # COMMAND_TIMEOUT | OVERTEMP = 4 + 16 = 20, plus bit 6 (64), which the DBC's table does not define
    gate = engaged_gate()
    out = gate.step(inputs(engage_request=True, vehicle_faults=20 + 64), 0)
    assert out.faults == GateFault.VEHICLE_FAULT == 1 << 13  # bit 13 of CONTROLLER_HEARTBEAT.FAULTS
    assert [d for n, d in out.events if n == "transition"] == [
        "ENGAGED -> ESTOP: vehicle fault COMMAND_TIMEOUT, OVERTEMP, undefined bits 0x40"]
    # once the ECU reports no fault (its timeout clears with the next valid command): DISENGAGED, and only a
    # new rising edge engages
    out = gate.step(inputs(engage_request=True, vehicle_faults=0, estop_reset_request=True), 0)
    assert out.state == GateState.DISENGAGED and (
        "transition", "ESTOP -> DISENGAGED: e-stop cleared and reset by the operator") in out.events
    assert gate.step(inputs(engage_request=True), 0).state == GateState.DISENGAGED
    # COMMAND_CRC (8): one corrupted command the ECU rejected — it engages and drives on
    gate = engaged_gate()
    assert gate.step(inputs(engage_request=True, vehicle_faults=int(VehicleFault.COMMAND_CRC)), 0).state == GateState.ENGAGED
    # a value outside the 8-bit signal is not a fault set to trust: every fault
    out = gate.step(inputs(engage_request=True, vehicle_faults=256), 0)
    assert [d for n, d in out.events if n == "transition"] == ["ENGAGED -> ESTOP: vehicle fault unknown (256)"]


def test_an_estop_while_parked_clears_with_its_cause():
    gate = SafetyGate(LIMITS, DT)
    gate.step(inputs(), 0)
    assert gate.step(inputs(estop_active=True), 0).state == GateState.ESTOP  # DISENGAGED -> ESTOP
    out = gate.step(inputs(), 0)  # nothing was moving: no reset needed, and still no engage without a request
    assert out.state == GateState.DISENGAGED and ("transition", "ESTOP -> DISENGAGED: e-stop cleared") in out.events


def test_an_operator_disengage_soft_stops_and_a_new_request_engages_again():
    gate = engaged_gate()
    drive_to(gate, 4.0, 4.0, 400)
    out = gate.step(inputs(engage_request=True, requested_left_mps=4.0, requested_right_mps=4.0,
                           disengage_request=True), 0)
    assert out.state == GateState.SOFT_STOP and ("transition", "ENGAGED -> SOFT_STOP: operator disengage") in out.events
    assert out.enable and 0.0 < out.left_mps < 4.0  # the ramp down from 4 m/s, not a jump to zero
    # ramping at most max_accel · dt per cycle: 4 m/s at 1.5 m/s² takes ≥ 4 / 0.015 ≈ 267 cycles of 10 ms
    ramp = drive_to(gate, 4.0, 4.0, 600)
    assert ramp[-1].state == GateState.DISENGAGED
    assert sum(o.state == GateState.SOFT_STOP for o in ramp) >= 4.0 / (LIMITS.max_accel_mps2 * DT) - 2
    # a disengage when not engaged is said to be ignored, and nothing changes
    out = gate.step(inputs(disengage_request=True), 0)
    assert out.state == GateState.DISENGAGED and out.events == [
        ("operator_request_ignored", "disengage: the gate is DISENGAGED, not ENGAGED")]
    # the cause was the operator, not a fault: a new request engages at once
    gate.step(inputs(engage_request=False), 0)
    assert gate.step(inputs(engage_request=True), 0).state == GateState.ENGAGED
