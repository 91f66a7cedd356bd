"""The whole step: sensor frame -> map frame, levelling, ego-motion compensated accumulation, bad input."""

import numpy as np
import pytest

from perception.ego_state import EgoState, MapInputError, SensorMount, rot_x, rot_y
from perception.map_builder import MapBuilder, MapInputs
from perception.map_config import AccumulationConfig, MapConfig

MOUNT = SensorMount(np.array([0.5, 0.0, 1.8]))  # 0.5 m ahead of the footprint, 1.8 m up
ROUTE = np.array([[-100.0, 0.0], [500.0, 0.0]])


def _ground_seen_from(ego: EgoState, world_xy: np.ndarray, ground_z: float) -> np.ndarray:
    """Sensor-frame points of level ground at ``ground_z`` (world), as the mounted LiDAR sees them."""
    body_to_world = np.array([[np.cos(ego.yaw_rad), -np.sin(ego.yaw_rad), 0], [np.sin(ego.yaw_rad),
                              np.cos(ego.yaw_rad), 0], [0, 0, 1]]) @ rot_y(ego.pitch_rad) @ rot_x(ego.roll_rad)
    world = np.column_stack([world_xy, np.full(len(world_xy), ground_z)])
    sensor_origin = ego.position_m + body_to_world @ MOUNT.translation_m
    return ((world - sensor_origin) @ body_to_world).astype(np.float32)  # world -> sensor: Rᵀ(p − o)


def _grid_points(spacing=0.25):
    x, y = np.meshgrid(np.arange(-9.9, 53.9, spacing), np.arange(-31.9, 31.9, spacing))
    return np.column_stack([x.ravel(), y.ravel()])


def test_tilted_vehicle_on_level_ground_sees_level_ground():
    # Footprint at z = 100 m (world), ground at 100.3 m: every observed cell must read +0.3 m, whatever
    # roll (5°) and pitch (−8°) the vehicle has — the map frame takes them out.
    ego = EgoState(np.array([10.0, 20.0, 100.0]), np.deg2rad(5), np.deg2rad(-8), 0.7, np.array([3.0, 0.0]))
    xy_map = _grid_points()
    c, s = np.cos(0.7), np.sin(0.7)
    xy_world = xy_map @ np.array([[c, s], [-s, c]]) + [10.0, 20.0]  # map -> world: Rz(yaw) p + position
    stack = MapBuilder(mount=MOUNT).step(MapInputs(_ground_seen_from(ego, xy_world, 100.3), ego, ROUTE), 0)
    seen = stack.observed_level == 0
    assert seen.mean() > 0.99  # 0.25 m samples fill every 0.5 m cell
    np.testing.assert_allclose(stack.elevation_m[seen], 0.3, atol=1e-4)  # float32 points
    assert np.max(stack.roughness_m2[seen]) < 1e-7 and not stack.obstacle.any()


def test_accumulated_scans_stay_put_as_the_vehicle_moves():
    # A 0.4 m box-shaped bump at world x ∈ [20, 21): seen from x = 0, then from x = 5 (K = 2).
    # In the second map frame it must be at x ∈ [15, 16) from both scans: twice the points there.
    cfg = MapConfig(accumulation=AccumulationConfig(scans=2))
    builder = MapBuilder(cfg, MOUNT)
    world_xy = np.array([[20.25, 0.25], [20.75, 0.25], [20.25, 0.75], [20.75, 0.75]])
    maps = []
    for x0 in (0.0, 5.0):
        ego = EgoState(np.array([x0, 0.0, 0.0]), 0.0, 0.0, 0.0, np.array([5.0, 0.0]))
        maps.append(builder.step(MapInputs(_ground_seen_from(ego, world_xy, 0.4), ego, ROUTE), 0))
    first, second = maps
    j, i = builder.geometry.cell_of(20.25, 0.25)
    assert first.binned.levels[0].count[j, i] == 1
    j2, i2 = builder.geometry.cell_of(15.25, 0.25)  # 20.25 − 5 m driven
    assert second.binned.levels[0].count[j2, i2] == 2  # this scan's point + the previous scan's
    assert second.elevation_m[j2, i2] == pytest.approx(0.4, abs=1e-5)
    assert second.binned.points_used == 8  # 4 + 4, none double-counted or lost


def test_empty_scan_gives_a_full_prefilled_stack():
    ego = EgoState(np.zeros(3), 0.0, 0.0, 0.0, np.zeros(2))
    s = MapBuilder().step(MapInputs(np.empty((0, 3), np.float32), ego, ROUTE), 5)
    assert s.unobserved.all() and np.all(s.elevation_m == 0.0) and not s.obstacle.any()
    assert all(np.all(np.isfinite(a)) for a in (s.potential, s.momentum, s.roughness_m2))
    assert s.stamp_ns == 5 and s.network_input().shape == (4, 128, 128)


@pytest.mark.parametrize("points, message", [
    (np.zeros((5, 4), np.float32), r"N × 3 array, got \(5, 4\)"),
    (np.zeros((5, 3), np.int32), "must hold floats"),
    ([[0.0, 0.0, 0.0]], "N × 3 array, got list"),
])
def test_malformed_scans_are_rejected_by_name(points, message):
    ego = EgoState(np.zeros(3), 0.0, 0.0, 0.0, np.zeros(2))
    with pytest.raises(MapInputError, match=message):
        MapBuilder().step(MapInputs(points, ego, ROUTE), 0)


def test_bad_ego_and_route_are_rejected_by_name():
    with pytest.raises(MapInputError, match="ego yaw_rad is not finite"):
        EgoState(np.zeros(3), 0.0, 0.0, float("nan"), np.zeros(2))
    with pytest.raises(MapInputError, match=r"velocity_xy_mps must have shape \(2,\)"):
        EgoState(np.zeros(3), 0.0, 0.0, 0.0, np.zeros(3))
    ego = EgoState(np.zeros(3), 0.0, 0.0, 0.0, np.zeros(2))
    with pytest.raises(MapInputError, match="M ≥ 2"):
        MapBuilder().step(MapInputs(np.zeros((1, 3), np.float32), ego, np.zeros((1, 2))), 0)
    with pytest.raises(MapInputError, match="1 non-finite"):
        MapBuilder().step(MapInputs(np.zeros((1, 3), np.float32), ego, np.array([[0, 0], [1, np.nan]])), 0)


def test_a_one_point_cell_reads_its_roughness_from_the_coarser_cell_when_asked():
    # Seen from (0, 0): in the 1 m cell x ∈ [20, 21), y ∈ [0, 1) (the level above the 0.5 m cells), four
    # points of a 0.2 m step, z = 0, 0, 0.2, 0.2, one in each of its four fine cells.
    # Eq. 2 with one point per fine cell: variance 0 in each (perfectly smooth). Asking for 2 points, each fine
    # cell reads the 1 m cell's variance of its four points: mean 0.1, (4 · 0.1²) / 4 = 0.01 m². The elevation
    # stays each fine cell's own point.
    ego = EgoState(np.zeros(3), 0.0, 0.0, 0.0, np.zeros(2))
    world_xy = np.array([[20.25, 0.25], [20.75, 0.25], [20.25, 0.75], [20.75, 0.75]])
    z = np.array([0.0, 0.0, 0.2, 0.2])
    scan = np.vstack([_ground_seen_from(ego, world_xy[k:k + 1], z[k]) for k in range(4)])
    paper = MapBuilder(mount=MOUNT).step(MapInputs(scan, ego, ROUTE), 0)
    cfg = MapConfig.model_validate({"statistics": {"min_points_for_variance": 2}})
    asked = MapBuilder(cfg, MOUNT).step(MapInputs(scan, ego, ROUTE), 0)
    cells = [paper.geometry.cell_of(x, y) for x, y in world_xy]
    for (j, i), zk in zip(cells, z):
        assert paper.roughness_m2[j, i] == 0.0
        assert asked.roughness_m2[j, i] == pytest.approx(0.01, abs=1e-6)
        assert asked.elevation_m[j, i] == pytest.approx(zk, abs=1e-5) == paper.elevation_m[j, i]


def test_a_variance_threshold_below_the_cells_own_is_refused_by_name():
    with pytest.raises(ValueError, match=r"min_points_for_variance \(2\) must be at least min_points_per_cell \(3\)"):
        MapConfig.model_validate({"statistics": {"min_points_per_cell": 3, "min_points_for_variance": 2}})
    assert MapConfig.model_validate({"statistics": {"min_points_per_cell": 3}}).statistics.min_points_for_variance is None
