"""What the learner's own frames reveal: eq. 21's objective solved once over every weight frame of each of
the human's terrain classes in a run, in place of the sliding window of the last N frames (evaluation only:
the class is the human's ground truth, /ground_truth/human, which nothing onboard reads).

The human's hidden weights are constant within a terrain class (sim_bridge/human). So these are the weights
a learner of the paper's form (eqs. 15–21) would settle on had it known where the human's class changes and
pooled every frame of it: the most that the prediction, the candidates and their map costs say about
constant per-class weights — the counterpart, on the learner's inputs, of what the human's own choices
reveal (human_identifiability.py). With the likelihood objective the pooled solve is convex, so it is the
one minimum; with eq. 18's expected distance it is the local minimum L-BFGS-B reaches from the configured
start. A pooled solve is never refused for a small scale Σw (``min_scale`` is 0 here): an uninformative
class is part of what the frames reveal.

Read the recovery cosine with care: a windowed learner's *mean* weights can score above these, because the
mean of window directions that scatter over the simplex lies nearer its centre, where equal weights already
score high against the hidden means (the recovery table's 'uniform cosine').
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from lab.evaluation.replay_cache import ReplayedRun
from planning.weights.weight_config import WeightConfig
from planning.weights.weight_frame import WeightFrame
from planning.weights.weight_solver import WeightSolution, WeightSolver

POOLED_MAX_ITERATIONS = 1000  # one solve over hundreds of frames: let L-BFGS-B run to its tolerance


def class_frames(run: ReplayedRun) -> dict[int, list[int]]:
    """The run's frames that gave the learner a weight frame (≥ 2 candidates), by the human's terrain class
    at the frame (its latest decision's; −1 before the first)."""
    groups: dict[int, list[int]] = {}
    for k in np.flatnonzero(run.learner_counts >= 2):
        groups.setdefault(int(run.hidden_class[k]), []).append(int(k))
    return groups


def pooled_weights(run: ReplayedRun, config: WeightConfig = WeightConfig()) -> dict[int, WeightSolution]:
    """Per terrain class of ``run``, the solution of ``config``'s objective over all of that class's frames."""
    pooled = config.model_copy(update={"min_scale": 0.0, "max_iterations": POOLED_MAX_ITERATIONS})
    out = {}
    for terrain_class, ks in class_frames(run).items():
        frames = [WeightFrame.build(int(run.stamp_ns[k]), run.learner_costs[run.learner_frame(k)],
                                    run.learner_distances_m[run.learner_frame(k)]) for k in ks]
        solution = WeightSolver(pooled).solve(frames)
        if solution.ok:
            out[terrain_class] = solution
    return out


def pooled_run(run: ReplayedRun, config: WeightConfig = WeightConfig()) -> tuple[ReplayedRun, dict[int, WeightSolution]]:
    """``run`` planned with its class's pooled weights at every frame of that class: each frame's weights
    ŵ = w/Σw and its choice argmin(J·ŵ + offset) over the frame's selectable candidates (replay_cache.py),
    so the weight experiments grade them as they grade the learner. A frame whose class has no pooled
    solution keeps the replay's weights and choice."""
    solutions = pooled_weights(run, config)
    weights_used, chosen = run.weights_used.copy(), run.chosen.copy()
    for k in np.flatnonzero(run.planned & (run.counts > 0)):
        solution = solutions.get(int(run.hidden_class[k]))
        if solution is None:
            continue
        w = np.asarray(solution.weights, dtype=np.float64)
        weights_used[k] = w
        s = run.frame(k)
        chosen[k] = int(np.argmin(run.costs[s] @ w + run.offsets[s]))
    return replace(run, weights_used=weights_used, chosen=chosen), solutions
