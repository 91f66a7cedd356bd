"""The costs choose (``[planner] selection = "costs"``): before eq. 15 only what must never be driven is
filtered, and the four costs choose among everything else — progress and speed included.

The paper selects the least-cost primitive of the ego's clusters (§4.3.3) and names no filter. The stage
cascade (planning/candidate_stages.py, ``selection = "stages"``) added six: with progress and a corridor
among them, a median of 7–18 of ~700 candidates were left for the weights, and the speed was the
reference's whatever the weights. Here the filters keep, in order:

1. ``drivable`` — the start speed within half a speed bin of the closest, and no track straddling a cross
   slope beyond the roll limit (candidate_stages.drivable);
2. ``on_map`` — no point off the map stack (a point off it reads the edge cell: its costs would be made up);
3. ``clear`` — no point on an obstacle cell of M_o, where the layers carry one and the planner is asked to
   (``PrimitivePlanner(obstacle_filter=True)``; off by default: M_o's ε > 0.3 m per 0.5 m cell marks the 35°
   wave flanks of ``undulate``, which the vehicle drives, and as a filter it kept the vehicle standing at that
   scenario's start for the whole 120 s — the paper reads M_o only through M_f, the network's input);
4. ``short_of_goal`` — the goal within reach: no point past the finish line (through the goal, across the
   route's last direction) by more than GOAL_TOLERANCE_M, or where every candidate crosses it, those that
   cross it least.

Each filter prefers (candidate_stages.prefer): where none passes, it keeps what is left, so a plan exists
while any candidate is valid — but the roll limit, where none is within it, keeps only the least-rolling
(candidate_stages.within_roll_limit). Progress, the reference speed, the stop at the goal and the corridor are
costs: J_Γ against the timed reference at the same time steps (planning/costs/deviation_in_time.py).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from planning.candidate_stages import GOAL_TOLERANCE_M, StageContext, drivable, prefer

OBSTACLE_LEVEL = 0.5  # M_o is 0 / 1; a point whose bilinear sample of it exceeds this is on an obstacle


def on_map(alive: np.ndarray, ctx: StageContext) -> np.ndarray:
    """No point of the candidate off the map stack."""
    return prefer(alive, ~ctx.candidates.sampler.outside.any(axis=1))


def clear_of(obstacle: np.ndarray | None) -> Callable[[np.ndarray, StageContext], np.ndarray]:
    """The ``clear`` filter on M_o (in the start frame); None (layers without M_o): keeps all."""
    def clear(alive: np.ndarray, ctx: StageContext) -> np.ndarray:
        if obstacle is None or not np.any(obstacle):
            return alive
        hit = ctx.candidates.sampler.sample(np.asarray(obstacle, dtype=np.float64)) > OBSTACLE_LEVEL
        return prefer(alive, ~hit.any(axis=1))
    return clear


def short_of_goal(alive: np.ndarray, ctx: StageContext) -> np.ndarray:
    """The goal within reach: nothing past the finish line by more than GOAL_TOLERANCE_M (or the least)."""
    if not ctx.goal_in_reach:
        return alive
    c, g, d = ctx.candidates, ctx.goal_xy_m, ctx.finish_direction
    past = ((c.x_m - g[0]) * d[0] + (c.y_m - g[1]) * d[1]).max(axis=1)
    return prefer(alive, past <= max(GOAL_TOLERANCE_M, np.min(past[alive], initial=np.inf)))


def run_hard_filters(alive: np.ndarray, ctx: StageContext, obstacle: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """(drivable, selectable): the candidates the ``drivable`` filter keeps, and those every filter keeps."""
    drivable_rows = alive = drivable(alive, ctx)
    for hard_filter in (on_map, clear_of(obstacle), short_of_goal):
        alive = hard_filter(alive, ctx)
    return drivable_rows.copy(), alive
