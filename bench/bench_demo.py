"""The closed loop on all six scenarios (target: every scenario reaches its goal without a safety stop).

`offroad demo` per scenario — simulator, perception maps, the primitive planner, the vehicle runtime
over a virtual CAN bus, in lockstep — and one table: time to goal, route length driven, mean deviation
from the route, max roll / pitch, RMS vertical acceleration, safety stops, CAN rejections, the plan
step's p50 / p99 on this machine (in the lockstep loop, maps excluded) and wall time.

    python bench/bench_demo.py [--extent 320] [--scenarios base ramp ...] [--out demo_bench]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from lab.harness.demo_runner import demo_config, run_demo
from sim_bridge.sim_config import LidarConfig, SimConfig, TerrainConfig
from sim_bridge.terrain.registry import SCENARIO_NAMES, make_scenario
from vehicle.runtime.build import shared_clusters


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--extent", type=float, default=320.0, help="terrain size, m (320: the built-in default)")
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIO_NAMES), choices=SCENARIO_NAMES)
    ap.add_argument("--out", type=Path, default=None, help="keep the MCAP logs here (default: a temporary folder)")
    ap.add_argument("--max-time", type=float, default=300.0)
    args = ap.parse_args()
    cfg = SimConfig(terrain=TerrainConfig(extent_m=args.extent), lidar=LidarConfig(azimuth_steps=512))
    out = args.out or Path(tempfile.mkdtemp(prefix="demo_bench_"))
    clusters = None
    rows = []
    for name in args.scenarios:
        scenario = make_scenario(name, extent_m=args.extent)
        if clusters is None:
            clusters = shared_clusters(demo_config(), scenario.route_xy_m)
        s = run_demo(scenario, cfg, out, max_s=args.max_time, progress=False, clusters=clusters)
        rows.append((name, s, len(s.safety_stops)))
        print(s.line(), flush=True)
    print(f"\nterrain {args.extent:.0f} m, LiDAR 64 × 512, primitive planner, base-scenario weights; logs in {out}")
    print(f"{'scenario':>10s} | {'goal s':>6s} | {'driven m':>8s} | {'mean dev m':>10s} | {'roll°':>5s} | {'pitch°':>6s} | "
          f"{'RMS a_z':>7s} | stops | rx rej | plan p50/p99 ms | wall s")
    for name, s, stops in rows:
        goal = f"{s.goal_reached_s:6.1f}" if s.goal_reached_s is not None else "  MISS"
        print(f"{name:>10s} | {goal} | {s.distance_m:8.0f} | {s.mean_route_deviation_m:10.2f} | {s.max_roll_deg:5.1f} | "
              f"{s.max_pitch_deg:6.1f} | {s.rms_vertical_accel_mps2:7.2f} | {stops:5d} | {s.rx_rejections:6d} | "
              f"{s.plan_ms_p50:6.1f} / {s.plan_ms_p99:5.1f} | {s.wall_s:6.0f}")


if __name__ == "__main__":
    main()
