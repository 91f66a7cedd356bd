"""Planning costs speed: the (m, 4) cost matrix for m = 100, 1,000, 5,000 candidates × 60 points, and the
behaviour trajectory clusters that produce them.

Map: a real 128 × 128 stack from perception's MapBuilder, built from a synthetic cloud of undulating,
noisy ground (0.25 m point spacing) with the default route through it. Candidates: Γ(S_i) of the
kinematic arc library (planning/clusters/arc_library.py; the optimal-control library is not needed for
timing) at 4 m/s, straight; copies rotated by seeded random yaws fill m beyond the cluster's size.
Target: the planner ≤ 5 ms p50 at m ≥ 1,000 in total, so ≤ 3 ms for the costs.

    python bench/bench_costs.py [--repeats 200]
"""

from __future__ import annotations

import argparse
import time
from types import SimpleNamespace

import numpy as np
from timing import timed

from perception.ego_state import EgoState
from perception.map_builder import MapBuilder, MapInputs
from planning.clusters import BehaviourClusters, ClusterConfig
from planning.clusters.arc_library import arc_library
from planning.costs import evaluate_costs, total_cost

ROUTE = np.column_stack([np.arange(-100.0, 300.0, 2.0), 4.0 * np.sin(np.arange(-100.0, 300.0, 2.0) / 25.0)])
WEIGHTS = (0.184, 0.377, 0.167, 0.272)  # the paper's base-scenario row


def real_map_stack():
    rng = np.random.default_rng(0)
    x, y = np.meshgrid(np.arange(-9.9, 53.9, 0.25), np.arange(-31.9, 31.9, 0.25))
    z = 0.4 * np.sin(x / 6.0) * np.cos(y / 9.0) + 0.03 * rng.standard_normal(x.shape)
    cloud = np.column_stack([x.ravel(), y.ravel(), z.ravel()]).astype(np.float32)
    ego = EgoState(np.zeros(3), 0.0, 0.0, 0.0, np.array([4.0, 0.0]))
    return MapBuilder().step(MapInputs(cloud, ego, ROUTE), 0)


def candidates_of_size(base, m: int, rng) -> SimpleNamespace:
    reps = int(np.ceil(m / len(base)))
    yaw = np.concatenate([[0.0], rng.uniform(-0.6, 0.6, reps - 1)])
    c, s = np.repeat(np.cos(yaw), len(base))[:m, None], np.repeat(np.sin(yaw), len(base))[:m, None]
    tile = lambda a: np.tile(a, (reps, 1))[:m]  # noqa: E731
    x, y = tile(base.x_m), tile(base.y_m)
    return SimpleNamespace(x_m=c * x - s * y, y_m=s * x + c * y, theta_rad=tile(base.theta_rad) + np.repeat(yaw, len(
        base))[:m, None], speed_mps=tile(base.speed_mps), curvature_per_m=tile(base.curvature_per_m))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=200)
    args = ap.parse_args()
    stack = real_map_stack()
    library = arc_library()
    rng = np.random.default_rng(1)

    print("clusters (arc library: 5 speeds × 5 curvatures × 5 moves, 3 s primitives, 6 s segments)")
    for step in (0.5, 0.1):
        cfg = ClusterConfig(start_step_s=step, max_candidates=5000)
        t0 = time.perf_counter()
        bc = BehaviourClusters(library, cfg)
        segs = bc.segments(2, 2)
        cold = (time.perf_counter() - t0) * 1e3
        warm = timed(lambda: bc.for_state(4.0, 0.0), args.repeats)
        t0 = time.perf_counter()
        bc.warm_up()
        all_bins = (time.perf_counter() - t0) * 1e3
        print(f"  start step {step:.1f} s: {segs.generated:5d} segments -> {len(segs.states):5d} after dedup; "
              f"first build of a bin {cold:7.1f} ms; warm_up (all 25 bins) {all_bins:7.0f} ms; "
              f"for_state p50 {np.percentile(warm, 50):.2f} ms p99 {np.percentile(warm, 99):.2f} ms")
    base = BehaviourClusters(library, ClusterConfig(start_step_s=0.1, max_candidates=5000)).for_state(4.0, 0.0)

    print(f"cost matrix on a {stack.geometry.ny} × {stack.geometry.nx} MapStack, H = {base.points} points, "
          f"route of {len(ROUTE)} points")
    print(f"{'m':>6s} | {'costs p50':>9s} {'p99':>6s} | {'+ f=w·J p50':>11s} {'p99':>6s} | {'µs/cand':>7s} | off-map pts")
    for m in (100, 1000, 5000):
        cand = candidates_of_size(base, m, rng)
        report = evaluate_costs(cand, stack, ROUTE)
        costs = timed(lambda: evaluate_costs(cand, stack, ROUTE), args.repeats)
        both = timed(lambda: total_cost(evaluate_costs(cand, stack, ROUTE).costs, WEIGHTS), args.repeats)
        c50, c99 = np.percentile(costs, [50, 99])
        b50, b99 = np.percentile(both, [50, 99])
        print(f"{m:6d} | {c50:9.2f} {c99:6.2f} | {b50:11.2f} {b99:6.2f} | {c50 * 1e3 / m:7.2f} | "
              f"{int(report.outside_points.sum())}")


if __name__ == "__main__":
    main()
