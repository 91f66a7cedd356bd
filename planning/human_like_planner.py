"""The paper's planner (§4, Fig. 2): maps → CNN-LSTM → weights (own thread) → primitive planner.

``HumanLikePlanner.plan(inputs, now_ns)`` per 10 Hz step: (1) a new map stack (``inputs.maps``) goes through the
streaming predictor (only the newest stack is encoded; planning/prediction/streaming_predictor.py) and
its prediction is kept in the world frame; (2) the primitive planner plans with the weight learner's
latest good weights (the paper: "the planner always uses the latest weights"; before the first solve,
its configured ones); (3) this step's candidates against the newest prediction make a weight frame
(eq. 16 per candidate) for the learner, which solves eq. 21 over the last N frames on its own thread.

The network reads the four layers as the dataset recorded them (float16 on disk: the stack is rounded
the same way, so onboard inputs equal the training inputs). A gap in the stacks (more than
``max_stack_gap_s``) empties the predictor's history — its T stacks must be consecutive. A prediction
older than ``max_prediction_age_s`` makes no frame. Every step's prediction and every new solution go
to the run log (planning/weights/weight_channels.py).
"""

from __future__ import annotations

import time
from collections import deque

import numpy as np

from planning.plan_record import PlanRecord
from planning.planner import PlannerInputs
from planning.primitive_planner import PrimitivePlanner
from planning.timed_trajectory import TimedTrajectory
from planning.weights.plan_frames import plan_frame
from planning.weights.predicted_trajectory import PredictedTrajectory
from planning.weights.weight_channels import write_prediction, write_weights
from planning.weights.weight_learner import WeightLearner


class HumanLikePlanner:
    def __init__(self, planner: PrimitivePlanner, predictor, learner: WeightLearner, log=None,
                 max_stack_gap_s: float = 0.25,
                 max_prediction_age_s: float = 0.5, frame_costs=None):
        self.planner, self.predictor, self.learner, self.log = planner, predictor, learner, log
        self.frame_costs = frame_costs  # None: the planner's costs to the learner (plan_frame's costs_of otherwise)
        c = learner.config
        planner.learner_sample = c.drivable_sample if c.candidate_set == "drivable" else 0  # what the frame weighs
        self.channels = list(predictor.config.channels)
        self.max_stack_gap_ns = int(max_stack_gap_s * 1e9)
        self.max_prediction_age_ns = int(max_prediction_age_s * 1e9)
        self.prediction: PredictedTrajectory | None = None
        self.predict_ms: deque[float] = deque(maxlen=100_000)  # the network's tick
        self.plan_ms: deque[float] = deque(maxlen=100_000)  # the primitive planner's step alone
        self.frames_made = 0
        self.frames_refused = 0  # a plan without two candidates to weigh (ValueError of the frame)
        self.last_frame_error = ""
        self.last_frame = None  # the WeightFrame this step made (None: no prediction, or refused)
        self._stack_ns: int | None = None
        self._logged_solves = 0
        self._learned_sum = np.zeros(4)  # Σ of the learned weights the plans were made with
        self.learned_plans = 0  # plans made with learned weights (after the first good solve)

    @property
    def weights(self) -> np.ndarray:
        return self.planner.weights

    @property
    def mean_learned_weights(self) -> tuple[float, float, float, float] | None:
        """The mean of the learned weights the plans were made with (None before the first good solve) —
        what a drive adapted to; the last solution alone describes only its last second."""
        if not self.learned_plans:
            return None
        return tuple(float(x) for x in self._learned_sum / self.learned_plans)

    @property
    def last(self):
        return self.planner.last

    def last_record(self) -> PlanRecord:
        return self.planner.last

    def plan(self, inputs: PlannerInputs, now_ns: int) -> TimedTrajectory | None:
        stack = inputs.maps
        if stack is not None and stack.stamp_ns != self._stack_ns:
            self._predict(stack, now_ns)
        sol = self.learner.latest()
        if sol is not None:
            self.planner.weights = np.asarray(sol.weights, dtype=np.float64)
        t0 = time.perf_counter()
        plan = self.planner.plan(inputs, now_ns)
        self.plan_ms.append((time.perf_counter() - t0) * 1e3)
        if plan is not None and sol is not None:
            self._learned_sum += self.planner.weights
            self.learned_plans += 1
        p = self.prediction
        self.last_frame = None
        if plan is not None and p is not None and now_ns - p.stamp_ns <= self.max_prediction_age_ns:
            try:
                c = self.learner.config
                frame = plan_frame(self.planner.last, p.standing_at_goal(*self.planner.finish_line()),
                                   c.candidate_set, c.alignment, self.frame_costs)
            except ValueError as exc:
                self.frames_refused += 1
                self.last_frame_error = str(exc)
            else:
                self.frames_made += 1
                self.last_frame = frame
                self.learner.submit(frame, now_ns)
        self._log_solution(now_ns)
        return plan

    def _predict(self, stack, now_ns: int) -> None:
        if self._stack_ns is not None and stack.stamp_ns - self._stack_ns > self.max_stack_gap_ns:
            self.predictor.reset()
        self._stack_ns = stack.stamp_ns
        maps = np.stack([stack.layer(c) for c in self.channels]).astype(np.float16).astype(np.float32)
        t0 = time.perf_counter()
        points = self.predictor.step(maps, now_ns)
        self.predict_ms.append((time.perf_counter() - t0) * 1e3)
        if points is None:
            return
        e = stack.ego
        self.prediction = PredictedTrajectory.from_ego_frame(
            stack.stamp_ns, points, (float(e.position_m[0]), float(e.position_m[1]), float(e.yaw_rad)))
        if self.log is not None:
            write_prediction(self.log, self.prediction, self.predict_ms[-1], now_ns)

    def _log_solution(self, now_ns: int) -> None:
        if self.log is None or self.learner.solves == self._logged_solves:
            return
        self._logged_solves = self.learner.solves
        sol = self.learner.last()
        if sol is not None:
            write_weights(self.log, sol, now_ns)

    def close(self) -> None:
        self.learner.close()
