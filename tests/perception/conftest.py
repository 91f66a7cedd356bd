"""Small grids whose every cell can be reasoned about by hand."""

import numpy as np
import pytest

from perception.grid_geometry import GridGeometry
from perception.map_config import GridConfig


def tiny_grid(levels=(1, 2, 4)) -> GridGeometry:
    """4 m × 4 m at 1 m: fine 4 × 4, medium (2 m) 2 × 2, coarse (4 m) 1 × 1."""
    return GridGeometry.from_config(GridConfig(x_min_m=0.0, x_max_m=4.0, y_min_m=0.0, y_max_m=4.0, cell_m=1.0,
                                               level_factors=levels))


@pytest.fixture
def grid4() -> GridGeometry:
    return tiny_grid()


def cloud(*points) -> np.ndarray:
    return np.array(points, dtype=np.float32).reshape(-1, 3)
