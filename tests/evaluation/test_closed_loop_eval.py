"""`offroad eval closedloop`: the rank of the adaptive drive on each scenario's key metric, the report,
and what is refused before anything drives (the drives themselves run in `eval all`'s end-to-end test)."""

from __future__ import annotations

import pytest

from lab.evaluation.closed_loop_eval import (adaptive_rank, adaptive_ties, all_planners, closed_loop_report,
                                            run_closed_loop)
from sim_bridge.sim_config import SimConfig


def _row(scenario, planner, goal, deviation=1.0, accel=1.0):
    return {"scenario": scenario, "planner": planner, "goal_reached": goal, "time_to_goal_s": 30.0 if goal else None,
            "distance_m": 60.0, "mean_deviation_m": deviation, "rms_vertical_accel_mps2": accel, "max_roll_deg": 5.0,
            "max_pitch_deg": 3.0, "safety_stops": 0, "engaged_fraction": 0.95, "mean_learned_weights": None,
            "simulated_s": 30.0 if goal else 90.0, "wall_s": 40.0}


def test_adaptive_rank_counts_the_drives_that_reached_the_goal_with_a_better_key_metric():
    rows = [_row("base", "adaptive", True, deviation=0.5), _row("base", "fixed:base", True, deviation=0.4),
            _row("base", "fixed:ramp", True, deviation=0.9), _row("base", "fixed:rough", False, deviation=0.1),
            _row("ramp", "adaptive", True, accel=2.0), _row("ramp", "fixed:ramp", True, accel=2.5),
            _row("cross", "adaptive", False), _row("cross", "fixed:cross", True)]
    # base: key metric deviation; of the three that reached the goal only fixed:base (0.4 < 0.5) is better —
    # fixed:rough's 0.1 m does not count, it missed the goal → rank 2 of 3
    assert adaptive_rank(rows, "base") == (2, 3, "mean_deviation_m")
    assert adaptive_rank(rows, "ramp") == (1, 2, "rms_vertical_accel_mps2")  # 2.0 < 2.5 m/s²
    assert adaptive_rank(rows, "cross") == (None, 1, "rms_vertical_accel_mps2")


def test_a_shared_rank_is_reported_as_a_tie(tmp_path):
    rows = [_row("base", "adaptive", True, deviation=0.4), _row("base", "fixed:base", True, deviation=0.4),
            _row("base", "fixed:ramp", True, deviation=0.9)]
    # 0.4 = 0.4: no row is better (rank 1), but fixed:base is as good — said, never a bare "rank 1"
    assert adaptive_rank(rows, "base") == (1, 3, "mean_deviation_m") and adaptive_ties(rows, "base") == 1
    _, verdicts = closed_loop_report(rows, tmp_path, figures=False)
    assert verdicts == ["closed loop base: adaptive reached the goal, mean_deviation_m rank 1 of 3 planners that did "
                        "(tied with 1)"]


def test_report_writes_a_table_per_scenario_and_a_verdict_each(tmp_path):
    rows = [_row("base", "adaptive", True, deviation=0.5), _row("base", "fixed:base", True, deviation=0.4),
            _row("cross", "adaptive", False), _row("cross", "fixed:cross", True)]
    md, verdicts = closed_loop_report(rows, tmp_path, figures=True)
    assert verdicts == ["closed loop base: adaptive reached the goal, mean_deviation_m rank 2 of 2 planners that did",
                        "closed loop cross: adaptive did NOT reach the goal (1 of 1 fixed rows did)"]
    assert "**base** (key metric: mean_deviation_m)" in md and "**cross**" in md
    assert len((tmp_path / "closedloop.csv").read_text().splitlines()) == 1 + 4
    assert (tmp_path / "closedloop.png").stat().st_size > 10_000


def test_every_planner_is_adaptive_the_six_paper_rows_and_the_human():
    assert all_planners() == ["adaptive", "fixed:base", "fixed:ramp", "fixed:cross", "fixed:long_curve",
                              "fixed:undulate", "fixed:rough", "human"]


def test_the_human_is_the_reference_not_a_ranked_planner_and_its_likeness_table_follows(tmp_path):
    line = [[0.1 * k, 0.4 * k, 0.0, 4.0] for k in range(151)]  # 60 m along y = 0 at 4 m/s
    route = [[0.0, 0.0], [60.0, 0.0]]
    rows = [_row("base", "adaptive", True, deviation=0.5) | {"path": [[t, x, 1.0, v] for t, x, _, v in line]},
            _row("base", "fixed:base", True, deviation=0.6) | {"path": [[t, x, 2.0, v] for t, x, _, v in line]},
            _row("base", "human", True, deviation=0.1) | {"path": line, "route": route}]
    md, verdicts = closed_loop_report(rows, tmp_path, figures=False)
    # the human's 0.1 m deviation is the best but the human is not ranked: adaptive 0.5 < 0.6 → rank 1 of 2
    assert verdicts[0] == "closed loop base: adaptive reached the goal, mean_deviation_m rank 1 of 2 planners that did"
    # 1 m and 2 m beside the human's path, at its speed everywhere
    # one draw: closer by the mean, but no interval to say it beyond the noise; at the human's speed both: a tie
    assert verdicts[1] == ("human-likeness base: path: adaptive closest by the mean only (1.00; next fixed:base 2.00; "
                           "one draw, no interval); speed profile: adaptive tied closest with fixed:base (0.00; one "
                           "draw, no interval)")
    assert "**Human-likeness** (the paper's thesis)" in md and "| fixed:base | 1 | 2.00 |" in md
    assert "path" not in (tmp_path / "closedloop.csv").read_text().splitlines()[0].split(",")  # the paths stay out


@pytest.mark.parametrize("scenarios, planners, jobs, message", [
    (["moon"], ["adaptive"], 1, "unknown scenario"),
    (["base"], ["fixed:moon"], 1, "planner 'fixed:moon'"),
    (["base"], ["adaptive"], 0, "--jobs must be >= 1"),
])
def test_bad_requests_are_refused_before_driving(scenarios, planners, jobs, message):
    with pytest.raises(ValueError, match=message):
        run_closed_loop(scenarios, planners, SimConfig(), 10.0, jobs)


def test_a_stop_counts_once_not_on_entering_and_on_leaving_soft_stop():
    from lab.harness.demo_runner import DemoSummary

    s = DemoSummary("long_curve", "primitives", None, 90.0, 100.0, 70.0, 3.1, 31.9, 2.7, 1.2, safety_events=[
        (1_000_000_000, "transition", "DISENGAGED -> ENGAGED: engage request"),
        (30_780_000_000, "transition", "ENGAGED -> SOFT_STOP: attitude roll 25.0°, pitch 1.4° beyond the limits"),
        (33_410_000_000, "transition", "SOFT_STOP -> DISENGAGED: stopped"),
        (40_000_000_000, "transition", "DISENGAGED -> ESTOP: e-stop active")])
    # two stops: into SOFT_STOP, into ESTOP — leaving SOFT_STOP (→ DISENGAGED) is not a third
    assert len(s.safety_stops) == 2 and s.stopped_by_safety
    assert "2 safety stops" in s.line()
