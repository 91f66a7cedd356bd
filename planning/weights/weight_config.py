"""Configuration of the weight learner (paper §4.2; docs/design.md §2 on the scale of w)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from foundation.config import StrictModel
from planning.paper_weights import PAPER_WEIGHTS


class WeightConfig(StrictModel):
    window_frames: int = Field(
        10, ge=1, le=200, description="N of eq. 21: the last N frames (10 Hz) solved together; paper: a "
                                      "'short, consecutive' window, not given — 10 = 1 s")
    candidate_set: Literal["selectable", "drivable", "costed"] = Field(
        "selectable", description=("the candidates of a frame: 'selectable' — those the planner chose among (its "
                                  "stages read no cost, so w decides only among these); 'drivable' — those and up to "
                                  "drivable_sample more of the candidates drivable from the start state (start speed, "
                                  "roll limit), wherever they end: the human drives lanes up to 12 m off the route, "
                                  "which the planner's corridor, progress and goal stages exclude. 'drivable' recovers "
                                  "the human's weights better offline but, with w_Γ then near 0, rides rougher in the "
                                  "closed loop, so 'selectable' is the default (docs/weights.md); 'costed' — every "
                                  "candidate with four costs (all valid ones with cost_every_candidate)"))
    drivable_sample: int = Field(
        128, ge=0, le=4096, description=("'drivable': the drivable candidates beyond the selectable ones the planner "
                                        "costs for the learner, evenly spread over the bin's candidates (0: none; "
                                        "128 recovers as all ~950 do, at an eighth of the costing)"))
    alignment: Literal["arc_length", "time"] = Field(
        "arc_length", description=("d(Γ_k, Γ̃_pre) (eq. 16) compares candidate point h with the prediction's point "
                                  "as far along its path ('arc_length') or at the same time ('time', eq. 16 "
                                  "literally). The planner's speed comes from the route's reference (no weight "
                                  "changes it), the human's from the terrain: compared in time, a speed difference "
                                  "dominates d, and w would be fitted to a speed it cannot change — so arc length "
                                  "(docs/design.md §9)"))
    objective: Literal["expected_distance", "likelihood"] = Field(
        "likelihood",
        description=("what the window's solve minimises: 'expected_distance' — eq. 18, Σ_k P_k d_k (the paper's); "
                    "'likelihood' (default) — the cross-entropy of P (eq. 19) against q = softmax(−d/σ) on the "
                    "candidates near the prediction (likelihood_loss.py): convex in w, so one minimum from any start, "
                    "and the scale Σw (the softmax's sharpness) fitted with the direction, up to max_weight. It "
                    "selects as well as eq. 18 or better and drives no differently (docs/weights.md)"))
    target_spread_m: float = Field(
        0.3, ge=0.0, le=20.0,
        description="'likelihood': σ of q = softmax(−d/σ) — a candidate σ farther from the prediction than the nearest "
                    "gets 1/e of its share; 0: the nearest alone. 0.3 m, about half the predictor's ADE (0.64 m)")
    max_weight: float = Field(
        1000.0, gt=0.0, le=1e6,
        description="'likelihood': the upper bound of each w_j (costs O(1): 1,000 makes 0.001 of cost one nat). "
                    "Where a window's frames are separated exactly by some direction, the likelihood keeps rising "
                    "as w grows along it, and this bound ends it")
    min_scale: float = Field(
        5.0, ge=0.0, le=1e6,
        description=("'likelihood': a solution whose fitted scale Σw is below this is not adopted (the planner keeps "
                    "the last weights; counted in the learner's events): a small Σw says P is nearly uniform — the "
                    "costs do not explain where the prediction goes — and its direction then means nothing, yet the "
                    "planner would follow it off the route"))
    inverse_temperature: float = Field(
        100.0, gt=0.0, le=1e4,
        description=("'expected_distance': β: the solve is over the direction ŵ of w with Σw = β, "
                    "P = softmax(−β ŵ·J) (docs/design.md §2: the magnitude of w is the softmax's inverse "
                    "temperature). Left free, the loss falls as the softmax sharpens until P is one-hot and the "
                    "bound on each w_j decides the direction. 100 (costs O(1): a candidate 0.01 dearer is 1/e as "
                    "likely) recovers known weights from their argmin frames with cosine 0.99 (tests/weights)"))
    smoothing_time_s: float = Field(
        0.0, ge=0.0, le=60.0,
        description=("τ of a low-pass between the solutions and the planner (weight_low_pass.py): "
                    "ŵ ← ŵ + (1 − e^(−Δt/τ))(ŵ_solved − ŵ); 0 (default): each solution as it comes (the paper: "
                    "'the planner always uses the latest weights'). A window's solution mostly sits on a face or "
                    "vertex of the simplex and the next one elsewhere; the low-pass steadies them and selects better "
                    "offline, but the planner's gain on the vehicle comes from weights that swing to a cost within a "
                    "second of the terrain asking for it, so it is off by default (docs/weights.md)"))
    smoothing_confidence_scale: float = Field(
        0.0, ge=0.0, le=1e6,
        description=("S: with τ > 0, a solution counts in the low-pass for c·Δt, c = Σw / (Σw + S) — the confidence "
                    "its fitted scale says ('likelihood': a sharp fit, large Σw, moves the weights, a flat one "
                    "hardly); 0 (default): c = 1"))
    smoothing_rise_time_s: float | None = Field(
        None, ge=0.0, le=60.0,
        description=("with τ > 0, the time constant of a weight the new solution raises (None, default: τ, as one "
                    "it lowers; 0: at once) — an attack / release envelope per weight, normalised to a direction: "
                    "the terrain's call for a cost (w_h at the foot of a climb) followed faster than the "
                    "alternation between vertices"))
    initial_weights: tuple[float, float, float, float] = Field(
        PAPER_WEIGHTS["base"], description="the first solve's start direction (w_h, w_r, w_Γ, w_s); later "
                                           "solves also start from the last solution (warm start)")
    max_iterations: int = Field(50, ge=1, le=10_000, description="L-BFGS-B iterations per solve")
    gradient_tolerance: float = Field(1e-6, gt=0.0, le=1.0, description="L-BFGS-B pgtol (on the mean loss, metres)")
    max_frame_age_s: float = Field(
        2.0, gt=0.0, le=60.0, description="frames older than this behind the newest leave the window (after a "
                                          "gap in planning they describe another place)")
    threaded: bool = Field(True, description="own thread (onboard, as the paper); false: solved inline (replay)")
