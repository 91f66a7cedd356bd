"""Simulator real-time factor per scenario: physics at 200 Hz, LiDAR 10 Hz, GNSS 10 Hz, IMU 100 Hz,
odometry 50 Hz and MCAP recording, driven by the route follower.

    python bench/bench_sim.py [--duration 10] [--scenarios base,ramp,...]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from sim_bridge.sim_config import SimConfig
from sim_bridge.sim_runner import run_sim
from sim_bridge.terrain.registry import SCENARIO_NAMES, make_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--scenarios", default=",".join(SCENARIO_NAMES))
    args = ap.parse_args()
    print(f"{'scenario':11s} {'setup s':>8s} {'loop s':>8s} {'RTF':>6s} {'lidar p50 ms':>13s} {'MB/sim s':>9s}")
    rtfs = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.scenarios.split(","):
            out = Path(tmp) / f"{name}.mcap"
            summary = run_sim(make_scenario(name), SimConfig(), args.duration, out, progress=False)
            rtfs.append(summary.real_time_factor)
            print(f"{name:11s} {summary.setup_s:8.1f} {summary.wall_s:8.1f} {summary.real_time_factor:6.2f} "
                  f"{summary.lidar_wall_ms_median:13.1f} {out.stat().st_size / 1e6 / args.duration:9.1f}")
    rtfs.sort()
    print(f"real-time factor over scenarios: median {rtfs[len(rtfs) // 2]:.2f}, worst {rtfs[0]:.2f}")


if __name__ == "__main__":
    main()
