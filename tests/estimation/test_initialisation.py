"""Before the first good fix with an attitude nothing is reported as usable; the first one sets the state."""

import math

import numpy as np
import pytest

from tests.estimation.conftest import new_estimator
from vehicle.estimation import AttitudeSample, EstimatorInputs, GnssFix, ImuSample, TrackSpeeds

MS = 1_000_000


def fix_at(frame, stamp_ns, x_m, y_m, std_m=0.02, fix_type=4, satellites=14):
    lat, lon = frame.to_latlon(x_m, y_m)
    return GnssFix(stamp_ns, float(lat), float(lon), 1200.0, std_m, fix_type, satellites, 0.8)


def imu(stamp_ns):
    return ImuSample(stamp_ns, np.zeros(3), np.array([0.0, 0.0, 9.81]))


def test_nothing_yet_is_not_initialised_nor_healthy(frame):
    out = new_estimator(frame).step(EstimatorInputs(imu=[imu(0)]), 0)
    assert not out.initialised and not out.healthy and not out.degraded
    assert np.all(np.isnan(out.covariance)) and out.position_std_m == math.inf
    assert out.stale_sensors == ("attitude", "odometry")  # the IMU sample is fresh, the others never came


def test_fix_without_attitude_waits(frame):
    est = new_estimator(frame)
    assert not est.step(EstimatorInputs(gnss=fix_at(frame, 0, 10.0, 20.0)), 0).initialised
    # an attitude older than max_sample_lag_s (0.25 s) than the fix does not pair with it either
    est.step(EstimatorInputs(attitude=AttitudeSample(10 * MS, 0.0, 0.0, 0.0)), 10 * MS)
    assert not est.step(EstimatorInputs(gnss=fix_at(frame, 300 * MS, 10.0, 20.0)), 300 * MS).initialised
    # a fresh attitude, then the next fix initialises
    est.step(EstimatorInputs(attitude=AttitudeSample(320 * MS, 0.0, 0.0, 0.0)), 320 * MS)
    out = est.step(EstimatorInputs(gnss=fix_at(frame, 400 * MS, 10.0, 20.0)), 400 * MS)
    assert out.initialised and out.gnss_accepted == 1


@pytest.mark.parametrize("fix_type, satellites", [(0, 14), (6, 14), (4, 3)])
def test_no_fix_dead_reckoning_or_too_few_satellites_do_not_initialise(frame, fix_type, satellites):
    est = new_estimator(frame)
    out = est.step(EstimatorInputs(attitude=AttitudeSample(0, 0.0, 0.0, 0.0),
                                   gnss=fix_at(frame, 0, 1.0, 2.0, fix_type=fix_type, satellites=satellites)), 0)
    assert not out.initialised and out.gnss_no_fix == 1 and out.inputs_rejected == 0


def test_first_fix_sets_position_minus_the_tilted_lever_arm(frame):
    est = new_estimator(frame)
    # facing north (yaw π/2), nose down 0.2 rad: the 1.6 m mast leans forward by 1.6·sin 0.2 = 0.31787 m,
    # i.e. north: the reference point is 0.31787 m south of the antenna
    out = est.step(EstimatorInputs(attitude=AttitudeSample(0, 0.0, 0.2, math.pi / 2),
                                   odometry=TrackSpeeds(0, 1.9, 2.1),
                                   gnss=fix_at(frame, 0, 100.0, 50.0, std_m=0.05)), 0)
    assert out.initialised
    assert out.x_m == pytest.approx(100.0, abs=1e-6)
    assert out.y_m == pytest.approx(50.0 - 1.6 * math.sin(0.2), abs=1e-6)  # 49.68213
    assert out.yaw_rad == pytest.approx(math.pi / 2)
    assert out.speed_mps == pytest.approx(2.0 * math.cos(0.2))  # (1.9 + 2.1)/2 · cos 0.2 = 1.96013
    assert out.yaw_rate_radps == pytest.approx(0.2 / 2.0 / math.cos(0.2))  # (2.1 − 1.9)/B · cos 0 / cos 0.2
    assert out.position_std_m == pytest.approx(0.05)  # the fix's std
    assert not out.healthy and out.stale_sensors == ("imu",)  # no IMU yet


def test_healthy_once_every_sensor_is_fresh_and_reset_forgets(frame):
    est = new_estimator(frame)
    inputs = EstimatorInputs(imu=[imu(0)], attitude=AttitudeSample(0, 0.0, 0.0, 0.0),
                             odometry=TrackSpeeds(0, 0.0, 0.0), gnss=fix_at(frame, 0, 3.0, 4.0))
    out = est.step(inputs, 0)
    assert out.initialised and out.healthy and out.stale_sensors == ()
    # 40 ms later without any sample: the IMU (timeout 3 × 10 ms = 30 ms) is stale, the others (60 ms) not
    out = est.step(EstimatorInputs(), 40 * MS)
    assert not out.healthy and out.stale_sensors == ("imu",)
    est.reset()
    out = est.step(EstimatorInputs(), 50 * MS)
    assert not out.initialised and out.gnss_accepted == 0


def test_long_silence_drops_the_estimate(frame):
    est = new_estimator(frame)
    est.step(EstimatorInputs(attitude=AttitudeSample(0, 0.0, 0.0, 0.0), gnss=fix_at(frame, 0, 3.0, 4.0)), 0)
    assert est.step(EstimatorInputs(), 1_900 * MS).initialised  # 1.9 s of dead reckoning ≤ MAX_GAP_S = 2 s
    assert not est.step(EstimatorInputs(), 2_100 * MS).initialised  # 2.1 s: dropped, waits for a fix
