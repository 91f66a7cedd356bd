"""Weight solve time (paper §4.2, eq. 21; paper: 37 ms): L-BFGS-B with the analytic gradient of the
mixture-of-experts loss over a sliding window of N frames of m candidates, warm-started as onboard
(each window shares N − 1 frames with the last), against the peer: the same solve with the gradient
by finite differences (scipy's default without ``jac``; 2 × 4 more loss evaluations per step).
p50 / p99 in ms; target ≤ 10 ms p99 at N = 10, m ≥ 1,000.

Frames: seeded, each a chooser's argmin under fixed weights as the prediction and d = 3 ‖J_k − J_k*‖
(tests/weights/chooser_frames.py), or recorded frames (``--frames FILE.pkl``, a list of WeightFrame).

    python bench/bench_weights.py [--frames-per-window 10] [--candidates 1000] [--solves 300]
                                  [--objective expected_distance|likelihood]
"""

from __future__ import annotations

import argparse
import pickle
import time

import numpy as np
from scipy.optimize import minimize

from planning.weights import WeightConfig, WeightFrame, WeightSolver
from planning.weights.weight_frame import PackedFrames
from planning.weights.weight_solver import _blas


def synthetic_frames(n: int, m: int, seed: int = 0) -> list[WeightFrame]:
    rng = np.random.default_rng(seed)
    w = np.array([0.1, 0.7, 0.1, 0.1])
    out = []
    for i in range(n):
        j = rng.random((m, 4))
        k = int(np.argmin(j @ w))
        out.append(WeightFrame.build(i * 100_000_000, j, 3.0 * np.linalg.norm(j - j[k], axis=1)))
    return out


def finite_difference_solve(frames, solver: WeightSolver) -> float:
    """The same L-BFGS-B from the same start as ``solver``'s next solve, its gradient by finite differences."""
    packed = PackedFrames.of(frames)
    fun, _ = solver.objective_of(packed)
    c = solver.config
    t0 = time.perf_counter()
    with _blas().limit(limits=1, user_api="blas"):
        minimize(lambda x: fun(x)[0], solver.warm_start, method="L-BFGS-B", bounds=solver.bounds,
                 options={"maxiter": c.max_iterations, "gtol": c.gradient_tolerance})
    return (time.perf_counter() - t0) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames-per-window", type=int, default=10)
    ap.add_argument("--candidates", type=int, default=1000)
    ap.add_argument("--solves", type=int, default=300)
    ap.add_argument("--frames", help="a pickle of recorded WeightFrames instead of synthetic ones")
    ap.add_argument("--objective", default="expected_distance", choices=("expected_distance", "likelihood"),
                    help="WeightConfig.objective: eq. 18 (the paper's) or the likelihood (likelihood_loss.py)")
    a = ap.parse_args()
    n = a.frames_per_window
    frames = pickle.load(open(a.frames, "rb")) if a.frames else synthetic_frames(a.solves + n, a.candidates)
    config = WeightConfig(window_frames=n, objective=a.objective)
    solver = WeightSolver(config)
    ours, peer, iters = [], [], []
    for k in range(min(a.solves, len(frames) - n)):
        window = frames[k:k + n]
        peer.append(finite_difference_solve(window, solver))  # first: it starts where ours is about to
        sol = solver.solve(window)
        ours.append(sol.solve_ms)
        iters.append(sol.iterations)
    ours, peer = np.array(ours[5:]), np.array(peer[5:])  # the first solves warm caches and the start point
    m = np.mean([len(f) for f in frames])
    print(f"weight solve ({a.objective}), N = {n} frames × m = {m:.0f} candidates, {len(ours)} windows "
          f"(L-BFGS-B iterations p50 {np.median(iters):.0f}):")
    print(f"  analytic gradient, warm start (+ cold): p50 {np.median(ours):.2f} ms  p99 {np.percentile(ours, 99):.2f} ms")
    print(f"  peer, finite differences (warm only): p50 {np.median(peer):.2f} ms  p99 {np.percentile(peer, 99):.2f} ms")
    print(f"  ratio peer / ours: p50 {np.median(peer) / np.median(ours):.2f}×  "
          f"p99 {np.percentile(peer, 99) / np.percentile(ours, 99):.2f}×   (target ≤ 10 ms p99; paper 37 ms)")


if __name__ == "__main__":
    main()
