"""LiDAR scan time: 64 × 1024 rays, 100 m, per scenario — the Embree caster vs pybullet's rayTestBatch.

Both casters run the same ``Lidar`` (same slab clipping and brackets, noise and dropout on) on the
same world, scan by scan in turn along the same path, so the host's noise falls on both alike. The
sensor drives along its heading at top speed (30 km/h: 0.83 m between 10 Hz scans), its height
following the terrain, so each scan's brackets come from the scan before, as in a run. The Embree
caster runs on ``LidarConfig.threads`` cores (2: this process and one forked helper), as
rayTestBatch runs on that many threads; "embree 1" is the same caster on one core.
``--heightfield`` adds the old peer: the same rays, full length, against a pybullet heightfield.

    python bench/bench_lidar.py [--scans 20] [--scenarios base,ramp,...] [--extent 320] [--heightfield]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from sim_bridge.sensors.bullet_caster import MAX_RAYS_PER_BATCH
from sim_bridge.sensors.embree_scene import terrain_scene
from sim_bridge.sensors.lidar import Lidar
from sim_bridge.sim_config import SimConfig, TerrainConfig
from sim_bridge.terrain.registry import SCENARIO_NAMES, make_scenario
from sim_bridge.world.physics_world import PhysicsWorld


def heightfield_scan_ms(scenario, origin, directions, max_range, scans) -> list[float]:
    """The old peer: one pybullet heightfield of the same terrain, full-length rays, no clipping."""
    hm = scenario.heightmap
    c = BulletClient(connection_mode=pybullet.DIRECT)
    h = hm.heights_m.astype(np.float64)
    ny, nx = h.shape
    shape = c.createCollisionShape(c.GEOM_HEIGHTFIELD, meshScale=[hm.cell_m, hm.cell_m, 1.0],
                                   heightfieldData=h.ravel(), numHeightfieldRows=nx, numHeightfieldColumns=ny)
    c.createMultiBody(0, shape, basePosition=[hm.size_x_m / 2, hm.size_y_m / 2, (h.max() + h.min()) / 2])
    starts = np.tile(origin, (len(directions), 1))
    ends = starts + directions * max_range
    times = []
    for _ in range(scans):
        t0 = time.perf_counter()
        for s in range(0, len(directions), MAX_RAYS_PER_BATCH):
            c.rayTestBatch(starts[s:s + MAX_RAYS_PER_BATCH], ends[s:s + MAX_RAYS_PER_BATCH], numThreads=2)
        times.append((time.perf_counter() - t0) * 1e3)
    c.disconnect()
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scans", type=int, default=20)
    ap.add_argument("--scenarios", default=",".join(SCENARIO_NAMES))
    ap.add_argument("--extent", type=float, default=TerrainConfig().extent_m, help="terrain extent (m)")
    ap.add_argument("--heightfield", action="store_true", help="also time the heightfield peer (extent ≤ 200 m)")
    args = ap.parse_args()
    config = SimConfig(terrain=TerrainConfig(extent_m=args.extent))
    casters = {"embree": config.lidar, "embree 1": config.lidar.model_copy(update={"threads": 1}),
               "pybullet": config.lidar.model_copy(update={"caster": "pybullet"})}
    print(f"{config.lidar.beams} × {config.lidar.azimuth_steps} rays, {config.lidar.max_range_m:.0f} m, "
          f"{args.extent:.0f} m terrain, {args.scans} scans per caster; ms per scan")
    print(f"{'scenario':11s} {'embree p50':>10s} {'p99':>6s} {'embree 1':>8s} {'pybullet p50':>12s} {'p99':>6s} "
          f"{'ratio':>6s} {'returns':>8s} {'scene s':>7s}" + (f" {'heightfield':>11s}" if args.heightfield else ""))
    every = {name: [] for name in casters}
    for name in args.scenarios.split(","):
        s = make_scenario(name, extent_m=args.extent)
        with PhysicsWorld(s, config) as world:
            t0 = time.perf_counter()
            terrain_scene(s.heightmap)
            scene_s = time.perf_counter() - t0
            lidars = {c: Lidar(world.client, cfg, np.random.default_rng(0), s.heightmap) for c, cfg in casters.items()}
            origin, rot = world.vehicle.lidar_origin_world()
            mount_height = origin[2] - float(s.heightmap.height_at(origin[0], origin[1]))
            step = rot[:, 0] * (config.vehicle.limits.max_speed_mps / 10.0)
            times = {c: [] for c in casters}
            returns = {}
            for k in range(args.scans):
                at = origin + k * step
                at[2] = float(s.heightmap.height_at(at[0], at[1])) + mount_height
                for c, lidar in lidars.items():
                    t1 = time.perf_counter()
                    scan = lidar.scan(at, rot, k)
                    times[c].append((time.perf_counter() - t1) * 1e3)
                    returns[c] = int(scan.valid.sum())
            peer = ""
            if args.heightfield:
                hf = heightfield_scan_ms(s, origin, lidars["pybullet"].directions_sensor @ rot.T,
                                         config.lidar.max_range_m, max(3, args.scans // 4))
                peer = f" {np.median(hf):11.1f}"
        for c in casters:
            every[c] += times[c]
        e50, e99 = np.percentile(times["embree"], [50, 99])
        b50, b99 = np.percentile(times["pybullet"], [50, 99])
        print(f"{name:11s} {e50:10.1f} {e99:6.1f} {np.median(times['embree 1']):8.1f} {b50:12.1f} {b99:6.1f} "
              f"{b50 / e50:5.1f}× {returns['embree']:8d} {scene_s:7.1f}{peer}")
    e50, e99 = np.percentile(every["embree"], [50, 99])
    b50, b99 = np.percentile(every["pybullet"], [50, 99])
    print(f"{'all':11s} {e50:10.1f} {e99:6.1f} {np.median(every['embree 1']):8.1f} {b50:12.1f} {b99:6.1f} "
          f"{b50 / e50:5.1f}×")


if __name__ == "__main__":
    main()
