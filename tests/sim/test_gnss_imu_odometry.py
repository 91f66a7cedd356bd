import numpy as np
import pytest

from foundation.geo.local_utm import LocalUtmFrame
from sim_bridge.sensors.gnss import FixQuality, Gnss
from sim_bridge.sensors.imu import Imu
from sim_bridge.sensors.track_odometry import TrackOdometer
from sim_bridge.sim_config import GnssConfig, ImuConfig, OdometryConfig

FRAME = LocalUtmFrame(40.05, 94.60)


def test_local_utm_frame_zone_and_round_trip():
    assert FRAME.zone == 46 and FRAME.northern  # floor((94.6 + 180) / 6) + 1 = 46
    lat, lon = FRAME.to_latlon(0.0, 0.0)
    assert (lat, lon) == pytest.approx((40.05, 94.60), abs=1e-9)
    lat, lon = FRAME.to_latlon(1000.0, 0.0)
    x, y = FRAME.from_latlon(lat, lon)
    assert (x, y) == pytest.approx((1000.0, 0.0), abs=1e-6)
    # 1 km north is ~ 1/111 deg of latitude
    assert FRAME.to_latlon(0.0, 1000.0)[0] - 40.05 == pytest.approx(1000 / 111_030, rel=5e-3)
    with pytest.raises(ValueError, match="latitude"):
        LocalUtmFrame(88.0, 0.0)


def test_gnss_noise_is_the_configured_sigma():
    gnss = Gnss(GnssConfig(horizontal_noise_std_m=0.5), FRAME, np.random.default_rng(1))
    truth = np.array([100.0, -50.0, 3.0])
    errs = []
    for k in range(2000):
        m = gnss.measure(truth, np.zeros(3), k, k * 0.1)
        x, y = FRAME.from_latlon(m.latitude_deg, m.longitude_deg)
        errs.append((x - truth[0], y - truth[1]))
    errs = np.array(errs)
    assert m.fix == FixQuality.GPS  # 0.5 m noise is no RTK fix
    assert np.std(errs, axis=0) == pytest.approx([0.5, 0.5], rel=0.06)  # σ over 2000 draws: ±~3 %
    assert np.abs(errs.mean(axis=0)).max() < 0.05


def test_gnss_outage_and_jump_are_injected():
    cfg = GnssConfig.model_validate({"horizontal_noise_std_m": 0.0, "vertical_noise_std_m": 0.0,
                                     "outages": [{"start_s": 1.0, "duration_s": 2.0}],
                                     "jumps": [{"start_s": 5.0, "duration_s": 0.5, "east_m": 20.0}]})
    gnss = Gnss(cfg, FRAME, np.random.default_rng(0))
    p = np.array([10.0, 20.0, 0.0])
    assert gnss.measure(p, np.zeros(3), 0, 0.5).fix == FixQuality.RTK_FIXED
    out = gnss.measure(p, np.zeros(3), 0, 2.9)
    assert out.fix == FixQuality.NO_FIX and np.isnan(out.latitude_deg) and out.satellites == 0
    assert gnss.measure(p, np.zeros(3), 0, 3.0).fix == FixQuality.RTK_FIXED  # [1, 3) s
    jumped = gnss.measure(p, np.zeros(3), 0, 5.2)
    x, y = FRAME.from_latlon(jumped.latitude_deg, jumped.longitude_deg)
    assert (x, y) == pytest.approx((30.0, 20.0), abs=1e-6)  # +20 m east, still reported as a fix
    assert jumped.fix == FixQuality.RTK_FIXED


def test_imu_at_rest_reads_gravity_up_and_its_bias():
    cfg = ImuConfig(gyro_noise_std_radps=0.0, accel_noise_std_mps2=0.0, gyro_bias_walk_radps_per_sqrt_s=0.0,
                    accel_bias_walk_mps2_per_sqrt_s=0.0)
    imu = Imu(cfg, np.random.default_rng(0), 0.01)
    for k in range(3):
        m = imu.measure(np.eye(3), np.zeros(3), np.zeros(3), k)
    np.testing.assert_allclose(m.linear_acceleration_mps2, [0, 0, 9.81] + imu.accel_bias, atol=1e-12)
    np.testing.assert_allclose(m.angular_velocity_radps, imu.gyro_bias, atol=1e-12)


def test_imu_body_frame_rotation_and_acceleration():
    cfg = ImuConfig(gyro_noise_std_radps=0.0, accel_noise_std_mps2=0.0, gyro_bias_std_radps=0.0,
                    accel_bias_std_mps2=0.0, gyro_bias_walk_radps_per_sqrt_s=0.0, accel_bias_walk_mps2_per_sqrt_s=0.0)
    imu = Imu(cfg, np.random.default_rng(0), 0.01)
    yaw90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # body x points world +y
    imu.measure(yaw90, np.array([0.0, 1.0, 0.0]), np.zeros(3), 0)
    m = imu.measure(yaw90, np.array([0.0, 1.02, 0.0]), np.array([0.0, 0.0, 0.5]), 1)
    # +0.02 m/s in 0.01 s along world y = +2 m/s² along body x; yaw rate 0.5 rad/s about z
    np.testing.assert_allclose(m.linear_acceleration_mps2, [2.0, 0.0, 9.81], atol=1e-9)
    np.testing.assert_allclose(m.angular_velocity_radps, [0.0, 0.0, 0.5], atol=1e-12)


def test_odometry_noise():
    odo = TrackOdometer(OdometryConfig(speed_noise_std_mps=0.1), np.random.default_rng(0))
    left = np.array([odo.measure(2.0, -1.0, k).left_mps for k in range(2000)])
    assert left.mean() == pytest.approx(2.0, abs=0.01) and left.std() == pytest.approx(0.1, rel=0.06)
