"""The estimator's new inputs on their own: a GNSS heading sample, the course over ground of a reversing
vehicle, the sensors a vehicle is configured with, and bad headings counted, not used."""

import math

import numpy as np
import pytest

from tests.estimation.synthetic_drive import GAUGE_M
from vehicle.estimation import EstimatorConfig, EstimatorInputs, GnssFix, HeadingSample, StateEstimator, TrackSpeeds

MS = 1_000_000


def fix(frame, stamp_ns, x_m, y_m, ve=math.nan, vn=math.nan):
    lat, lon = frame.to_latlon(x_m, y_m)
    return GnssFix(stamp_ns, float(lat), float(lon), 1200.0, 0.02, 4, 14, 0.8, ve, vn)


def estimator(frame, **cfg):
    return StateEstimator(EstimatorConfig(**cfg), frame, GAUGE_M)


def test_heading_sample_initialises_and_then_is_gated(frame):
    est = estimator(frame, expected_sensors=("gnss_heading",))
    out = est.step(EstimatorInputs(heading=HeadingSample(0, 1.0, 0.01), gnss=fix(frame, 0, 5.0, 6.0)), 0)
    assert out.initialised and out.initialised_from == "gnss_heading" and out.yaw_rad == pytest.approx(1.0)
    assert out.covariance[2, 2] == pytest.approx(0.01 ** 2)
    # no tilt known: the mast stands straight, the reference point is right below the antenna
    assert (out.x_m, out.y_m) == pytest.approx((5.0, 6.0), abs=1e-6)
    assert out.healthy and out.stale_sensors == ()
    # 0.5 rad off: NIS = 0.5² / (0.01² + 0.01²) = 1250 > chi2.ppf(0.999, 1) = 10.8, rejected
    out = est.step(EstimatorInputs(heading=HeadingSample(10 * MS, 1.5, 0.01)), 10 * MS)
    assert out.heading_rejected == 1 and out.yaw_rad == pytest.approx(1.0, abs=1e-3)
    # 400 ms later the heading is stale (timeout 3 GNSS periods = 300 ms)
    assert est.step(EstimatorInputs(), 400 * MS).stale_sensors == ("gnss_heading",)


def test_course_over_ground_of_a_reversing_vehicle_points_behind(frame):
    est = estimator(frame)
    # moving west at 2 m/s (course π) while the tracks run backwards at −2 m/s: the vehicle faces east (yaw 0)
    out = est.step(EstimatorInputs(odometry=TrackSpeeds(0, -2.0, -2.0), gnss=fix(frame, 0, 0.0, 0.0, -2.0, 0.0)), 0)
    assert out.initialised_from == "course_over_ground"
    assert out.yaw_rad == pytest.approx(0.0, abs=1e-9) and out.speed_mps == pytest.approx(-2.0)
    assert out.covariance[2, 2] == pytest.approx(math.atan2(0.3, 2.0) ** 2)  # gnss_velocity_std_mps / speed


def test_below_the_speed_threshold_it_waits(frame):
    est = estimator(frame)
    out = est.step(EstimatorInputs(gnss=fix(frame, 0, 0.0, 0.0, 0.6, 0.6)), 0)  # |v| = 0.85 m/s < 1.0 m/s
    assert not out.initialised
    assert out.waiting_for == ("waiting for: heading (INS attitude, HDT/THS, or course over ground above 1.0 m/s; "
                               "ground speed 0.85 m/s)")


def test_too_few_satellites_named(frame):
    est = estimator(frame)
    lat, lon = frame.to_latlon(0.0, 0.0)
    out = est.step(EstimatorInputs(gnss=GnssFix(0, float(lat), float(lon), 0.0, 2.0, 1, 3, 1.5)), 0)
    assert out.waiting_for.startswith("waiting for: GNSS fix with ≥ 4 satellites (last epoch: fix type 1, "
                                      "3 satellites); heading (")


@pytest.mark.parametrize("sample, reason", [
    (HeadingSample(0, math.nan, 0.01), "gnss heading yaw_rad nan"),
    (HeadingSample(0, 1.0, 0.0), "gnss heading std_rad 0.0"),
    (HeadingSample(0.5, 1.0, 0.01), "gnss heading stamp_ns 0.5"),
])
def test_bad_heading_rejected_and_named(frame, sample, reason):
    out = estimator(frame).step(EstimatorInputs(heading=sample, gnss=fix(frame, 0, 1.0, 1.0)), 0)
    assert not out.initialised and out.inputs_rejected == 1 and out.last_rejection.startswith(reason)


def test_stale_sensors_only_of_the_expected(frame):
    out = estimator(frame, expected_sensors=("imu",)).step(EstimatorInputs(), 0)
    assert out.stale_sensors == ("imu",)
    assert estimator(frame).step(EstimatorInputs(), 0).stale_sensors == ("imu", "attitude", "odometry")


def test_config_rejects_repeats():
    with pytest.raises(ValueError, match="twice"):
        EstimatorConfig(expected_sensors=("imu", "imu"))
    with pytest.raises(ValueError):
        EstimatorConfig(initial_heading_sources=())
    assert np.isfinite(EstimatorConfig().cog_min_speed_mps)
