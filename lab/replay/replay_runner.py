"""`offroad replay`: the planning stack on a run's recorded maps and states (paper §5.3: the planners
compared offline on the recorded rosbags). Every recorded map stack is one frame: the planner plans from
the ego state the stack was built in (no stitching — the run was driven by someone else, and every
planner then sees the same candidates in a frame), on that stack, with

- ``adaptive``: the paper's chain — the CNN-LSTM on the stacks, the weights learned from its prediction
  (eq. 21, inline so a replay is repeatable), the primitive planner with the latest weights;
- ``fixed:SCENARIO``: the paper's weight row of that scenario (planning/paper_weights.py).

Each frame keeps the choice, the selectable candidates' four normalised costs, the chosen trajectory
and (adaptive) the prediction's distance to every candidate and the weight solution.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lab.replay.recorded_run import RecordedRun
from planning.paper_weights import PAPER_WEIGHTS
from planning.planner import PlannerInputs
from vehicle.runtime.realtime_loop import in_onboard_blas_setup

PREDICTORS = ("network", "recorded")  # the adaptive chain's prediction: the CNN-LSTM, or the run's driven future


@dataclass(frozen=True)
class ReplayFrame:
    stamp_ns: int
    planned: bool  # a plan chosen among candidates (False: no plan, or a turn on the spot: mode "pivot")
    mode: str
    weights: tuple[float, float, float, float]  # the weights this plan used (w/Σw)
    costs: np.ndarray  # (k, 4) normalised J of the selectable candidates
    chosen: int  # index into ``costs`` of the chosen candidate (−1: no plan)
    t_s: np.ndarray  # the chosen trajectory, world frame
    x_m: np.ndarray
    y_m: np.ndarray
    distances_m: np.ndarray | None = None  # adaptive: d(Γ_k, Γ̃_pre) of the selectable candidates
    solution: object = None  # adaptive: the WeightSolution after this frame
    offsets: np.ndarray | None = None  # (k,) the part of f no weight scales (the start-speed continuity cost):
    # any weights' choice among these candidates is argmin(costs @ w/Σw + offsets) — the same filters hold
    route_offset_m: np.ndarray | None = None  # (k,) each candidate's mean distance from the route (metres)
    learner_costs: np.ndarray | None = None  # adaptive: the weight frame the learner got from this plan (its
    learner_distances_m: np.ndarray | None = None  # candidate set, WeightConfig.candidate_set): J and d


def parse_planner(spec: str) -> tuple[str, tuple[float, float, float, float] | None]:
    """"adaptive" or "fixed:SCENARIO" → (kind, weights); ValueError naming the choices otherwise."""
    if spec == "adaptive":
        return "adaptive", None
    kind, _, name = spec.partition(":")
    if kind == "fixed" and name in PAPER_WEIGHTS:
        return "fixed", PAPER_WEIGHTS[name]
    raise ValueError(f"planner {spec!r}: use 'adaptive' or 'fixed:SCENARIO' with SCENARIO one of "
                     f"{', '.join(PAPER_WEIGHTS)}")


def inputs_of(stacks, k: int) -> PlannerInputs:
    """The ego state stack k was built in, with the yaw rate from the stacks either side."""
    e = stacks[k].ego
    a, b = stacks[max(k - 1, 0)], stacks[min(k + 1, len(stacks) - 1)]
    dt = (b.stamp_ns - a.stamp_ns) / 1e9
    rate = float(np.angle(np.exp(1j * (b.ego.yaw_rad - a.ego.yaw_rad)))) / dt if dt > 0 else 0.0
    return PlannerInputs(float(e.position_m[0]), float(e.position_m[1]), float(e.yaw_rad),
                         float(np.hypot(*e.velocity_xy_mps)), float(e.roll_rad), float(e.pitch_rad), rate)


@in_onboard_blas_setup
def replay(run: RecordedRun, spec: str, library, clusters=None, model=None, learner_config=None,
           progress=None, predictor: str = "network", frame_costs=None) -> list[ReplayFrame]:
    """Replay ``run`` with the planner ``spec``; ``clusters``: warmed-up clusters of ``library`` to share
    between replays (None: built, seconds); ``model``: the CNN-LSTM (.pt or ONNX directory; None: the
    shipped ONNX export); ``predictor``: "network" (the CNN-LSTM) or "recorded" (the run's own driven
    future in its place: lab/evaluation/recorded_future.py, evaluation only); ``progress``: a callable
    per frame (tqdm's update); ``frame_costs``: what the learner's frames get as costs (None: the planner's;
    plan_frame's ``costs_of``, evaluation only). BLAS runs in one thread, as onboard (vehicle/runtime/realtime_loop.py;
    restored afterwards)."""
    from planning.primitive_planner import PrimitivePlanner

    kind, weights = parse_planner(spec)
    if predictor not in PREDICTORS:
        raise ValueError(f"predictor must be one of {', '.join(PREDICTORS)}, got {predictor!r}")
    inner = PrimitivePlanner(library, run.route_xy_m, weights=weights or PAPER_WEIGHTS["base"],
                             grid=run.map_config.grid, clusters=clusters, stitch=False)
    planner = inner
    if kind == "adaptive":
        planner = _adaptive(inner, _predictor(run, model, predictor), learner_config, frame_costs)
    frames = []
    try:
        for k, stack in enumerate(run.stacks):
            inputs = inputs_of(run.stacks, k)
            plan = planner.plan(inputs.with_maps(stack), stack.stamp_ns)
            frames.append(_frame(inner, planner, plan, stack.stamp_ns))
            if progress is not None:
                progress(1)
    finally:
        if planner is not inner:
            planner.close()
    return frames


def _predictor(run: RecordedRun, model, predictor: str):
    if predictor == "recorded":
        from lab.evaluation.recorded_future import RecordedFuture

        return RecordedFuture(run.files)
    from lab.training.torch_backend import load_streaming_predictor

    return load_streaming_predictor(model)


def _adaptive(inner, predictor, learner_config, frame_costs=None):
    from planning.human_like_planner import HumanLikePlanner
    from planning.weights.weight_config import WeightConfig
    from planning.weights.weight_learner import WeightLearner

    return HumanLikePlanner(inner, predictor, WeightLearner(learner_config or WeightConfig(), threaded=False),
                            frame_costs=frame_costs)


def _frame(inner, planner, plan, stamp_ns: int) -> ReplayFrame:
    rec = inner.last
    w = np.asarray(inner.weights, dtype=np.float64)
    weights = tuple(float(x) for x in w / w.sum())
    if plan is None or rec.stamp_ns != stamp_ns or rec.total is None:
        # no plan, or one without candidates (a turn on the spot: mode "pivot"), so no choice among any
        empty = np.zeros(0)
        return ReplayFrame(stamp_ns, False, rec.mode if plan is not None else "", weights, np.zeros((0, 4)), -1,
                           empty, empty, empty)
    rows = np.flatnonzero(np.isfinite(rec.total))
    chosen = int(np.flatnonzero(rows == rec.chosen)[0])
    distances, solution, learner_costs, learner_distances = None, None, None, None
    if planner is not inner:
        frame = planner.last_frame  # the frame the learner got from this plan (its candidate set)
        if frame is not None:
            learner_costs, learner_distances = frame.costs, frame.distances_m
            config = planner.learner.config
            if config.candidate_set != "selectable":  # the selectable candidates' distances, for the experiments
                from planning.weights.plan_frames import plan_frame

                try:
                    frame = plan_frame(rec, planner.prediction, "selectable", config.alignment)
                except ValueError:
                    frame = None
            if frame is not None and frame.dropped == 0:
                distances = frame.distances_m  # row-aligned with ``costs``: no candidate was dropped
        solution = planner.learner.last()
    costs = rec.costs[rows]
    offsets = rec.total[rows] - costs @ np.asarray(weights)
    cands = rec.prepared
    src = cands.rows[rows]
    route = inner.route.in_map_frame(*rec.start_pose)
    off, _ = route.query(cands.coordinates[0][src, 1:], cands.coordinates[1][src, 1:])
    return ReplayFrame(stamp_ns, True, rec.mode, weights, costs, chosen, plan.t_s, plan.x_m, plan.y_m,
                       distances, solution, offsets, off.mean(axis=1), learner_costs, learner_distances)
