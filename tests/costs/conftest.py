"""Small grids and hand-built candidates whose costs can be worked out on paper."""

from dataclasses import dataclass

import numpy as np

from perception.grid_geometry import GridGeometry
from perception.map_config import GridConfig
from planning.costs import CostLayers


def grid(x_min=-10.0, x_max=54.0, y_min=-32.0, y_max=32.0, cell=0.5) -> GridGeometry:
    return GridGeometry.from_config(GridConfig(x_min_m=x_min, x_max_m=x_max, y_min_m=y_min, y_max_m=y_max, cell_m=cell,
                                               level_factors=(1,)))


def plane_layers(g: GridGeometry, a=0.0, bx=0.0, cy=0.0, roughness=0.0) -> CostLayers:
    """M_h = a + bx·x + cy·y at the cell centres; M_r uniform."""
    x, y = g.centres_xy
    return CostLayers(g, a + bx * x + cy * y, np.full(g.shape, float(roughness)))


@dataclass(frozen=True)
class Batch:
    x_m: np.ndarray
    y_m: np.ndarray
    theta_rad: np.ndarray
    speed_mps: np.ndarray
    curvature_per_m: np.ndarray


def straight(heading_rad=0.0, speed_mps=5.0, points=60, dt_s=0.1, start=(0.0, 0.0)) -> Batch:
    """One candidate driving straight from ``start`` at constant speed: points at t = dt … points·dt."""
    s = speed_mps * dt_s * np.arange(1, points + 1)
    x = start[0] + s * np.cos(heading_rad)
    y = start[1] + s * np.sin(heading_rad)
    full = np.full((1, points), 1.0)
    return Batch(x[None], y[None], heading_rad * full, speed_mps * full, 0.0 * full)


def arc(curvature_per_m, speed_mps=5.0, points=60, dt_s=0.1) -> Batch:
    """One candidate on a circle of curvature κ from the origin heading +x."""
    s = speed_mps * dt_s * np.arange(1, points + 1)
    th = curvature_per_m * s
    x, y = np.sin(th) / curvature_per_m, (1.0 - np.cos(th)) / curvature_per_m
    full = np.ones((1, points))
    return Batch(x[None], y[None], th[None], speed_mps * full, curvature_per_m * full)


def stack(*batches: Batch) -> Batch:
    return Batch(*(np.concatenate([getattr(b, f) for b in batches]) for f in
                   ("x_m", "y_m", "theta_rad", "speed_mps", "curvature_per_m")))
