"""The pieces by hand: measurement models, motion model, gate threshold, the re-initialisation rule, config."""

import math

import numpy as np
import pydantic
import pytest

from tests.estimation.conftest import new_estimator
from vehicle.estimation import EstimatorConfig
from vehicle.estimation.measurements import (
    antenna_offset_world,
    gnss_model,
    gyro_yaw_rate,
    odometry_model,
    odometry_speed_yaw_rate,
)
from vehicle.estimation.motion_model import DIM, propagate, wrap_angle
from vehicle.estimation.rejection_streak import RejectionStreak

S = 1_000_000_000


def state(x=0.0, y=0.0, yaw=0.0, v=0.0, w=0.0, b=0.0, slip=0.0):
    return np.array([[x], [y], [yaw], [v], [w], [b], [slip]])


def test_propagate_straight_and_turning():
    s, f = propagate(state(x=1.0, v=2.0), 0.5, 30.0)
    assert s[0, 0] == pytest.approx(2.0) and s[1, 0] == pytest.approx(0.0)  # x += 2 m/s · 0.5 s
    assert f[0, 3] == pytest.approx(0.5)  # ∂x/∂v = cos(0) · dt
    # quarter turn in 1 s at v = 1: mid-step heading π/4 → displacement (cos π/4, sin π/4) · 1 m
    s, _ = propagate(state(v=1.0, w=math.pi / 2), 1.0, 30.0)
    assert s[0, 0] == pytest.approx(math.sqrt(0.5)) and s[1, 0] == pytest.approx(math.sqrt(0.5))
    assert s[2, 0] == pytest.approx(math.pi / 2)
    s, _ = propagate(state(slip=0.04), 3.0, 30.0)
    assert s[6, 0] == pytest.approx(0.04 * math.exp(-0.1))  # Gauss–Markov decay exp(−3 s / 30 s)


def test_propagate_jacobian_matches_finite_differences():
    s0 = state(x=3.0, y=-2.0, yaw=0.7, v=4.0, w=0.3, b=0.001, slip=0.02)
    _, f = propagate(s0, 0.01, 30.0)
    numeric = np.zeros((DIM, DIM))
    for j in range(DIM):
        d = np.zeros((DIM, 1))
        d[j] = 1e-6
        numeric[:, j] = ((propagate(s0 + d, 0.01, 30.0)[0] - propagate(s0 - d, 0.01, 30.0)[0]) / 2e-6).ravel()
    assert f == pytest.approx(numeric, abs=1e-7)


def test_wrap_angle():
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(-3 * math.pi / 2) == pytest.approx(math.pi / 2)


def test_gyro_and_odometry_models():
    # level: ψ̇ = ω_z; rolled 0.1 rad: (sin 0.1 · 0.2 + cos 0.1 · 0.5) / cos 0 = 0.01997 + 0.49750 = 0.51747
    assert gyro_yaw_rate(np.array([0.0, 0.2, 0.5]), 0.0, 0.0) == pytest.approx(0.5)
    assert gyro_yaw_rate(np.array([0.0, 0.2, 0.5]), 0.1, 0.0) == pytest.approx(0.517469, abs=1e-6)
    # l = 4, r = 6, B = 2, pitch 0.3: speed 5 · cos 0.3 = 5 · 0.955336 = 4.776682; yaw rate 1 / cos 0.3 = 1.04675
    speed, rate = odometry_speed_yaw_rate(4.0, 6.0, 2.0, 0.0, 0.3)
    assert speed == pytest.approx(4.776682, abs=1e-6) and rate == pytest.approx(1.046752, abs=1e-6)
    hx, h = odometry_model(state(v=5.0, w=0.2, slip=0.03))
    assert hx.ravel() == pytest.approx([5.15, 0.2])  # belts 3 % faster than the ground
    assert h[0, 3] == pytest.approx(1.03) and h[0, 6] == pytest.approx(5.0) and h[1, 4] == 1.0


def test_gnss_model_with_lever_arm():
    # mast 1.6 m, pitch 0.2 rad nose down → leans 1.6 sin 0.2 = 0.317871 m forward; facing north (yaw π/2)
    lever = antenna_offset_world(0.0, 0.0, 0.2, np.array([0.0, 0.0, 1.6]))
    assert lever == pytest.approx([1.6 * math.sin(0.2), 0.0, 1.6 * math.cos(0.2)])
    hx, h = gnss_model(state(x=10.0, y=20.0, yaw=math.pi / 2), lever)
    assert hx.ravel() == pytest.approx([10.0, 20.0 + 0.317871], abs=1e-6)
    assert h[0, 2] == pytest.approx(-0.317871, abs=1e-6)  # ∂h_x/∂yaw = −sin(yaw)·w_x − cos(yaw)·w_y
    # roll 0.1 rad (right side down): an upright mast leans to −y body: Rx(0.1)·(0, 0, 1.6) = (0, −0.15973, …)
    assert antenna_offset_world(0.0, 0.1, 0.0, np.array([0.0, 0.0, 1.6]))[1] == pytest.approx(-1.6 * math.sin(0.1))


def test_gate_threshold_from_chi2(frame):
    # χ²(2) quantile at 0.999 is −2 ln(0.001) = 13.8155 (the 2-dof χ² is exponential)
    assert new_estimator(frame).gnss_gate == pytest.approx(-2 * math.log(0.001))
    assert new_estimator(frame, gate_probability=0.99).gnss_gate == pytest.approx(-2 * math.log(0.01))


def test_rejection_streak_needs_duration_and_consistency():
    streak = RejectionStreak(after_s=1.0, consistency=0.5)
    # consistent innovations (20 m east ± 0.1): nothing before 1 s, re-initialise at 1.0 s
    assert not any(streak.rejected(k * S // 10, np.array([20.0 + 0.1 * (k % 2), 0.0])) for k in range(10))
    assert streak.rejected(S, np.array([20.0, 0.0]))
    assert streak.duration_ns == 0  # cleared
    # scattered innovations (±5 m) never re-initialise however long they last
    scattered = RejectionStreak(after_s=1.0, consistency=0.5)
    assert not any(scattered.rejected(k * S // 10, np.array([5.0 * (-1) ** k, 0.0])) for k in range(50))
    # an acceptance ends a streak: 0.9 s of rejections, accept, then 0.5 s more is not 1 s
    s2 = RejectionStreak(after_s=1.0, consistency=0.5)
    for k in range(10):
        s2.rejected(k * S // 10, np.array([1.0, 1.0]))
    s2.accepted()
    assert not any(s2.rejected(S + k * S // 10, np.array([1.0, 1.0])) for k in range(6))


def test_config_errors_name_the_field():
    with pytest.raises(pydantic.ValidationError, match="gate_probability"):
        EstimatorConfig(gate_probability=1.0)
    with pytest.raises(pydantic.ValidationError, match="accepted_fix_types"):
        EstimatorConfig(accepted_fix_types=(4, 6))
    with pytest.raises(pydantic.ValidationError, match="gnss_antenna_body_m"):
        EstimatorConfig(gnss_antenna_body_m=(0.0, float("nan"), 1.6))
    with pytest.raises(pydantic.ValidationError, match="Extra inputs"):
        EstimatorConfig(gps_noise=1.0)
    # timeouts derive from the rate table: IMU 100 Hz → 3 × 10 ms, odometry 50 Hz → 3 × 20 ms
    assert EstimatorConfig().imu_timeout_s == pytest.approx(0.03)
    assert EstimatorConfig().odometry_timeout_s == pytest.approx(0.06)


def test_bad_gauge_is_an_error(frame):
    from vehicle.estimation import StateEstimator
    with pytest.raises(ValueError, match="track_gauge_m"):
        StateEstimator(EstimatorConfig(), frame, float("nan"))
