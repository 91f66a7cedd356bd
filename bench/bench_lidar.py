"""LiDAR scan time: 64 × 1024 rays, 100 m, per scenario; peer: the same rays against a heightfield.

The sensor drives along its heading at top speed (30 km/h: 0.83 m between 10 Hz scans), its
height following the terrain, so each scan's brackets come from the scan before, as in a run.

    python bench/bench_lidar.py [--scans 20] [--scenarios base,ramp,...]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from sim_bridge.sensors.lidar import MAX_RAYS_PER_BATCH, Lidar
from sim_bridge.sim_config import SimConfig
from sim_bridge.terrain.registry import SCENARIO_NAMES, make_scenario
from sim_bridge.world.physics_world import PhysicsWorld


def heightfield_scan_ms(scenario, origin, directions, max_range, scans) -> list[float]:
    """The peer: one pybullet heightfield of the same terrain, full-length rays, no clipping."""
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
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scans", type=int, default=20)
    ap.add_argument("--scenarios", default=",".join(SCENARIO_NAMES))
    ap.add_argument("--extent", type=float, default=200.0, help="terrain extent; the peer heightfield must load")
    ap.add_argument("--no-peer", action="store_true")
    args = ap.parse_args()
    config = SimConfig()
    print(f"{'scenario':11s} {'p50 ms':>8s} {'p99 ms':>8s} {'returns':>8s} {'recast':>7s} {'peer p50':>9s} {'peer/ours':>9s}")
    for name in args.scenarios.split(","):
        s = make_scenario(name, extent_m=args.extent)
        with PhysicsWorld(s, config) as world:
            lidar = Lidar(world.client, config.lidar, np.random.default_rng(0), s.heightmap)
            origin, rot = world.vehicle.lidar_origin_world()
            mount_height = origin[2] - float(s.heightmap.height_at(origin[0], origin[1]))
            step = rot[:, 0] * (config.vehicle.limits.max_speed_mps / 10.0)
            times, returns, recast = [], 0, []
            for k in range(args.scans):
                at = origin + k * step
                at[2] = float(s.heightmap.height_at(at[0], at[1])) + mount_height
                t0 = time.perf_counter()
                scan = lidar.scan(at, rot, k)
                times.append((time.perf_counter() - t0) * 1e3)
                returns = int(scan.valid.sum())
                recast.append(lidar.recast_rays)
        p50, p99 = np.percentile(times, [50, 99])
        peer = ""
        if not args.no_peer:
            peer_times = heightfield_scan_ms(s, origin, lidar.directions_sensor @ rot.T, config.lidar.max_range_m,
                                             max(3, args.scans // 4))
            peer_p50 = float(np.median(peer_times))
            peer = f"{peer_p50:9.1f} {peer_p50 / p50:8.1f}×"
        print(f"{name:11s} {p50:8.1f} {p99:8.1f} {returns:8d} {int(np.median(recast[1:] or [0])):7d} {peer}")


if __name__ == "__main__":
    main()
