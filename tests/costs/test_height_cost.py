"""J_h (eqs. 9–10): a plane's slope along the path, magnitudes, ends, standstill."""

import numpy as np
import pytest

from planning.costs.height_cost import height_cost, point_slopes
from planning.costs.map_sampling import BilinearSampler
from tests.costs.conftest import grid, plane_layers, straight

G = grid()


def _jh(layers, batch):
    h = BilinearSampler(G, batch.x_m, batch.y_m).sample(layers.elevation_m)
    return height_cost(h, batch.x_m, batch.y_m)[0]


def test_a_plane_of_known_slope_gives_that_slope():
    layers = plane_layers(G, a=2.0, bx=0.1)  # rises 0.1 m per m along x
    assert _jh(layers, straight(0.0)) == pytest.approx(0.1, abs=1e-9)  # driving up the slope: 0.1
    assert _jh(layers, straight(np.pi, start=(40.0, 0.0))) == pytest.approx(0.1, abs=1e-9)  # down it: |−0.1| = 0.1
    assert _jh(layers, straight(np.pi / 2, start=(5.0, -10.0))) == pytest.approx(0.0, abs=1e-9)  # along a contour
    # at 60° to the fall line: 0.1 · cos 60° = 0.05
    assert _jh(layers, straight(np.pi / 3, speed_mps=3.0)) == pytest.approx(0.05, abs=1e-9)


def test_magnitudes_do_not_cancel_over_a_hill():
    # heights 0, 1, 2, 1, 0 at x = 0 … 4 (1 m apart): ends one-sided |1/1| = 1 and |−1/1| = 1;
    # inside (2−0)/2 = 1, (1−1)/2 = 0, (0−2)/2 = −1 -> |·|: 1, 0, 1.  Mean (1 + 1 + 0 + 1 + 1)/5 = 0.8
    # (the signed mean would be (1 + 1 + 0 − 1 − 1)/5 = 0)
    x = np.arange(5.0)[None]
    h = np.array([[0.0, 1.0, 2.0, 1.0, 0.0]])
    np.testing.assert_allclose(point_slopes(h, x, 0 * x), [[1.0, 1.0, 0.0, 1.0, 1.0]])
    assert height_cost(h, x, 0 * x)[0] == pytest.approx(0.8)


def test_standing_still_climbs_nothing():
    layers = plane_layers(G, bx=0.3)
    still = straight(0.0, speed_mps=0.0)
    assert _jh(layers, still) == 0.0  # every chord is 0 < 1 mm: C_h = 0, not 0/0
    # stopping half way: the moving half has slope 0.3, the standing half 0 (chords 0) -> between
    x = np.concatenate([np.linspace(0.5, 15.0, 30), np.full(30, 15.0)])[None]
    h = 0.3 * x
    j = height_cost(h, x, 0 * x)[0]
    # points 0 … 29 move: slope 0.3 (point 29's chord x[30] − x[28] = 15 − 14.5 = 0.5 m, Δh 0.15);
    # points 30 … 59 stand: chord x[k+1] − x[k−1] = 0 -> 0.  J_h = 30 · 0.3 / 60 = 0.15
    assert j == pytest.approx(30 * 0.3 / 60)
