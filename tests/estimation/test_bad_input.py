"""Bad samples are counted and never used; the state stays finite whatever arrives."""

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.estimation.conftest import new_estimator
from tests.estimation.synthetic_drive import position_errors
from vehicle.estimation import AttitudeSample, EstimatorInputs, GnssFix, ImuSample, TrackSpeeds

NAN, INF = float("nan"), float("inf")


def corrupt(cycles, k, **fields):
    """Replace fields of cycle k's inputs (a new frozen EstimatorInputs)."""
    now, inputs = cycles[k]
    values = dict(imu=inputs.imu, attitude=inputs.attitude, odometry=inputs.odometry, gnss=inputs.gnss)
    values.update(fields)
    cycles[k] = (now, EstimatorInputs(**values))


def test_nan_inf_and_absurd_samples_are_counted_and_ignored(frame, truth, nominal):
    reference, clean = nominal
    cycles = list(clean)
    t = lambda k: k * 10_000_000
    bad = [
        (1000, dict(imu=[ImuSample(t(1000), np.array([NAN, 0.0, 0.0]), np.zeros(3))])),
        (1001, dict(imu=[ImuSample(t(1001), np.array([0.0, 0.0, 50.0]), np.zeros(3))])),  # > 10 rad/s
        (1003, dict(imu=[ImuSample(t(1003), np.zeros(3), np.array([0.0, INF, 9.81]))])),
        (1004, dict(imu=[ImuSample(t(1004), np.zeros(2), np.zeros(3))])),  # wrong shape
        (1010, dict(attitude=AttitudeSample(t(1010), 0.0, NAN, 0.3))),
        (1012, dict(attitude=AttitudeSample(t(1012), 2.0, 0.0, 0.3))),  # roll 2 rad > max_tilt 1.2
        (1014, dict(odometry=TrackSpeeds(t(1014), INF, 5.0))),
        (1016, dict(odometry=TrackSpeeds(t(1016), 100.0, 5.0))),  # > 15 m/s
        (1021, dict(gnss=GnssFix(t(1020), NAN, 94.6, 1200.0, 0.02, 4, 14, 0.8))),
        (1031, dict(gnss=GnssFix(t(1030), 40.05, 94.6, 1200.0, -1.0, 4, 14, 0.8))),  # negative std
        (1041, dict(gnss=GnssFix(t(1040), 45.0, 94.6, 1200.0, 0.02, 4, 14, 0.8))),  # 550 km away
        (1051, dict(gnss=GnssFix(t(1050), 40.05, 94.6, 1200.0, 0.02, 11, 14, 0.8))),  # no such fix type
        (1060, dict(imu=[ImuSample(1.5, np.zeros(3), np.zeros(3))])),  # float stamp
    ]
    for k, fields in bad:
        corrupt(cycles, k, **fields)
    est = new_estimator(frame)
    outputs = [est.step(inputs, now) for now, inputs in cycles]
    last = outputs[-1]
    assert last.inputs_rejected == len(bad) == 13
    # the four GNSS epochs replaced by bad ones are lost: 600 − 4 accepted, none gated
    assert last.gnss_accepted == 596 and last.gnss_rejected == 0
    assert last.last_rejection == "imu stamp_ns 1.5 is not an integer"
    # initialised by the first fix, delivered in cycle 1; from then on every number is finite
    assert not outputs[0].initialised and all(o.initialised for o in outputs[1:])
    assert all(np.all(np.isfinite([o.x_m, o.y_m, o.yaw_rad, o.speed_mps])) and np.all(np.isfinite(o.covariance))
               for o in outputs[1:])
    e = position_errors(outputs, truth)
    assert e[990:1200].max() < 0.1  # the bad samples changed nothing that matters
    assert np.max(np.abs(np.array([o.x_m for o in outputs[1100:]]) - [o.x_m for o in reference[1100:]])) < 0.05


def test_rejection_reasons_name_the_field(frame):
    est = new_estimator(frame)
    est.step(EstimatorInputs(odometry=TrackSpeeds(0, NAN, 1.0)), 0)
    assert est.step(EstimatorInputs(), 0).last_rejection == "odometry left_mps nan is not a finite number"
    est.step(EstimatorInputs(gnss=GnssFix(0, 40.0, 94.6, 0.0, 0.0, 4, 10, 1.0)), 0)
    assert est.step(EstimatorInputs(), 0).last_rejection == "gnss horizontal_std_m 0.0 is not in (0, 1000)"


def test_stale_and_future_samples_are_rejected(frame, nominal):
    _, cycles = nominal
    est = new_estimator(frame)
    for now, inputs in cycles[:200]:
        est.step(inputs, now)
    now = cycles[200][0]  # 2.00 s
    # 0.3 s older than the filter time (> max_sample_lag_s = 0.25 s), and 0.1 s after now (> max_future_s)
    late = ImuSample(now - 300_000_000, np.zeros(3), np.array([0.0, 0.0, 9.81]))
    early = ImuSample(now + 100_000_000, np.zeros(3), np.array([0.0, 0.0, 9.81]))
    before = est.step(EstimatorInputs(), now).inputs_rejected
    out = est.step(EstimatorInputs(imu=[late, early]), now)
    assert out.inputs_rejected == before + 2
    # a sample one cycle late (10 ms, within the lag) is used: the GNSS of the drive is always one cycle late
    assert out.gnss_accepted == 20  # fixes 0.0 … 1.9 s


_odd = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6), st.none(),
                 st.text(max_size=3))


@settings(derandomize=True, max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(["imu", "attitude", "odometry", "gnss"]), st.lists(_odd, min_size=8,
                                                                                          max_size=8)),
                min_size=1, max_size=6))
def test_garbage_never_crashes_and_never_makes_the_state_non_finite(frame, garbage):
    est = new_estimator(frame)
    ok = EstimatorInputs(imu=[ImuSample(0, np.zeros(3), np.array([0.0, 0.0, 9.81]))],
                         attitude=AttitudeSample(0, 0.0, 0.0, 0.0), odometry=TrackSpeeds(0, 1.0, 1.0),
                         gnss=GnssFix(0, 40.05, 94.6, 1200.0, 0.02, 4, 14, 0.8))
    est.step(ok, 0)
    for kind, v in garbage:
        sample = {"imu": lambda: EstimatorInputs(imu=[ImuSample(v[0], v[1:4], v[4:7])]),
                  "attitude": lambda: EstimatorInputs(attitude=AttitudeSample(v[0], v[1], v[2], v[3])),
                  "odometry": lambda: EstimatorInputs(odometry=TrackSpeeds(v[0], v[1], v[2])),
                  "gnss": lambda: EstimatorInputs(gnss=GnssFix(*v))}[kind]()
        out = est.step(sample, 10_000_000)
        assert out.initialised
        assert all(math.isfinite(x) for x in (out.x_m, out.y_m, out.yaw_rad, out.speed_mps, out.yaw_rate_radps))
        assert np.all(np.isfinite(out.covariance))
