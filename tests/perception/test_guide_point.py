"""The guide point: where the route leaves the map, after the route's point nearest the ego."""

import numpy as np
import pytest

from perception.grid_geometry import GridGeometry
from perception.guide_point import guide_point
from perception.map_config import GridConfig

G = GridGeometry.from_config(GridConfig())  # x ∈ [−10, 54), y ∈ [−32, 32)


def test_straight_route_through_the_ego_leaves_ahead():
    g = guide_point(np.array([[-100.0, 0.0], [200.0, 0.0]]), G)
    assert g.kind == "exit" and g.xy_m == pytest.approx([54.0, 0.0], abs=1e-5)


def test_route_turning_left_leaves_through_the_side():
    # Ahead 20 m, then 45° left: y = x − 20 reaches y = 32 at x = 52 (inside x < 54).
    g = guide_point(np.array([[0.0, 0.0], [20.0, 0.0], [120.0, 100.0]]), G)
    assert g.kind == "exit" and g.xy_m == pytest.approx([52.0, 32.0], abs=1e-5)


def test_route_ending_inside_the_map_gives_its_end():
    g = guide_point(np.array([[0.0, 0.0], [10.0, 5.0], [20.0, 5.0]]), G)
    assert g.kind == "route_end" and g.xy_m == pytest.approx([20.0, 5.0])


def test_the_part_behind_the_ego_is_ignored():
    # The route comes from the north edge behind the ego (leaving the map there, backwards),
    # passes the ego and leaves ahead at x = 54: the exit behind must not be taken.
    g = guide_point(np.array([[-5.0, 60.0], [-5.0, 0.0], [0.0, 0.0], [80.0, 0.0]]), G)
    assert g.kind == "exit" and g.xy_m == pytest.approx([54.0, 0.0], abs=1e-5)


def test_ego_off_the_route_enters_then_leaves():
    # Route along y = 20 from x = −50: nearest point to the ego is (0, 20); it leaves at (54, 20).
    g = guide_point(np.array([[-50.0, 20.0], [100.0, 20.0]]), G)
    assert g.kind == "exit" and g.xy_m == pytest.approx([54.0, 20.0], abs=1e-5)


def test_route_outside_the_map_pulls_toward_it():
    # Route at y = 100 (off the map): nearest route point (0, 100) clipped to the map: (0, 32).
    g = guide_point(np.array([[-50.0, 100.0], [100.0, 100.0]]), G)
    assert g.kind == "off_map" and g.xy_m == pytest.approx([0.0, 32.0], abs=1e-5)
    assert G.contains(*g.xy_m)  # always inside the half-open extent
