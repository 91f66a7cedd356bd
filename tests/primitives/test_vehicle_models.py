"""The two generation models (vehicle_models.py): equations and derived track/steering quantities by hand."""

import math

import numpy as np
import pytest

from lab.primitive_build.vehicle_models import make_model
from planning.primitives.config import PrimitiveConfig

CFG = PrimitiveConfig()  # gauge B = 2.0 m, slip 0.1, wheelbase 2.8 m, δ_max 0.6 rad


def _path(model, x, u) -> dict[str, float]:
    g = np.asarray(model.path(x, u)).ravel()
    return dict(zip(model.path_names, g))


def test_tracked_ode_is_unicycle_with_curvature_state():
    m = make_model("tracked", CFG)
    # x = [0, 0, π/2, v=2, κ=0.1], u = [a=0.5, σ=0.01]: ẋ = [2 cos π/2, 2 sin π/2, 2·0.1, 0.5, 0.01]
    xdot = np.asarray(m.ode([0.0, 0.0, math.pi / 2, 2.0, 0.1], [0.5, 0.01])).ravel()
    np.testing.assert_allclose(xdot, [0.0, 2.0, 0.2, 0.5, 0.01], atol=1e-12)


def test_tracked_track_speeds_include_slip():
    m = make_model("tracked", CFG)
    g = _path(m, [0, 0, 0, 4.0, 0.1], [0.0, 0.0])
    # B' = B / (2 (1 − s)) = 2 / 1.8 = 1.1111; v_r,l = 4 (1 ± 0.1 · 1.1111) = 4.4444, 3.5556
    assert g["track_speed_right_mps"] == pytest.approx(4.0 * (1 + 0.1 / 0.9))
    assert g["track_speed_left_mps"] == pytest.approx(4.0 * (1 - 0.1 / 0.9))
    # the slip relation holds: ω = (v_r − v_l)/B · (1 − s) = 0.8889 / 2 · 0.9 = 0.4 = v κ
    assert (g["track_speed_right_mps"] - g["track_speed_left_mps"]) / 2.0 * 0.9 == pytest.approx(4.0 * 0.1)
    assert g["lateral_accel_mps2"] == pytest.approx(1.6)  # v²κ = 16 · 0.1


def test_tracked_track_accelerations():
    m = make_model("tracked", CFG)
    q = np.asarray(m.accelerations([0, 0, 0, 2.0, 0.1], [1.0, 0.05])).ravel()
    # a ± B'(aκ + vσ) = 1 ± 1.1111 · (0.1 + 0.1) = 1 ± 0.2222
    np.testing.assert_allclose(q, [1 - 0.2 / 0.9, 1 + 0.2 / 0.9], rtol=1e-12)


def test_wheeled_bicycle_and_curvature_conversion():
    m = make_model("wheeled", CFG)
    delta = 0.3
    xdot = np.asarray(m.ode([0, 0, 0, 3.0, delta], [0.0, 0.2])).ravel()
    assert xdot[2] == pytest.approx(3.0 * math.tan(0.3) / 2.8)  # θ̇ = v tan δ / L = 0.3309
    lib = np.asarray(m.to_library([1, 2, 0.5, 3.0, delta])).ravel()
    assert lib[4] == pytest.approx(math.tan(0.3) / 2.8)  # κ = tan δ / L = 0.1103
    back = np.asarray(m.from_library(lib)).ravel()
    assert back[4] == pytest.approx(delta)  # δ = atan(L κ)
    g = _path(m, [0, 0, 0, 3.0, delta], [0.0, 0.2])
    assert g["lateral_accel_mps2"] == pytest.approx(9.0 * math.tan(0.3) / 2.8)  # v² κ = 0.9928
    assert g["steering_rate_radps"] == pytest.approx(0.2)


def test_bounds_come_from_the_vehicle_limits():
    m = make_model("tracked", CFG)
    lim = dict(zip(m.path_names, m.path_ub))
    assert lim["speed_mps"] == pytest.approx(30 / 3.6)  # VehicleLimits.max_speed_mps
    assert lim["track_accel_left_mps2"] == pytest.approx(1.5)  # max_accel_mps2
    assert lim["track_speed_difference_mps"] == pytest.approx(4.0)
    assert m.max_jerk_mps3 == pytest.approx(5.0)
    assert make_model("wheeled", CFG).path_lb[0] == 0.0  # no reversing


def test_worst_path_excess_names_the_broken_bound():
    m = make_model("tracked", CFG)
    g = np.asarray(m.path([0, 0, 0, 5.0, 0.15], [0.0, 0.0])).ravel()
    name, value, bound, excess = m.worst_path_excess(g)
    # v²κ = 25 · 0.15 = 3.75 > 3.0: excess (3.75 − 3) / 3 = 0.25
    assert (name, value, bound) == ("lateral_accel_mps2", pytest.approx(3.75), 3.0)
    assert excess == pytest.approx(0.25)


def test_unknown_vehicle_is_named():
    with pytest.raises(ValueError, match="unknown vehicle 'hover'"):
        make_model("hover", CFG)
