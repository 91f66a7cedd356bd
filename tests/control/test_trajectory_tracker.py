"""The Kanayama tracker: convergence in closed loop with a unicycle, and refusals with a reason."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from foundation.vehicle_config import VehicleLimits
from planning.timed_trajectory import NS_PER_S, TimedTrajectory
from vehicle.control.tracker_config import TrackerConfig
from vehicle.control.trajectory_tracker import TrackerInputs, TrajectoryTracker, sample, wrap_angle

GAUGE_M = 2.0
LIMITS = VehicleLimits()
CYCLE_S = 0.01
PLAN_PERIOD_CYCLES = 10  # the planner re-plans at 10 Hz


def plan_from(reference, stamp_ns, horizon_s=6.0, dt=0.1):
    """What a planner would send at ``stamp_ns``: the reference motion sampled over the horizon."""
    t = np.arange(0.0, horizon_s + 1e-9, dt)
    x, y, yaw, v = reference(stamp_ns / NS_PER_S + t)
    return TimedTrajectory(stamp_ns, t, x, y, yaw, v)


def straight_east(t, speed=4.0):
    return speed * t, np.zeros_like(t), np.zeros_like(t), np.full_like(t, speed)


def circle_left(t, speed=3.0, radius=20.0):
    # Starts at (0, 0) heading east, centre (0, R): yaw = v t / R.
    yaw = speed * t / radius
    return radius * np.sin(yaw), radius * (1.0 - np.cos(yaw)), yaw, np.full_like(t, speed)


def drive(reference, x, y, yaw, seconds):
    """Closed loop: re-plan at 10 Hz, track at 100 Hz, integrate a unicycle with the commanded (v, ω)."""
    tracker = TrajectoryTracker(TrackerConfig(), GAUGE_M, LIMITS)
    cross = []
    for k in range(int(round(seconds / CYCLE_S))):
        now_ns = k * 10_000_000
        if k % PLAN_PERIOD_CYCLES == 0:
            plan = plan_from(reference, now_ns)
        out = tracker.step(TrackerInputs(plan, x, y, yaw, 0.0), now_ns)
        assert out.ok, out.reason
        cross.append(out.cross_track_m)
        # exact unicycle arc over one cycle
        x += out.v_mps * math.cos(yaw) * CYCLE_S
        y += out.v_mps * math.sin(yaw) * CYCLE_S
        yaw += out.omega_radps * CYCLE_S
    return np.array(cross), out


def test_converges_onto_a_straight_line_from_a_1_5_m_offset():
    # 1.5 m left of the line, 0.2 rad off. Critically damped with a 1 / √0.09 = 3.3 m length constant:
    # after 8 s at 4 m/s = 32 m ≈ 9.6 constants the offset is (1 + 9.6) e^−9.6 · 1.5 ≈ 1e−3 m.
    cross, out = drive(straight_east, 0.0, 1.5, 0.2, 8.0)
    assert abs(cross[0]) == pytest.approx(1.5 * math.cos(0.2), abs=0.05)  # reference 1.5 m to the right
    assert abs(cross[-1]) < 0.1
    assert abs(out.heading_error_rad) < 0.02


def test_converges_onto_a_circle_from_an_offset():
    # R = 20 m at 3 m/s: ω_r = 3 / 20 = 0.15 rad/s feed-forward. Start 1 m outside (y = −1), 10 s.
    cross, out = drive(circle_left, 0.0, -1.0, 0.0, 10.0)
    assert abs(cross[-1]) < 0.1
    assert out.omega_radps == pytest.approx(0.15, abs=0.02)
    # on the circle the track speeds are v ∓ ω B / 2 = 3 ∓ 0.15 = 2.85 / 3.15
    assert (out.left_mps, out.right_mps) == pytest.approx((2.85, 3.15), abs=0.05)


def test_feed_forward_alone_on_the_reference():
    # On the reference with no error the command is the reference: v = 4, ω = 0.
    plan = plan_from(straight_east, 0)
    out = TrajectoryTracker(TrackerConfig(), GAUGE_M).step(TrackerInputs(plan, 0.0, 0.0, 0.0, 4.0), 0)
    assert (out.v_mps, out.omega_radps, out.cross_track_m, out.along_track_s) == pytest.approx((4.0, 0.0, 0.0, 0.0))


def test_behind_schedule_speeds_up_and_reports_it():
    # 1 m behind the reference at t = 0: e_x = 1 -> v = 4 cos 0 + 0.8 · 1 = 4.8 m/s.
    plan = plan_from(straight_east, 0)
    out = TrajectoryTracker(TrackerConfig(), GAUGE_M).step(TrackerInputs(plan, -1.0, 0.0, 0.0, 4.0), 0)
    assert out.ok and out.v_mps == pytest.approx(4.8)
    # at t = 0.2 s the reference is at x = 0.8; the vehicle at x = 0.4 is at plan time 0.1 s: 0.1 s behind
    out = TrajectoryTracker(TrackerConfig(), GAUGE_M).step(TrackerInputs(plan, 0.4, 0.0, 0.0, 4.0), 200_000_000)
    assert out.ok and out.along_track_s == pytest.approx(-0.1)
    assert out.v_mps == pytest.approx(4.0 + 0.8 * 0.4)  # e_x = 0.8 − 0.4 = 0.4 m


def test_sample_yaw_rate_across_the_wrap():
    # yaw 3.1 -> −3.1 rad in 0.1 s is +0.0832 rad (unwrapped), a yaw rate of 0.832 rad/s, not −62.
    plan = TimedTrajectory(0, [0.0, 0.1], [0.0, 0.1], [0.0, 0.0], [3.1, -3.1], [1.0, 1.0])
    ref = sample(plan, 0.05)
    assert ref.yaw_rate_radps == pytest.approx((2 * math.pi - 6.2) / 0.1)
    assert wrap_angle(ref.yaw_rad) == pytest.approx(math.pi, abs=1e-9)


@pytest.mark.parametrize("now_ns, pose, plan_kw, reason", [
    (400_000_000, (0.0, 0.0, 0.0), {}, "stale trajectory"),  # 0.4 s > 0.3 s
    (-100_000_000, (0.0, 0.0, 0.0), {}, "in the future"),  # 0.1 s > 0.05 s
    (0, (math.nan, 0.0, 0.0), {}, "pose not finite"),
    (0, (0.0, 6.0, 0.0), {}, "off the trajectory"),  # 6 m > 5 m
    (0, (0.0, 0.0, 0.0), {"speed_mps": [1.0, 99.0]}, "malformed trajectory"),
    (250_000_000, (0.0, 0.0, 0.0), {"t_s": [0.0, 0.2]}, "exhausted"),
    (50_000_000, (0.0, 0.0, 0.0), {"t_s": [0.1, 0.2]}, "starts at"),
])
def test_refusals_give_zero_and_a_reason(now_ns, pose, plan_kw, reason):
    fields = dict(t_s=[0.0, 1.0], x_m=[0.0, 1.0], y_m=[0.0, 0.0], yaw_rad=[0.0, 0.0], speed_mps=[1.0, 1.0])
    fields.update(plan_kw)
    out = TrajectoryTracker(TrackerConfig(), GAUGE_M).step(TrackerInputs(TimedTrajectory(0, **fields), *pose, 0.0), now_ns)
    assert not out.ok and reason in out.reason
    assert (out.v_mps, out.omega_radps, out.left_mps, out.right_mps) == (0.0, 0.0, 0.0, 0.0)


def test_no_trajectory_yet():
    out = TrajectoryTracker(TrackerConfig(), GAUGE_M).step(TrackerInputs(None, 0.0, 0.0, 0.0, 0.0), 0)
    assert not out.ok and out.reason == "no trajectory"


reals = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(max_examples=150, deadline=None, derandomize=True)
@given(st.integers(0, 8).flatmap(lambda n: st.tuples(*[arrays(np.float64, n, elements=reals)] * 5)),
       st.tuples(reals, reals, reals), st.integers(-10**9, 10**9))
def test_any_trajectory_gives_a_finite_command_within_the_caps(arrays5, pose, now_ns):
    out = TrajectoryTracker(TrackerConfig(), GAUGE_M).step(TrackerInputs(TimedTrajectory(0, *arrays5), *pose, 0.0), now_ns)
    values = (out.v_mps, out.omega_radps, out.left_mps, out.right_mps)
    assert all(math.isfinite(v) for v in values)
    assert max(abs(out.left_mps), abs(out.right_mps)) <= LIMITS.max_track_speed_mps + 1e-9
    assert abs(out.right_mps - out.left_mps) <= LIMITS.max_track_speed_difference_mps + 1e-9
    assert out.ok or values == (0.0, 0.0, 0.0, 0.0)


def test_a_prepared_plan_tracks_exactly_as_one_checked_in_the_step(monkeypatch):
    """``prepare`` (the planner thread's, at each new plan) does the per-plan check and geometry ahead; the
    step then uses them as they are and gives the output an unprepared tracker computes for itself."""
    plan = plan_from(circle_left, 0)
    prepared, plain = TrajectoryTracker(TrackerConfig(), GAUGE_M, LIMITS), TrajectoryTracker(TrackerConfig(), GAUGE_M, LIMITS)
    prepared.prepare(plan)
    checks = []
    monkeypatch.setattr(TimedTrajectory, "problem", lambda self, limits: checks.append(self) or None)
    for k, pose in enumerate([(0.3, -0.2, 0.05), (0.5, 0.1, 0.1), (0.9, 0.3, 0.2)]):
        inputs = TrackerInputs(plan, *pose, 3.0)
        assert prepared.step(inputs, k * 10_000_000) == plain.step(inputs, k * 10_000_000)
    assert checks == [plan]  # the unprepared tracker checked the plan once in its step, the prepared one never


def test_a_prepared_malformed_plan_is_refused_with_its_reason():
    bad = TimedTrajectory(0, [0.0, 1.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0], [1.0, 99.0])  # 99 m/s: beyond the limit
    tracker = TrajectoryTracker(TrackerConfig(), GAUGE_M, LIMITS)
    tracker.prepare(bad)
    out = tracker.step(TrackerInputs(bad, 0.0, 0.0, 0.0, 0.0), 0)
    assert not out.ok and "malformed trajectory" in out.reason
