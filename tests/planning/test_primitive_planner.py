"""The primitive planner: feasible plans from the shipped library, starting at the ego, making progress."""

from __future__ import annotations

import numpy as np

from planning.primitive_planner import PAPER_WEIGHTS, PrimitivePlanner
from planning.primitives.library import PrimitiveLibrary, default_library_path
from planning.route_trajectory_planner import PlannerInputs
from vehicle.config.vehicle_config import VehicleLimits

ROUTE = np.array([[0.0, 0.0], [300.0, 0.0]])


def _planner(route=ROUTE) -> PrimitivePlanner:
    lib = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    return PrimitivePlanner(lib, route, weights=PAPER_WEIGHTS["base"])


def test_replanning_from_standstill_accelerates_along_the_route():
    # Re-plan every 0.1 s from where the last plan put the vehicle 0.1 s later (ideal tracking):
    # the speed must build up (continuity), not restart from a standstill primitive each time.
    p = _planner()
    x, v, speeds = 5.0, 0.0, []
    for k in range(40):  # 4 s
        plan = p.plan(PlannerInputs(x, 0.0, 0.0, v), k * 100_000_000)
        assert plan is not None and plan.problem(VehicleLimits()) is None
        assert plan.t_s[0] == 0.0 and abs(plan.x_m[0] - x) < 1e-9 and abs(plan.y_m[0]) < 1e-9  # starts at the ego
        v = float(np.interp(0.1, plan.t_s, plan.speed_mps))
        x = float(np.interp(0.1, plan.t_s, plan.x_m))
        speeds.append(v)
    assert np.all(np.diff(speeds) >= -1e-9)  # never slows down on a straight, flat, empty route
    # The jerk-limited library reaches 1 m/s bins one per ~1.3 s: after 4 s well above 2 m/s.
    assert speeds[-1] >= 2.0 and p.last.mode == "primitives"


def test_the_stop_at_the_goal_is_the_route_planners():
    p = _planner(np.array([[0.0, 0.0], [20.0, 0.0]]))
    plan = p.plan(PlannerInputs(17.0, 0.0, 0.0, 1.0), 0)  # 3 m from the end, within v²/2a + 5 m = 5.6 m
    assert p.last.mode.startswith("stop at the goal") and plan.speed_mps[-1] == 0.0
