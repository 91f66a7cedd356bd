"""J_Γ against the timed reference at the same time steps (planning/costs/deviation_in_time.py): a candidate
that lags the reference pays for the distance it falls behind, one on it pays nothing."""

from __future__ import annotations

import numpy as np
import pytest

from planning.costs import CostConfig, CostInputError, evaluate_costs
from planning.costs.deviation_cost import gaussian_weights
from planning.costs.deviation_in_time import TimedReference, deviation_in_time, time_indices
from tests.costs.conftest import Batch, grid, plane_layers, stack

DT = 0.1
ROUTE = np.array([[-10.0, 0.0], [60.0, 0.0]])


def _constant(speed_mps: float, points: int = 61) -> Batch:
    """Straight along +x from the origin at t = 0 (point 0) at a constant speed."""
    t = np.arange(points) * DT
    full = np.ones((1, points))
    return Batch((speed_mps * t)[None], 0.0 * full, 0.0 * full, speed_mps * full, 0.0 * full)


def _reference(speed_mps: float, points: int = 61) -> TimedReference:
    t = np.arange(points) * DT
    return TimedReference.at_times(t, speed_mps * t, 0.0 * t, 0.0 * t, points, DT)


def test_the_times_are_equally_spaced_over_the_horizon():
    # 61 points (6 s at 0.1 s), N_p = 12: every 5th point, 0.5 s apart
    assert time_indices(61, 12).tolist() == list(range(0, 61, 5))


def test_on_the_reference_nothing_lagging_it_the_distance_behind():
    ref = _reference(4.0)
    same, slow, standing = (_constant(v) for v in (4.0, 2.0, 0.0))
    b = stack(same, slow, standing)
    j = deviation_in_time(b.x_m, b.y_m, b.theta_rad, ref)
    g = gaussian_weights(12)
    t = np.arange(13) * 0.5
    # j_n = w_d · |Δx(t_n)| (headings aligned): 0.8 · (4 − v) · t_n, Gaussian-weighted over N_p + 1 = 13
    assert j[0] == pytest.approx(0.0, abs=1e-12)
    assert j[1] == pytest.approx(0.8 * 2.0 * t @ g / 13)
    assert j[2] == pytest.approx(0.8 * 4.0 * t @ g / 13)  # standing pays twice what half speed pays
    assert j[2] == pytest.approx(2 * j[1])


def test_measured_along_the_route_speed_costs_nothing():
    # The arc-length form (eqs. 12–13 against the nearest route segment) sees three candidates on the route:
    # all J_Γ = 0. In time, against the 4 m/s reference, the slower ones pay.
    b = stack(*(_constant(v) for v in (4.0, 2.0, 0.0)))
    layers = plane_layers(grid())
    along = evaluate_costs(b, layers, ROUTE).raw[:, 2]
    in_time = evaluate_costs(b, layers, ROUTE, CostConfig(), _reference(4.0)).raw[:, 2]
    assert np.allclose(along, 0.0)
    assert in_time[0] == pytest.approx(0.0, abs=1e-12) and in_time[2] > in_time[1] > 0.0


def test_the_reference_holds_its_last_point_and_refuses_bad_input():
    t = np.array([0.0, 1.0])
    ref = TimedReference.at_times(t, np.array([0.0, 2.0]), np.zeros(2), np.zeros(2), 21, DT)
    assert ref.x_m[10] == pytest.approx(2.0) and ref.x_m[-1] == pytest.approx(2.0)  # 1 s → 2 m, held to 2 s
    with pytest.raises(CostInputError, match="non-finite"):
        TimedReference.at_times(t, np.array([0.0, np.nan]), np.zeros(2), np.zeros(2), 21, DT)
    with pytest.raises(CostInputError, match="one length"):
        TimedReference.at_times(t, np.zeros(3), np.zeros(2), np.zeros(2), 21, DT)
    b = _constant(4.0)
    with pytest.raises(CostInputError, match="21 points"):
        evaluate_costs(b, plane_layers(grid()), ROUTE, CostConfig(), ref)
