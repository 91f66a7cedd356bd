"""selection = "costs" (planning/hard_filters.py): the primitive planner's weights choose among hundreds of
candidates, and the speed with them — on the shipped tracked library, with ideal tracking."""

from __future__ import annotations

import numpy as np
import pytest

from foundation.vehicle_config import VehicleLimits
from perception.grid_geometry import GridGeometry
from perception.map_config import GridConfig
from planning.costs import CostLayers, total_cost
from planning.planner import PlannerInputs
from planning.primitive_planner import PrimitivePlanner
from planning.primitives.library import PrimitiveLibrary, default_library_path

ROUTE = np.array([[0.0, 0.0], [300.0, 0.0]])
EQUAL = (0.25, 0.25, 0.25, 0.25)
HEIGHT_FIRST = (0.8, 0.05, 0.1, 0.05)


@pytest.fixture(scope="module")
def shared():
    lib = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    return lib, PrimitivePlanner(lib, ROUTE).clusters


def _planner(shared, weights, selection="costs", route=ROUTE, **kw) -> PrimitivePlanner:
    lib, clusters = shared
    return PrimitivePlanner(lib, route, weights=weights, clusters=clusters, selection=selection, **kw)


def _ramp(start_x_m: float, slope: float) -> CostLayers:
    """M_h flat up to ``start_x_m`` ahead of the ego, then rising at ``slope``; M_r zero (the ego's frame)."""
    g = GridGeometry.from_config(GridConfig())
    x, _ = g.centres_xy
    return CostLayers(g, np.clip(x - start_x_m, 0.0, None) * slope, np.zeros(g.shape))


def _distance(plan) -> float:
    return float(np.hypot(plan.x_m[-1] - plan.x_m[0], plan.y_m[-1] - plan.y_m[0]))


def test_the_weights_choose_among_hundreds_of_candidates(shared):
    # cruising at 3 m/s on flat ground: the bin holds m = 1,000 (ClusterConfig.max_candidates), each starting
    # within half a speed bin of 3 m/s and all on the map, so the hard filters keep all 1,000; the stages'
    # progress filter (within 15 % of the reference's 27.5 m) and corridor leave 131
    flat = _ramp(1e3, 0.0)
    costs, stages = _planner(shared, EQUAL), _planner(shared, EQUAL, "stages")
    for p in (costs, stages):
        p.plan(PlannerInputs(10.0, 0.0, 0.0, 3.0, maps=flat), 0)
    selectable = lambda p: int(np.isfinite(p.last.total).sum())  # noqa: E731
    assert costs.last.candidates == stages.last.candidates == 1000
    assert selectable(costs) == 1000 and selectable(stages) <= 0.2 * 1000, (selectable(costs), selectable(stages))
    assert costs.last.costed == selectable(costs)  # every selectable one is costed


def test_a_larger_height_weight_climbs_slower(shared):
    # A 16.7° ramp (slope 0.3) from 6 m ahead, at 2 m/s. J_h is the mean |slope| over the candidate's 61
    # timed points: the faster a candidate, the more of its points lie on the ramp (~0.3 each), while J_Γ in
    # time charges it for every metre it falls behind the reference (24 m in 6 s here). Equal weights keep
    # the reference's pace; w_h = 0.8 against w_Γ = 0.1 gives that lag up to buy a flatter horizon.
    ramp = _ramp(6.0, 0.3)
    state = PlannerInputs(10.0, 0.0, 0.0, 2.0, maps=ramp)
    equal, height = _planner(shared, EQUAL), _planner(shared, HEIGHT_FIRST)
    fast, slow = equal.plan(state, 0), height.plan(state, 0)
    assert fast.problem(VehicleLimits()) is None and slow.problem(VehicleLimits()) is None
    reference = equal.last.reference_distance_m
    assert _distance(fast) == pytest.approx(reference, rel=0.1)  # on the reference's pace
    assert _distance(slow) < 0.5 * _distance(fast) and slow.speed_mps.mean() < 0.5 * fast.speed_mps.mean()
    # each is the least f = w·J (+ the continuity term) under its own weights: equal's fast choice costs more
    # than the slow one under the height-first weights, and the other way round
    k_fast, k_slow = equal.last.chosen, height.last.chosen
    f_height = total_cost(height.last.costs[[k_fast, k_slow]], HEIGHT_FIRST)
    f_equal = total_cost(equal.last.costs[[k_fast, k_slow]], EQUAL)
    assert f_height[1] < f_height[0] and f_equal[0] < f_equal[1]
    # the stages choose the speed by the reference whatever the weights: the same distance with both
    stage_plans = [_planner(shared, w, "stages").plan(state, 0) for w in (EQUAL, HEIGHT_FIRST)]
    assert _distance(stage_plans[0]) == pytest.approx(_distance(stage_plans[1]), rel=0.1)


def test_it_drives_to_the_goal_and_stops_there(shared):
    # an 80 m route from a standstill, flat: the reference's speed profile stops at the goal; progress and
    # the stop are costs (J_Γ in time), the finish line the only goal filter
    goal = np.array([80.0, 0.0])
    p = _planner(shared, (0.184, 0.377, 0.167, 0.272), route=np.array([[0.0, 0.0], goal]))
    x, y, yaw, v = 0.0, 0.0, 0.0, 0.0
    for k in range(600):  # 60 s; the reference takes ~22 s
        plan = p.plan(PlannerInputs(x, y, yaw, v), k * 100_000_000)
        assert plan is not None and plan.problem(VehicleLimits()) is None
        x, y, yaw, v = (float(np.interp(0.1, plan.t_s, a)) for a in (plan.x_m, plan.y_m, plan.yaw_rad, plan.speed_mps))
        if v < 1e-3 and k > 10:
            break
    assert np.hypot(x - goal[0], y - goal[1]) < 2.0 and v < 1e-3, (x, y, v, k)  # the demo's goal radius: 2 m
    assert x <= goal[0] + 0.5  # never past the finish line by more than GOAL_TOLERANCE_M


def test_with_the_costs_choosing_the_learner_compares_in_time_unless_told_otherwise():
    # eq. 16 at the same time step (the paper's form) where the weights set the speed; a file naming an
    # alignment keeps it; the stage cascade keeps the arc-length default
    from planning.weights.weight_config import WeightConfig
    from vehicle.runtime.build import learner_config
    from vehicle.runtime.runtime_config import PlannerConfig

    assert learner_config(PlannerConfig(selection="costs")).alignment == "time"
    assert learner_config(PlannerConfig(selection="stages")).alignment == "arc_length"
    told = PlannerConfig(selection="costs", learner=WeightConfig(alignment="arc_length"))
    assert learner_config(told).alignment == "arc_length"
    with pytest.raises(ValueError, match="selection"):
        PrimitivePlanner(None, ROUTE, selection="corridor")
