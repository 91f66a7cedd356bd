import numpy as np
import pytest

from sim_bridge.terrain.heightmap import Heightmap


def test_height_on_the_two_triangles_of_a_cell():
    # One cell, corners h00=0, h10=1 (x+), h01=2 (y+), h11=4; split along (1,0)-(0,1).
    hm = Heightmap(np.array([[0.0, 1.0], [2.0, 4.0]], dtype=np.float32), cell_m=2.0)
    # Lower triangle, u=0.25, v=0.25: 0 + 0.25*1 + 0.25*2 = 0.75
    assert hm.height_at(0.5, 0.5) == pytest.approx(0.75)
    # Upper triangle, u=0.75, v=0.75: 4 + 0.25*(2-4) + 0.25*(1-4) = 2.75
    assert hm.height_at(1.5, 1.5) == pytest.approx(2.75)
    # On the diagonal, midway between (1,0)=1 and (0,1)=2: 1.5 from either side
    assert hm.height_at(1.0, 1.0) == pytest.approx(1.5)
    assert np.isnan(hm.height_at(-0.1, 1.0)) and np.isnan(hm.height_at(1.0, 2.01))


def test_origin_offsets_the_grid():
    hm = Heightmap(np.array([[0.0, 1.0], [0.0, 1.0]], dtype=np.float32), cell_m=1.0, origin_x_m=10.0, origin_y_m=-5.0)
    assert hm.height_at(10.5, -4.5) == pytest.approx(0.5)  # linear in x: 0.5
    assert hm.contains(10.0, -5.0) and not hm.contains(9.9, -5.0)


def test_rejects_bad_arrays():
    with pytest.raises(ValueError, match="non-finite"):
        Heightmap(np.array([[0.0, np.nan], [0.0, 0.0]]), 1.0)
    with pytest.raises(ValueError, match="2-D"):
        Heightmap(np.zeros(4), 1.0)
    with pytest.raises(ValueError, match="cell size"):
        Heightmap(np.zeros((2, 2)), 0.0)
