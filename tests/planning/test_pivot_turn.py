"""The turn on the spot (planning/pivot_turn.py): position held, the yaw along ruckig's jerk-limited profile."""

from __future__ import annotations

import math

import numpy as np
import pytest

from foundation.vehicle_config import VehicleLimits
from planning.pivot_turn import PivotLimits, pivot_trajectory

LIMITS = PivotLimits.for_gauge(2.0)


def test_the_limits_keep_each_track_at_half_a_metre_per_second_on_a_2_m_gauge():
    # tracks at ±ω·gauge/2: 0.5 m/s / 1 m = 0.5 rad/s, 0.5 m/s² → 0.5 rad/s², 2 m/s³ → 2 rad/s³
    assert (LIMITS.max_yaw_rate_radps, LIMITS.max_yaw_accel_radps2, LIMITS.max_yaw_jerk_radps3) == (0.5, 0.5, 2.0)
    assert PivotLimits.for_gauge(4.0).max_yaw_rate_radps == 0.25  # a wider gauge turns slower for the same tracks
    with pytest.raises(ValueError, match="track_gauge_m"):
        PivotLimits.for_gauge(0.0)


def test_a_turn_holds_the_position_and_reaches_the_target_in_the_time_optimal_profile():
    p = pivot_trajectory(3.0, -2.0, 0.97, -0.13, 5_000_000_000, 0.1, 6.0, LIMITS)
    traj = p.trajectory
    assert traj.problem(VehicleLimits()) is None and len(traj) == 61  # 6 s at 0.1 s, t = 0 included
    assert np.all(traj.x_m == 3.0) and np.all(traj.y_m == -2.0) and np.all(traj.speed_mps == 0.0)
    assert traj.yaw_rad[0] == pytest.approx(0.97) and traj.yaw_rad[-1] == pytest.approx(-0.13, abs=1e-9)
    # 1.1 rad at 0.5 rad/s, 0.5 rad/s², 2 rad/s³: up to speed in v/a + a/j = 1 + 0.25 = 1.25 s covering
    # v·1.25/2 = 0.3125 rad, the same down; cruise (1.1 − 0.625) / 0.5 = 0.95 s → 2·1.25 + 0.95 = 3.45 s
    assert p.profile.duration == pytest.approx(3.45, abs=1e-6)
    rate = np.diff(traj.yaw_rad) / 0.1
    assert np.all(rate <= 1e-12) and rate.min() >= -0.5 - 1e-9  # turning right, never faster than 0.5 rad/s
    assert np.all(traj.yaw_rad[35:] == traj.yaw_rad[-1])  # held from 3.5 s on (after 3.45 s)


def test_it_turns_the_short_way_round_and_continues_a_turn_from_its_own_state():
    p = pivot_trajectory(0.0, 0.0, 3.0, -3.0, 0, 0.1, 6.0, LIMITS)
    # −3.0 is 2π − 6.0 = 0.283 rad to the left of 3.0, not 6.0 rad to the right
    assert p.trajectory.yaw_rad[-1] == pytest.approx(3.0 + (2 * math.pi - 6.0), abs=1e-9)
    long = pivot_trajectory(0.0, 0.0, 0.0, 3.0, 0, 0.1, 6.0, LIMITS)
    yaw, rate, accel = long.state_at(2_000_000_000)  # 2 s in: cruising at the full rate
    assert rate == pytest.approx(0.5) and accel == pytest.approx(0.0, abs=1e-9)
    again = pivot_trajectory(0.0, 0.0, yaw, 3.0, 2_000_000_000, 0.1, 6.0, LIMITS, rate, accel)
    # continued: the first 0.1 s turns 0.5 · 0.1 = 0.05 rad (a restart from rest would turn 2/6 · 0.1³ ≈ 3e-4)
    assert again.trajectory.yaw_rad[1] - yaw == pytest.approx(0.05, abs=1e-6)
    assert again.trajectory.yaw_rad[-1] == pytest.approx(3.0, abs=1e-9)
    assert long.state_at(60_000_000_000)[1:] == (0.0, 0.0)  # after its end: held


def test_bad_input_is_refused_with_what_was_wrong():
    with pytest.raises(ValueError, match="non-finite"):
        pivot_trajectory(0.0, float("nan"), 0.0, 1.0, 0, 0.1, 6.0, LIMITS)
    with pytest.raises(ValueError, match="non-positive"):
        pivot_trajectory(0.0, 0.0, 0.0, 1.0, 0, 0.0, 6.0, LIMITS)
