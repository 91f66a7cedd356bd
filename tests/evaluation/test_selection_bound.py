"""The selection bound (lab/evaluation/selection_bound.py): a search over the weight simplex, on hand-made
frames whose best single vector and per-frame reach are worked out here."""

from __future__ import annotations

import numpy as np
import pytest

from lab.evaluation.selection_bound import selection_bound, simplex_grid
from tests.evaluation.hand_made_runs import hand_made_run


def test_the_grid_covers_the_simplex():
    g = simplex_grid(0.5)
    # steps of ½ over 4 weights summing to 1: C(2 + 3, 3) = 10 vectors, each a sum of 1
    assert len(g) == 10 and np.allclose(g.sum(axis=1), 1.0)
    assert len(simplex_grid(0.05)) == 1771  # C(20 + 3, 3)
    with pytest.raises(ValueError, match="divide 1"):
        simplex_grid(0.3)


def test_one_vector_can_not_win_frames_that_need_opposite_weights():
    # base (key metric: deviation; compared: ramp's row). Three candidates with the same costs in every frame:
    # A rough, B off-route in J_Γ, C steep. Ramp's row (0.879, 0.085, 0.007, 0.028)/Σ: f_A = 0.085 + 0.007·0.2,
    # f_B = 0.007, f_C = 0.879 + 0.007·0.2 → it picks B. Frames 1, 2: A on the route (0.2 m), B 3 m, C 5 m —
    # a vector picking A is strictly better; frames 3, 4: C on the route — one picking C is. The costs are the
    # same in all frames, so one vector picks the same candidate in each: strictly better on 2 of 4 at most;
    # choosing the vector per frame, on all 4.
    a, b, c = [0.0, 1.0, 0.2, 0.0], [0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.2, 0.0]
    frames = [np.array([a, b, c])] * 5
    offsets = [np.array([0.2, 3.0, 5.0])] * 3 + [np.array([5.0, 3.0, 0.2])] * 2  # frame 0: the first solve
    rows = selection_bound([hand_made_run("base", frames, [0] * 5, offsets)])
    base = next(r for r in rows if r["scenario"] == "base")
    assert base["frames"] == 4
    assert base["single_pct"] == pytest.approx(50.0)  # 2 of 4
    assert base["per_frame_pct"] == pytest.approx(100.0)  # 4 of 4
    w = [float(x) for x in base["single_w"].strip("()").split(",")]
    f = np.array([a, b, c]) @ np.array(w)
    assert np.argmin(f) in (0, 2)  # the best single vector picks A or C (the first of a tie: argmin's), never B
