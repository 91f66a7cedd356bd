"""Fuzz (hypothesis, derandomised): whatever arrives, the command is finite and within the caps."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from planning.timed_trajectory import TimedTrajectory
from tests.safety.conftest import A_DT, DT, LIMITS, inputs
from vehicle.control.track_speed_retimer import TrackSpeedRetimer
from vehicle.control.tracker_config import TrackerConfig
from vehicle.control.trajectory_tracker import TrackerInputs, TrajectoryTracker
from vehicle.safety.gate import SafetyGate
from vehicle.safety.gate_types import DriveMode, GateState

T = LIMITS.max_track_speed_mps
D = LIMITS.max_track_speed_difference_mps
S = LIMITS.max_speed_mps

mostly = st.sampled_from([True] * 12 + [False])
rarely = st.sampled_from([False] * 12 + [True])
requests = st.one_of(
    st.floats(-12.0, 12.0),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0, T, -T]),
    st.floats(allow_nan=True, allow_infinity=True),
)
cycle = st.fixed_dictionaries(dict(
    drive_mode=st.sampled_from([DriveMode.UNMANNED] * 12 + [DriveMode.MANNED, DriveMode.ESTOP, 3]),
    inputs_valid=mostly, estimator_healthy=mostly, estimator_degraded=rarely, plan_fresh=mostly,
    estop_active=rarely, bus_alive=mostly, engage_request=st.booleans(),
    requested_left_mps=requests, requested_right_mps=requests,
))


def check(prev, out):
    assert all(math.isfinite(v) for v in (out.left_mps, out.right_mps))
    assert max(abs(out.left_mps), abs(out.right_mps)) <= T
    assert abs(out.right_mps - out.left_mps) <= D + 1e-9
    assert abs(out.left_mps + out.right_mps) / 2 <= S + 1e-9
    assert out.enable == (out.state in (GateState.ENGAGED, GateState.SOFT_STOP))
    if out.state in (GateState.DISENGAGED, GateState.ESTOP):
        assert (out.left_mps, out.right_mps) == (0.0, 0.0)
    if out.state != GateState.ESTOP:  # only the e-stop may jump (to zero)
        assert abs(out.left_mps - prev.left_mps) <= A_DT + 1e-9
        assert abs(out.right_mps - prev.right_mps) <= A_DT + 1e-9


@settings(max_examples=150, deadline=None, derandomize=True)
@given(st.lists(st.tuples(cycle, st.integers(1, 400)), min_size=1, max_size=12))
def test_any_input_sequence_keeps_the_caps(steps):
    gate = SafetyGate(LIMITS, DT)
    prev = gate.step(inputs(), 0)
    for fields, repeat in steps:
        for _ in range(repeat):
            out = gate.step(inputs(**fields), 0)
            check(prev, out)
            prev = out


reals = st.floats(allow_nan=True, allow_infinity=True, width=64)
plans = st.integers(0, 8).flatmap(lambda n: st.tuples(*[arrays(np.float64, n, elements=st.one_of(reals, st.floats(-5, 5)))] * 5))


@settings(max_examples=100, deadline=None, derandomize=True)
@given(st.lists(plans, min_size=1, max_size=10), st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-4, 4)))
def test_any_trajectory_contents_through_tracker_retimer_and_gate(plan_arrays, pose):
    tracker = TrajectoryTracker(TrackerConfig(), 2.0, LIMITS)
    retimer = TrackSpeedRetimer(LIMITS, DT)
    gate = SafetyGate(LIMITS, DT)
    prev = gate.step(inputs(), 0)
    k, engaged = 0, 0
    x0, y0, yaw0 = pose
    t = np.arange(0.0, 6.01, 0.1)
    for arrays5 in plan_arrays:
        for plan in (  # a good plan from the pose (so the gate engages), then the fuzzed one
                TimedTrajectory(k * 10_000_000, t, x0 + 3 * t * np.cos(yaw0), y0 + 3 * t * np.sin(yaw0),
                                np.full_like(t, yaw0), np.full_like(t, 3.0)),
                TimedTrajectory(k * 10_000_000, *arrays5)):
            for _ in range(30):
                now_ns = k * 10_000_000
                track = tracker.step(TrackerInputs(plan, *pose, 0.0), now_ns)
                if gate.state != GateState.ENGAGED:
                    retimer.reset(prev.left_mps, prev.right_mps)
                r = retimer.step(track.left_mps, track.right_mps)
                out = gate.step(inputs(plan_fresh=track.ok, engage_request=(k % 20) > 10,
                                       requested_left_mps=r.left_mps, requested_right_mps=r.right_mps), now_ns)
                check(prev, out)
                prev = out
                engaged += out.state == GateState.ENGAGED
                k += 1
    assert engaged > 0  # the caps were exercised while driving, not only at rest
