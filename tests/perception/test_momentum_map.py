"""M_u (eqs. 6–7): sign, zero crossing at the distance covered in the horizon, standstill."""

import numpy as np
import pytest

from perception.map_config import MomentumConfig
from perception.momentum_map import momentum_map

CFG = MomentumConfig()  # ζ = 42, horizon 6 s


def _at(points, v):
    p = np.array(points, float)
    return momentum_map((p[:, 0], p[:, 1]), v, CFG)


def test_values_ahead_behind_and_abeam():
    # v = (6, 0) m/s. Positions in horizon-seconds: p' = p / 6 s.
    # (18, 0): p' = (3, 0): 42 · (3·6) · (1/3 − 1/6) = 42 · 18 · 1/6 = 126
    # (−6, 0): p' = (−1, 0): 42 · (−6) · (1 − 1/6) = −210
    # (0, 12): perpendicular to v: 0
    np.testing.assert_allclose(_at([(18, 0), (-6, 0), (0, 12)], (6.0, 0.0)), [126.0, -210.0, 0.0], atol=1e-9)


def test_zero_crossing_at_the_distance_covered_in_the_horizon():
    # |v| = 5 m/s along 30°: zero at |p| = 5 · 6 = 30 m along v, positive inside, negative beyond.
    d = np.array([np.cos(np.pi / 6), np.sin(np.pi / 6)])
    m = _at([29.0 * d, 30.0 * d, 31.0 * d], 5.0 * d)
    assert m[0] > 0 and m[1] == pytest.approx(0.0, abs=1e-9) and m[2] < 0


def test_higher_speed_higher_momentum_and_the_origin():
    p = [(10.0, 0.0)]
    assert _at(p, (8.0, 0.0))[0] > _at(p, (4.0, 0.0))[0] > 0
    assert _at([(0.0, 0.0)], (8.0, 0.0))[0] == pytest.approx(42 * 8.0)  # limit along the motion: ζ|v|


def test_standstill_is_finite_and_equals_the_minimum_speed_ahead():
    x, y = np.meshgrid(np.linspace(-10, 50, 7), np.linspace(-30, 30, 7))
    still = momentum_map((x, y), (0.0, 0.0), CFG)
    assert np.all(np.isfinite(still))
    np.testing.assert_allclose(still, momentum_map((x, y), (CFG.min_speed_mps, 0.0), CFG))
