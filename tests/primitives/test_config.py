"""PrimitiveConfig validation: every bad value is refused with its name."""

import pydantic
import pytest

from planning.primitives.config import PrimitiveConfig


def test_defaults_meet_the_issue():
    c = PrimitiveConfig()
    assert len(c.speed_bins_mps) >= 9 and c.speed_bins_mps[-1] == pytest.approx(30 / 3.6)  # 0 … 30 km/h
    assert len(c.curvature_bins_per_m) == 5 and len(c.behaviours) >= 9
    assert c.intervals == 30  # 3 s / 0.1 s


@pytest.mark.parametrize("kwargs, match", [
    ({"speed_bins_mps": (0.0, 2.0, 1.0)}, "speed_bins_mps .* strictly increasing"),
    ({"speed_bins_mps": (1.0, 2.0)}, "must start at 0"),
    ({"curvature_bins_per_m": (-0.1, 0.1)}, "must contain 0"),
    ({"behaviours": ("keep", "keep")}, "repeat a name"),
    ({"behaviours": ("moonwalk",)}, "behaviours"),
    ({"duration_s": 3.05}, "whole number of sample_period_s"),
    ({"unknown_key": 1}, "unknown_key"),
])
def test_bad_values_are_named(kwargs, match):
    with pytest.raises(pydantic.ValidationError, match=match):
        PrimitiveConfig(**kwargs)


def test_vehicle_limits_cannot_exceed_the_absolute_caps():
    with pytest.raises(pydantic.ValidationError, match="max_accel_mps2"):
        PrimitiveConfig.model_validate({"tracked": {"limits": {"max_accel_mps2": 9.0}}})  # cap 4 m/s²
