"""State estimator speed: µs per 100 Hz control cycle with a typical cycle's inputs.

A cycle carries 1 IMU sample, an attitude and a track odometry sample every 2nd cycle and a GNSS fix
every 10th (the rates of docs/design.md §3), from a seeded 60 s drive at 5 m/s on a 0.1 rad/s arc with the
sensor noises of tests/estimation (so GNSS fixes pass the gate and take the full update path).
Reported per cycle kind (p50/p99) and over all cycles; the first 500 cycles (5 s) warm up.

    python bench/bench_estimator.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from foundation.geo.local_utm import LocalUtmFrame
from vehicle.estimation import (
    AttitudeSample,
    EstimatorConfig,
    EstimatorInputs,
    GnssFix,
    ImuSample,
    StateEstimator,
    TrackSpeeds,
)

GAUGE_M = 2.0
TICK_NS = 10_000_000


def arc_drive(frame: LocalUtmFrame, seconds: float = 60.0, seed: int = 0) -> list[tuple[int, EstimatorInputs]]:
    """(now_ns, inputs) per cycle; GNSS antenna 1.6 m above the reference point, level ground."""
    rng = np.random.default_rng(seed)
    v, w = 5.0, 0.1
    cycles = []
    for k in range(int(seconds * 100)):
        t, stamp = k / 100.0, k * TICK_NS
        yaw = w * t
        x, y = v / w * np.sin(yaw), v / w * (1.0 - np.cos(yaw))
        imu = [ImuSample(stamp, np.array([0.0, 0.0, w + 0.0005]) + rng.normal(0, 0.002, 3),
                         np.array([0.0, v * w, 9.81]) + rng.normal(0, 0.03, 3))]
        attitude = odometry = gnss = None
        if k % 2 == 0:
            attitude = AttitudeSample(stamp, *rng.normal(0, 0.002, 2), yaw + rng.normal(0, 0.002))
            n = rng.normal(0, 0.01, 2)
            odometry = TrackSpeeds(stamp, v - w * GAUGE_M / 2 + n[0], v + w * GAUGE_M / 2 + n[1])
        if k % 10 == 0:
            lat, lon = frame.to_latlon(x + rng.normal(0, 0.02), y + rng.normal(0, 0.02))
            gnss = GnssFix(stamp, float(lat), float(lon), 1200.0, 0.02, 4, 14, 0.8)
        cycles.append((stamp, EstimatorInputs(imu=imu, attitude=attitude, odometry=odometry, gnss=gnss)))
    return cycles


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="passes over the 60 s drive")
    args = parser.parse_args()
    frame = LocalUtmFrame(40.05, 94.6)
    cycles = arc_drive(frame)
    kinds = np.array(["gnss" if c.gnss is not None else "odometry" if c.odometry is not None else "imu only"
                      for _, c in cycles])
    times = []
    for _ in range(args.repeats):
        est = StateEstimator(EstimatorConfig(), frame, GAUGE_M)
        us = np.empty(len(cycles))
        for k, (now, inputs) in enumerate(cycles):
            t0 = time.perf_counter_ns()
            est.step(inputs, now)
            us[k] = (time.perf_counter_ns() - t0) / 1e3
        times.append(us[500:])
        last = est.step(EstimatorInputs(), cycles[-1][0])
        if last.gnss_accepted != 600 or last.gnss_rejected:
            raise SystemExit(f"bench drive left the accept path: {last.gnss_accepted} accepted, "
                             f"{last.gnss_rejected} rejected of 600 fixes")
    us = np.concatenate(times)
    kind = np.concatenate([kinds[500:]] * args.repeats)
    print(f"StateEstimator.step, {len(us)} cycles ({args.repeats} × 55 s after warm-up), µs per cycle")
    for name in ("imu only", "odometry", "gnss"):
        sel = us[kind == name]
        print(f"  {name:9s} (n={len(sel):5d})  p50 {np.percentile(sel, 50):7.1f}  p99 {np.percentile(sel, 99):7.1f}")
    print(f"  {'all':9s} (n={len(us):5d})  p50 {np.percentile(us, 50):7.1f}  p99 {np.percentile(us, 99):7.1f}  "
          f"max {us.max():.1f}  (budget: 10 000 µs per cycle)")


if __name__ == "__main__":
    main()
