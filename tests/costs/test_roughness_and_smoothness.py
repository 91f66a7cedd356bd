"""J_r (eq. 11) and J_s (eq. 14) with hand-worked values."""

import numpy as np
import pytest

from planning.costs.map_sampling import BilinearSampler
from planning.costs.roughness_cost import roughness_cost
from planning.costs.smoothness_cost import smoothness_cost
from tests.costs.conftest import arc, grid, plane_layers, straight

G = grid()


def test_uniform_roughness_is_its_value():
    layers = plane_layers(G, roughness=0.004)
    b = arc(0.08)
    r = BilinearSampler(G, b.x_m, b.y_m).sample(layers.roughness_m2)
    assert roughness_cost(r)[0] == pytest.approx(0.004)  # mean of 60 × 0.004


def test_roughness_is_the_mean_over_the_points():
    # M_r = 0.01 for x ≥ 20 m (cell centres 20.25 …), 0 behind; a straight run at 5 m/s covers x = 0.5 … 30 m.
    g = G
    x, _ = g.centres_xy
    rough = np.where(x > 20.0, 0.01, 0.0)
    b = straight(0.0)
    r = BilinearSampler(g, b.x_m, b.y_m).sample(rough)
    # points at x = 0.5 k, k = 1 … 60. Bilinear between centres 19.75 (0) and 20.25 (0.01): x = 20.0 reads 0.005;
    # x = 20.5 … 30.0 (20 points) read 0.01.  J_r = (0.005 + 20 · 0.01)/60 = 0.205/60
    assert roughness_cost(r)[0] == pytest.approx(0.205 / 60)


def test_smoothness_of_an_arc_is_kappa_squared_times_length():
    b = arc(0.1, speed_mps=5.0)  # 60 points 0.5 m of arc apart: 59 steps
    # each step's chord: 2/κ · sin(κ · 0.5/2) = 20 · sin(0.025) = 0.49994792; Σ = 59 × that = 29.496927
    # J_s = κ² · Σ Δs = 0.01 × 29.496927 = 0.29496927
    assert smoothness_cost(b.curvature_per_m, b.x_m, b.y_m)[0] == pytest.approx(0.01 * 59 * 20 * np.sin(0.025))
    assert smoothness_cost(b.curvature_per_m, b.x_m, b.y_m)[0] == pytest.approx(0.29496927, rel=1e-7)
    s = straight(0.3)
    assert smoothness_cost(s.curvature_per_m, s.x_m, s.y_m)[0] == 0.0


def test_smoothness_is_the_trapezoid_rule():
    # κ = 0, 1, 0 at x = 0, 1, 3 (steps 1 m, 2 m): (0 + 1)/2 · 1 + (1 + 0)/2 · 2 = 0.5 + 1.0 = 1.5
    x = np.array([[0.0, 1.0, 3.0]])
    assert smoothness_cost(np.array([[0.0, 1.0, 0.0]]), x, 0 * x)[0] == pytest.approx(1.5)
