import math

import pytest

from sim_bridge.world.track_drive import TrackDrive


def test_acceleration_limit_without_lag():
    d = TrackDrive(max_speed_mps=8.0, max_accel_mps2=1.5, lag_s=0.0)
    for _ in range(100):  # 100 × 10 ms = 1 s at 1.5 m/s² -> 1.5 m/s
        d.step(5.0, -5.0, 0.01)
    assert d.left_mps == pytest.approx(1.5) and d.right_mps == pytest.approx(-1.5)


def test_first_order_lag_reaches_63_percent_after_one_time_constant():
    d = TrackDrive(max_speed_mps=8.0, max_accel_mps2=1000.0, lag_s=0.2)
    for _ in range(20):  # 20 × 10 ms = 0.2 s = one time constant
        d.step(2.0, 2.0, 0.01)
    assert d.left_mps == pytest.approx(2.0 * (1 - math.exp(-1.0)), rel=1e-9)  # 1.264 m/s


def test_saturates_at_top_speed_and_treats_nan_as_zero():
    d = TrackDrive(max_speed_mps=3.0, max_accel_mps2=1000.0, lag_s=0.0)
    d.step(10.0, 10.0, 0.01)
    assert d.left_mps == 3.0
    d.step(float("nan"), float("inf"), 0.01)
    assert d.left_mps == 0.0 and d.right_mps == 0.0
