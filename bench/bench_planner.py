"""Primitive planner latency (target ≤ 5 ms p50 at m ≥ 1,000; the paper's planner: 24 ms).

1. The whole plan step (``PrimitivePlanner.plan``: clusters of the start bin, the four costs on a real
   128 × 128 map stack, f = w·J, the progress / stop / corridor / start-state filters, argmin, expansion
   to a timed trajectory) with the shipped tracked library, m capped at 100 and 1,000 (a bin of the
   library holds up to ~2,500 segments, ~1,000 after the start-state filter), re-planning along a
   straight route from 4 m/s, each plan from where the previous one put the vehicle 0.1 s later (ideal
   tracking: the plans stitch), with the map stack built at the current pose, or one revolution (0.1 s)
   earlier (then resampled into the plan's frame); and the first plan. The planner costs only the
   candidates its filters keep — and, as the adaptive planner does for its weight learner with
   ``candidate_set = "drivable"``, 128 more of the drivable ones (``learner_sample``,
   WeightConfig.drivable_sample); the peer, same run: the same planner
   costing all m (``cost_every_candidate``, the same choice); and ``selection = "costs"`` (only the hard
   filters, every selectable candidate costed, J_Γ against the timed reference: planning/hard_filters.py).
2. The selection core at m = 100, 1,000, 5,000 (tiled, rotated copies of a bin's segments, as
   bench_costs): prepared candidates + the world-frame route lookup (this planner) against the
   per-call path (costs from the raw candidates and the route polyline: the peer), same inputs, with
   their ratio.
3. The turn on the spot (planning/pivot_turn.py): the plan step standing 90° off the route — the
   reference, the roll check over the turn's headings, ruckig's profile sampled over 6 s — against the
   primitive plan step from the same standstill (the peer: the same planner with ``pivot_turns=False``).

    python bench/bench_planner.py [--repeats 200]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
from bench_costs import ROUTE, WEIGHTS, candidates_of_size, real_map_stack
from timing import timed

from perception.cloud_transform import route_to_map
from perception.ego_state import EgoState
from planning.clusters import ClusterConfig
from planning.costs import evaluate_costs, total_cost
from planning.costs.prepared_candidates import PreparedCandidates
from planning.costs.route_window import RouteWindowLookup
from planning.planner import PlannerInputs
from planning.primitive_planner import PrimitivePlanner
from planning.primitives.library import PrimitiveLibrary, default_library_path


def _stack_at(stack, x_m: float, y_m: float, yaw_rad: float):
    """The stack's layers as if built at the ego pose (x, y, yaw) — the same terrain under a moving vehicle
    is not needed for timing, only the frame bookkeeping the planner does."""
    e = stack.ego
    ego = EgoState(np.array([x_m, y_m, 0.0]), e.roll_rad, e.pitch_rad, yaw_rad, e.velocity_xy_mps)
    return replace(stack, ego=ego)


def plan_step(library, clusters, m: int, stack, repeats: int, cost_every: bool = False, learner_sample: int = 0,
              selection: str = "stages") -> tuple[np.ndarray, np.ndarray, float, int, float]:
    """Re-planning as in the loop: each plan from where the previous one put the vehicle 0.1 s later
    (ideal tracking, so plans stitch), on a stack built at the current pose or one revolution (0.1 s) ago."""
    cfg = ClusterConfig(start_step_s=0.1, include_start_point=True, max_candidates=m)
    planner = PrimitivePlanner(library, ROUTE, weights=WEIGHTS, cluster_config=cfg,
                               clusters=clusters if clusters.config == cfg else None, cost_every_candidate=cost_every,
                               selection=selection)
    planner.learner_sample = learner_sample
    state = {"k": 0, "pose": (0.0, 0.0, 0.0, 4.0), "last": (0.0, 0.0, 0.0), "costed": []}

    def step(old: bool):
        x, y, yaw, v = state["pose"]
        built = state["last"] if old else (x, y, yaw)
        plan = planner.plan(PlannerInputs(x, y, yaw, v).with_maps(_stack_at(stack, *built)), state["k"] * 100_000_000)
        state["k"] += 1
        state["costed"].append(planner.last.costed)
        state["last"] = (x, y, yaw)
        state["pose"] = tuple(float(np.interp(0.1, plan.t_s, a)) for a in (plan.x_m, plan.y_m, plan.yaw_rad,
                                                                            plan.speed_mps))
        return plan

    t0 = time.perf_counter()
    step(False)  # the first plan (every bin was prepared at start-up)
    first = (time.perf_counter() - t0) * 1e3
    same = timed(lambda: step(False), repeats)
    moved = timed(lambda: step(True), repeats)
    return same, moved, first, planner.last.candidates, float(np.median(state["costed"]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=200)
    args = ap.parse_args()
    stack = real_map_stack()
    library = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    t0 = time.perf_counter()
    warm = PrimitivePlanner(library, ROUTE, weights=WEIGHTS)
    print(f"planner start-up (all 45 bins' clusters, prepared): {time.perf_counter() - t0:.1f} s, prepared bins "
          f"{warm.candidates.prepared_bytes / 2**20:.0f} MiB")
    print("1. plan step, tracked library, from 4 m/s along a straight route, 128 × 128 map stack, ms")
    print(f"{'m cap':>6s} {'m':>5s} {'costing':>9s} {'costed':>7s} | {'same pose p50':>13s} {'p99':>6s} | "
          f"{'stack 0.1 s old p50':>19s} {'p99':>6s} | first plan")
    for m in (100, 1000):
        rows = {}
        for name, every, sample, selection in (("survivors", False, 0, "stages"), ("+ 128", False, 128, "stages"),
                                               ("all", True, 0, "stages"), ("costs", False, 0, "costs")):
            same, moved, first, got, costed = plan_step(library, warm.clusters, m, stack, args.repeats, every, sample,
                                                        selection)
            rows[name] = same
            print(f"{m:6d} {got:5d} {name:>9s} {costed:7.0f} | {np.percentile(same, 50):13.2f} "
                  f"{np.percentile(same, 99):6.2f} | {np.percentile(moved, 50):19.2f} {np.percentile(moved, 99):6.2f} | "
                  f"{first:.1f}")
        base = np.median(rows["survivors"])
        print(f"{'':6s} p50 (same pose) against survivors: + 128 for the learner {np.median(rows['+ 128']) / base:.1f}×, "
              f"all {np.median(rows['all']) / base:.1f}×; selection = 'costs' (hard filters, J_Γ in time) "
              f"{np.median(rows['costs']) / base:.1f}×")

    print("2. selection core (costs + f = w·J + argmin), tiled candidates, ms")
    print(f"{'m':>6s} | {'prepared p50':>12s} {'p99':>6s} | {'per-call p50':>12s} {'p99':>6s} | per-call / prepared")
    base = warm.clusters.all_segments(4, 2)
    rng = np.random.default_rng(1)
    window = RouteWindowLookup(ROUTE, stack.geometry)
    route_map = route_to_map(ROUTE, EgoState(np.zeros(3), 0.0, 0.0, 0.0, np.zeros(2)))
    for m in (100, 1000, 5000):
        cand = candidates_of_size(base, m, rng)
        prepared = PreparedCandidates.build(cand, stack.geometry)
        ours = timed(lambda: np.argmin(total_cost(evaluate_costs(
            prepared, stack, window.in_map_frame(0.0, 0.0, 0.0)).costs, WEIGHTS)), args.repeats)
        peer = timed(lambda: np.argmin(total_cost(evaluate_costs(cand, stack, route_map).costs, WEIGHTS)),
                     args.repeats)
        o50, p50 = np.percentile(ours, 50), np.percentile(peer, 50)
        print(f"{m:6d} | {o50:12.2f} {np.percentile(ours, 99):6.2f} | {p50:12.2f} {np.percentile(peer, 99):6.2f} | "
              f"{p50 / o50:.1f}×")
    pivot_main(library, warm.clusters, stack, args.repeats)


def pivot_step(library, clusters, stack, repeats: int, pivot_turns: bool) -> tuple[np.ndarray, str]:
    """Plans from a standstill at (40, 0) facing +y, 90° left of the +x route, each from the measured state."""
    planner = PrimitivePlanner(library, ROUTE, weights=WEIGHTS, clusters=clusters, stitch=False,
                               pivot_turns=pivot_turns)
    standing = PlannerInputs(40.0, 0.0, np.pi / 2, 0.0)
    layers = _stack_at(stack, 40.0, 0.0, np.pi / 2)
    for k in range(3):  # the reference finds the vehicle's place on the route (20 m per plan)
        planner.plan(standing.with_maps(layers), k * 100_000_000)
    return timed(lambda: planner.plan(standing.with_maps(layers), 0), repeats), planner.last.mode


def pivot_main(library, clusters, stack, repeats: int) -> None:
    print("3. standing 90° off the route: turn on the spot against the primitives from the same standstill, ms")
    turn, mode = pivot_step(library, clusters, stack, repeats, True)
    peer, peer_mode = pivot_step(library, clusters, stack, repeats, False)
    print(f"{mode:>26s} p50 {np.percentile(turn, 50):6.2f} p99 {np.percentile(turn, 99):6.2f} | "
          f"{peer_mode:>26s} p50 {np.percentile(peer, 50):6.2f} p99 {np.percentile(peer, 99):6.2f} | "
          f"primitives / turn {np.median(peer) / np.median(turn):.1f}×")


if __name__ == "__main__":
    main()
