"""Perception speed: statistics of all three resolutions and all five maps from one simulated scan.

Scans come from the simulated LiDAR on the `undulate` terrain (the vehicle at its start pose),
organised with their no-return NaN rows as a driver delivers them. Sizes: 64 × 512 (32,768 points),
64 × 2048 (131,072: one HDL-64 / OS1-64 revolution), 128 × 4096 (524,288). Peer: scipy's
``binned_statistic_2d`` on the same map-frame points — count, mean, std, max and min at each level
(one call per statistic, as its API takes them).

    python bench/bench_maps.py [--repeats 200] [--scenario undulate]
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.stats import binned_statistic_2d
from timing import timed

from perception.cell_statistics import bin_coordinates
from perception.cloud_transform import sensor_to_map
from perception.ego_state import EgoState, lidar_mount
from perception.map_builder import MapBuilder, MapInputs
from sim_bridge.sensors.lidar import Lidar
from sim_bridge.sim_config import LidarConfig, SimConfig, TerrainConfig
from sim_bridge.terrain.registry import make_scenario
from sim_bridge.world.physics_world import PhysicsWorld

SIZES = ((64, 512), (64, 2048), (128, 4096))


def simulated_scans(scenario_name: str):
    """(points_sensor, ego, mount, route) per size, from one pose."""
    s = make_scenario(scenario_name, seed=0, extent_m=140.0)
    cfg = SimConfig(terrain=TerrainConfig(extent_m=140.0))
    mount = lidar_mount(cfg.vehicle.geometry)
    scans = {}
    with PhysicsWorld(s, cfg) as world:
        origin, rot = world.vehicle.lidar_origin_world()
        for beams, steps in SIZES:
            lidar = Lidar(world.client, LidarConfig(beams=beams, azimuth_steps=steps), np.random.default_rng(0),
                          s.heightmap)
            scans[beams * steps] = lidar.scan(origin, rot, 0).points_sensor
    ego = EgoState.from_rotation(origin - rot @ mount.translation_m, rot, np.array([6.0, 0.0]))
    return scans, ego, mount, s.route_xy_m


def peer_statistics(xyz: np.ndarray, builder: MapBuilder) -> None:
    x, y, z = (r.astype(np.float64) for r in xyz)
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(z)
    x, y, z = x[ok], y[ok], z[ok]
    g = builder.geometry
    for level in range(g.levels):
        bins = list(g.edges(level))
        for stat in ("count", "mean", "std", "max", "min"):
            binned_statistic_2d(x, y, z, statistic=stat, bins=bins)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--peer-repeats", type=int, default=20)
    ap.add_argument("--scenario", default="undulate")
    args = ap.parse_args()
    scans, ego, mount, route = simulated_scans(args.scenario)
    builder = MapBuilder(mount=mount)
    print(f"{'points':>8s} {'returns':>8s} | {'stats p50':>9s} {'p99':>6s} | {'maps p50':>8s} {'p99':>6s} | "
          f"{'step p50':>8s} {'p99':>6s} | {'ns/point':>8s} | {'peer p50':>8s} {'peer/ours':>9s}")
    for n, points in scans.items():
        inputs = MapInputs(points, ego, route)
        stats = timed(lambda: builder.statistics(inputs), args.repeats)
        binned = builder.statistics(inputs)
        maps = timed(lambda: builder.maps(binned, inputs, 0), args.repeats)
        step = timed(lambda: builder.step(inputs, 0), args.repeats)
        xyz = sensor_to_map(points, ego, mount)
        ours_binning = timed(lambda: bin_coordinates(xyz, builder.geometry), args.repeats)
        peer = timed(lambda: peer_statistics(xyz, builder), args.peer_repeats)
        returns = int(np.isfinite(points[:, 0]).sum())
        s50, s99 = np.percentile(stats, [50, 99])
        m50, m99 = np.percentile(maps, [50, 99])
        t50, t99 = np.percentile(step, [50, 99])
        p50 = float(np.median(peer))
        print(f"{n:8d} {returns:8d} | {s50:9.2f} {s99:6.2f} | {m50:8.2f} {m99:6.2f} | {t50:8.2f} {t99:6.2f} | "
              f"{s50 * 1e6 / n:8.1f} | {p50:8.1f} {p50 / float(np.median(ours_binning)):8.1f}×")
    print("stats: sensor -> map frame + per-cell count/mean/variance/max/min at all levels; maps: fill from "
          "coarser + M_h, M_r, M_o, M_f (guide point, distance transform), M_u; step: both. "
          "peer/ours: binned_statistic_2d vs our binning of the same map-frame points.")


if __name__ == "__main__":
    main()
