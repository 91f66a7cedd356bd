"""The Embree caster returns what pybullet's rayTestBatch returns, ray by ray, on all six scenarios.

Both casters run the same Lidar (same slab clipping, same brackets) with noise and dropout off, from
the vehicle's own LiDAR pose and from seeded random poses. Hit and miss agree on every ray, and the
ranges agree to 1 cm on every ray but the rare ray that only touches the terrain before it enters
it: pybullet holds the mesh in float32 world coordinates, so a ray passing a few µm above a crest
can count as a hit there, where Embree (float32 about the map's centre, watertight tests) passes it.
Each such ray is checked exactly: the ray's clearance above the terrain is a piecewise-linear
function of t (linear over each triangle), so its minimum over [0, t] is its minimum over the points
where the ray crosses a cell edge or diagonal; at pybullet's range it is within 50 µm of zero and it
never goes below −50 µm before Embree's range, where the ray is on the surface.
"""

import os
import socket

import numpy as np
import pytest

from sim_bridge.sensors.bullet_caster import BulletRayCaster
from sim_bridge.sensors.embree_caster import EmbreeRayCaster
from sim_bridge.sensors.embree_scene import EmbreeTerrainScene, terrain_scene
from sim_bridge.sensors.lidar import Lidar
from sim_bridge.sim_config import LidarConfig, SimConfig, TerrainConfig
from sim_bridge.terrain.registry import SCENARIO_NAMES, make_scenario
from sim_bridge.world.physics_world import PhysicsWorld

EXTENT_M = 160.0
RANGE_TOLERANCE_M = 0.01
TOUCH_M = 50e-6  # seen up to 25 µm: Bullet's plane test on float32 world coordinates (7.6 µm apart at 64–128 m)
EXACT = LidarConfig(range_noise_std_m=0.0, dropout_probability=0.0, caster="embree")


def _poses(scenario, world, rng, count):
    """The vehicle's LiDAR pose, then ``count`` seeded poses 1.5–2.5 m above the terrain, any yaw,
    up to 10° of roll and pitch, at least 15 m inside the map."""
    yield world.vehicle.lidar_origin_world()
    hm = scenario.heightmap
    for _ in range(count):
        x, y = rng.uniform(15.0, hm.size_x_m - 15.0), rng.uniform(15.0, hm.size_y_m - 15.0)
        origin = np.array([x, y, float(hm.height_at(x, y)) + rng.uniform(1.5, 2.5)])
        roll, pitch = rng.uniform(-0.17, 0.17, 2)
        yield origin, _rotation(roll, pitch, rng.uniform(0.0, 2 * np.pi))


def _rotation(roll, pitch, yaw):
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def _clearance(hm, origin, direction, t):
    """Height of the ray above the terrain at parameters ``t`` (NaN off the map)."""
    p = origin[:, None] + direction[:, None] * np.atleast_1d(t)
    return p[2] - hm.height_at(p[0], p[1])


def _min_clearance(hm, origin, direction, t0, t1):
    """Exact minimum of the ray's clearance over [t0, t1]: at an end, or where the ray's (x, y)
    crosses a cell edge (x or y on the grid) or a cell's diagonal (fx + fy an integer)."""
    fx0, fy0 = (origin[0] - hm.origin_x_m) / hm.cell_m, (origin[1] - hm.origin_y_m) / hm.cell_m
    dfx, dfy = direction[0] / hm.cell_m, direction[1] / hm.cell_m
    ts = [np.array([t0, t1])]
    for f0, df in ((fx0, dfx), (fy0, dfy), (fx0 + fy0, dfx + dfy)):
        if df != 0.0:
            a, b = sorted((f0 + df * t0, f0 + df * t1))
            ts.append((np.arange(np.ceil(a), np.floor(b) + 1) - f0) / df)
    t = np.concatenate(ts)
    return float(np.nanmin(_clearance(hm, origin, direction, t[(t >= t0) & (t <= t1)])))


def _compare(scenario, embree, bullet, origin, rot):
    """Max |range difference| of the rays that agree, and the tangent rays, each checked exactly."""
    fast = embree.scan(origin, rot, 0).ranges_m.ravel().astype(np.float64)
    reference = bullet.scan(origin, rot, 0).ranges_m.ravel().astype(np.float64)
    assert np.array_equal(np.isnan(fast), np.isnan(reference))  # hit / miss agree on every ray
    diff = np.abs(fast - reference)
    tangent = np.nonzero(diff > RANGE_TOLERANCE_M)[0]
    dirs = embree.directions_sensor @ rot.T
    hm = scenario.heightmap
    for i in tangent:
        r_fast, r_ref, d = fast[i], reference[i], dirs[i]
        assert r_ref < r_fast  # pybullet stopped early: at a touch, not inside the terrain
        assert abs(_clearance(hm, origin, d, r_ref)[0]) <= TOUCH_M
        assert _min_clearance(hm, origin, d, 0.0, r_fast - 1e-3) >= -TOUCH_M  # no entry before Embree's hit
        assert abs(_clearance(hm, origin, d, r_fast)[0]) <= 1e-4  # Embree's hit is on the surface
    agree = np.isfinite(diff) & (diff <= RANGE_TOLERANCE_M)
    return float(diff[agree].max()), len(tangent), int(np.isfinite(fast).sum())


@pytest.mark.parametrize("name", SCENARIO_NAMES)
def test_embree_returns_what_ray_test_batch_returns(name):
    scenario = make_scenario(name, seed=0, extent_m=EXTENT_M)
    with PhysicsWorld(scenario, SimConfig(terrain=TerrainConfig(extent_m=EXTENT_M))) as world:
        embree = Lidar(world.client, EXACT, np.random.default_rng(0), scenario.heightmap)
        bullet = Lidar(world.client, EXACT.model_copy(update={"caster": "pybullet"}), np.random.default_rng(0),
                       scenario.heightmap)
        assert isinstance(embree.caster, EmbreeRayCaster) and isinstance(bullet.caster, BulletRayCaster)
        worst, tangent_rays, hits = 0.0, 0, 0
        for origin, rot in _poses(scenario, world, np.random.default_rng(7), 2):
            max_diff, tangent, returns = _compare(scenario, embree, bullet, origin, rot)
            worst, tangent_rays, hits = max(worst, max_diff), tangent_rays + tangent, hits + returns
    print(f"{name}: max |Δr| {worst * 1e3:.3f} mm over {hits} returns, {tangent_rays} tangent rays")
    # float32 rounding: ~10 µm of height on pybullet's side, over sin(grazing angle): under a mm here
    assert worst <= RANGE_TOLERANCE_M
    assert hits > 3 * 0.5 * 64 * 1024  # most of 3 scans × 65,536 rays return
    assert tangent_rays <= hits / 4000  # a touch within 50 µm of a crest is rare: ≤ 1 ray in 4,000


@pytest.fixture(scope="module")
def rough():
    scenario = make_scenario("rough", seed=3, extent_m=EXTENT_M)
    with PhysicsWorld(scenario, SimConfig(terrain=TerrainConfig(extent_m=EXTENT_M))) as world:
        yield scenario, world


def test_a_sweep_sector_by_sector_from_a_moving_sensor_matches_the_reference(rough):
    """SimulatedVehicle's sweep: 10 sectors per revolution, each from that cycle's pose (0.08 m on)."""
    scenario, world = rough
    embree = Lidar(world.client, EXACT, np.random.default_rng(0), scenario.heightmap)
    bullet = Lidar(world.client, EXACT.model_copy(update={"caster": "pybullet"}), np.random.default_rng(0),
                   scenario.heightmap)
    origin, rot = world.vehicle.lidar_origin_world()
    steps, sectors = EXACT.azimuth_steps, 10
    tangent = 0
    for k in range(2 * sectors):  # two revolutions: the second one's brackets come from the first
        at = origin + rot[:, 0] * (0.08 * k)
        at[2] += float(scenario.heightmap.height_at(at[0], at[1]) - scenario.heightmap.height_at(*origin[:2]))
        first, last = ((k % sectors) * steps) // sectors, ((k % sectors + 1) * steps) // sectors
        rays = embree.column_rays(first, last - first)
        fast = embree.scan_rays(at, rot, k, rays).ranges_m.ravel()
        reference = bullet.scan_rays(at, rot, k, rays).ranges_m.ravel()
        outside = np.setdiff1d(np.arange(embree.rays_per_scan), rays)
        assert np.all(np.isnan(fast[outside])) and np.all(np.isnan(reference[outside]))  # only the sector
        assert np.array_equal(np.isnan(fast), np.isnan(reference))
        diff = np.abs(fast - reference)[np.isfinite(fast)]
        tangent += int((diff > RANGE_TOLERANCE_M).sum())
        assert np.sum(np.isfinite(fast)) > 0.5 * len(rays)  # 64 × 102 or 103 rays, most see ground
    assert tangent <= 2 * embree.rays_per_scan / 4000  # two revolutions, ≤ 1 ray in 4,000


def test_the_vehicle_body_is_never_hit(rough):
    """Straight down from the LiDAR the chassis is in the way (pybullet hits it when asked to see every
    body); both casters see through it to the ground."""
    scenario, world = rough
    origin, _ = world.vehicle.lidar_origin_world()
    down = world.client.rayTestBatch([origin.tolist()], [(origin - [0.0, 0.0, 10.0]).tolist()])[0]
    ground = origin[2] - float(scenario.heightmap.height_at(origin[0], origin[1]))
    assert down[0] == world.vehicle.body and down[2] * 10.0 < ground - 0.1  # the chassis, above the ground
    dirs = np.array([[0.0], [0.0], [-1.0]])
    for caster in (EmbreeRayCaster(terrain_scene(scenario.heightmap), 2), BulletRayCaster(world.client, 1)):
        t = caster.closest_hits(origin, dirs, np.array([0.0]), np.array([10.0]))
        assert t[0] == pytest.approx(ground, abs=1e-4)  # origin height above the terrain under it


def _downward_rays(rng, m):
    dirs = rng.normal(size=(3, m))
    dirs[2] = -np.abs(dirs[2])  # downward: most hit
    return dirs / np.linalg.norm(dirs, axis=0)


def test_helper_processes_change_no_result(rough):
    """The rays cast by 1, 2 or 3 processes (chunks of 2,048 taken in whatever order) come back bit
    for bit the same; 150,000 rays also take three batches of at most 65,536."""
    scenario, _ = rough
    scene = terrain_scene(scenario.heightmap)
    rng = np.random.default_rng(11)
    m = 150_000
    origin = np.array([80.0, 80.0, float(scenario.heightmap.height_at(80.0, 80.0)) + 2.0])
    dirs = _downward_rays(rng, m)
    t_from, t_to = rng.uniform(0.0, 1.0, m), np.full(m, 100.0)
    one, two, three = (EmbreeRayCaster(scene, p).closest_hits(origin, dirs, t_from, t_to) for p in (1, 2, 3))
    assert np.isfinite(one).sum() > m / 2
    assert np.array_equal(one, two, equal_nan=True) and np.array_equal(one, three, equal_nan=True)
    assert len(scene.team(2).pids) == 2 and scene.team(2).alive


def test_a_process_forked_later_casts_with_helpers_of_its_own(rough):
    """A fork of the simulator (a worker pool's) inherits the scene; it forks its own helper rather than
    talk to its parent's, and its parent's helper is untouched."""
    scenario, _ = rough
    scene = terrain_scene(scenario.heightmap)
    caster = EmbreeRayCaster(scene, 2)
    dirs = _downward_rays(np.random.default_rng(5), 5000)
    origin = np.array([70.0, 90.0, float(scenario.heightmap.height_at(70.0, 90.0)) + 2.0])
    t_from, t_to = np.zeros(5000), np.full(5000, 100.0)
    expected = caster.closest_hits(origin, dirs, t_from, t_to)
    parents_team = scene.team(1)
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the fork: cast, report, leave without any of pytest's teardown
        try:
            got = caster.closest_hits(origin, dirs, t_from, t_to)
            own = scene.team(1)
            ok = np.array_equal(got, expected, equal_nan=True) and own is not parents_team
            ok = ok and own.owner == os.getpid() and own.pids[0] not in parents_team.pids
            os.write(write_end, b"1" if ok else b"0")
        finally:
            os._exit(0)
    os.close(write_end)
    answer = os.read(read_end, 1)
    os.close(read_end)
    os.waitpid(pid, 0)
    assert answer == b"1"
    assert parents_team.alive and scene.team(1) is parents_team
    assert np.array_equal(caster.closest_hits(origin, dirs, t_from, t_to), expected, equal_nan=True)


def test_a_helper_keeps_no_descriptor_of_its_parent_open(rough):
    """A UDP port the parent held when the helper was forked is free once the parent closes it."""
    scenario, _ = rough
    held = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    held.bind(("127.0.0.1", 0))
    port = held.getsockname()[1]
    team = EmbreeTerrainScene(scenario.heightmap).team(1)
    held.close()
    again = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    again.bind(("127.0.0.1", port))  # EADDRINUSE if the helper still held the forked copy
    again.close()
    assert team.alive
    team.close()
    assert not team.alive


def test_the_caster_is_a_config_choice():
    assert LidarConfig().caster == "pybullet"  # the default until the results are regenerated with Embree
    assert LidarConfig(caster="pybullet").caster == "pybullet"
    with pytest.raises(ValueError):
        LidarConfig(caster="optix")
