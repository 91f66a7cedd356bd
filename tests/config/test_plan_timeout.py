"""[safety] plan_timeout_periods: how old the newest plan may be, for the gate and the tracker alike."""

import pytest

from foundation.config import ConfigError, parse_config
from vehicle.control.tracker_config import TrackerConfig
from vehicle.runtime.runtime_config import RouteConfig, RuntimeConfig, SafetyConfig, plan_timeout_ns

ROUTE = {"route": {"file": "route.gpx"}}


def test_the_default_is_three_planner_periods():
    cfg = parse_config(ROUTE, RuntimeConfig)
    assert cfg.safety.plan_timeout_periods == 3
    assert plan_timeout_ns(3) == 300_000_000  # 3 × 100 ms (10 Hz)
    assert cfg.tracker.max_plan_age_s == pytest.approx(0.3)


def test_ten_periods_move_the_tracker_plan_age_the_file_leaves_out():
    cfg = parse_config({**ROUTE, "safety": {"plan_timeout_periods": 10}}, RuntimeConfig)
    assert cfg.tracker.max_plan_age_s == pytest.approx(1.0)  # 10 × 100 ms
    given = parse_config({**ROUTE, "safety": {"plan_timeout_periods": 10}, "tracker": {"max_plan_age_s": 0.5}},
                         RuntimeConfig)
    assert given.tracker.max_plan_age_s == pytest.approx(0.5)  # the file's own value stays


def test_the_same_from_model_objects():
    cfg = RuntimeConfig(route=RouteConfig(file="route.gpx"), safety=SafetyConfig(plan_timeout_periods=5))
    assert cfg.tracker.max_plan_age_s == pytest.approx(0.5)  # 5 × 100 ms
    kept = RuntimeConfig(route=RouteConfig(file="route.gpx"), safety=SafetyConfig(plan_timeout_periods=5),
                         tracker=TrackerConfig(max_plan_age_s=0.4))
    assert kept.tracker.max_plan_age_s == pytest.approx(0.4)


@pytest.mark.parametrize("bad", [0, 21, "ten", True])
def test_a_bad_value_names_the_key(bad):
    with pytest.raises(ConfigError) as err:
        parse_config({**ROUTE, "safety": {"plan_timeout_periods": bad}}, RuntimeConfig)
    assert "safety.plan_timeout_periods" in str(err.value)
