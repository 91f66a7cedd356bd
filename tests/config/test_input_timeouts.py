"""[safety] input_timeout_periods: one key for every staleness limit of the controller's inputs."""

import pytest

from foundation.config import ConfigError, parse_config
from vehicle.runtime.runtime_config import RouteConfig, RuntimeConfig, SafetyConfig

ROUTE = {"route": {"file": "route.gpx"}}


def _timeouts(cfg: RuntimeConfig) -> tuple[float, float, float]:
    e = cfg.estimator
    return e.imu_timeout_s, e.attitude_timeout_s, e.odometry_timeout_s


def test_the_default_is_three_periods_of_each_sensor():
    cfg = parse_config(ROUTE, RuntimeConfig)
    assert cfg.safety.input_timeout_periods == 3
    assert _timeouts(cfg) == pytest.approx((0.03, 0.06, 0.06))  # 3 × 10 ms IMU, 3 × 20 ms attitude and odometry


def test_ten_periods_move_the_estimator_timeouts_the_file_leaves_out():
    cfg = parse_config({**ROUTE, "safety": {"input_timeout_periods": 10}, "estimator": {"imu_timeout_s": 0.05}},
                       RuntimeConfig)
    # imu given (0.05 s) stays; attitude and odometry: 10 × 20 ms = 0.2 s
    assert _timeouts(cfg) == pytest.approx((0.05, 0.2, 0.2))


def test_the_same_from_model_objects():
    cfg = RuntimeConfig(route=RouteConfig(file="route.gpx"), safety=SafetyConfig(input_timeout_periods=5))
    assert _timeouts(cfg) == pytest.approx((0.05, 0.1, 0.1))  # 5 × 10 ms, 5 × 20 ms


@pytest.mark.parametrize("bad", [0, 21, "ten", True])
def test_a_bad_value_names_the_key(bad):
    with pytest.raises(ConfigError) as err:
        parse_config({**ROUTE, "safety": {"input_timeout_periods": bad}}, RuntimeConfig)
    assert "safety.input_timeout_periods" in str(err.value)
