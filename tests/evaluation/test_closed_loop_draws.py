"""`offroad eval closedloop --draws N` (lab/evaluation/closed_loop_draws.py): each planner over the terrain
draws with a bootstrap interval, and the adaptive planner against each fixed row paired by draw — better,
worse or a tie — on rows whose arithmetic is worked out here."""

from __future__ import annotations

import pytest

from lab.evaluation.closed_loop_draws import compare, draw_summary, mean_interval
from lab.evaluation.closed_loop_eval import Drive, drive_name


def _row(planner: str, draw: int, value: float, goal: bool = True, scenario: str = "ramp", stops: int = 0) -> dict:
    return {"scenario": scenario, "planner": planner, "draw": draw, "goal_reached": goal, "safety_stops": stops,
            "rms_vertical_accel_mps2": value, "mean_deviation_m": value}


def test_the_mean_over_the_draws_has_an_interval_around_it():
    m = mean_interval([1.0, 2.0, 3.0, 4.0])
    assert m.mean == pytest.approx(2.5)  # (1 + 2 + 3 + 4) / 4
    assert 1.0 <= m.low < 2.5 < m.high <= 4.0  # a resampled mean lies within the values' range
    assert mean_interval([2.0]).mean == 2.0 and mean_interval([2.0]).low != mean_interval([2.0]).low  # NaN: one draw


def test_paired_by_draw_a_constant_lead_is_better_even_where_the_draws_spread_widely():
    # the terrain draws differ by 1 … 8 m/s², adaptive is 0.1 below the fixed row on every one: the paired
    # difference is exactly −0.1 with a zero-width interval — better, though the two means' intervals overlap
    fixed = {k: _row("fixed:base", k, float(v)) for k, v in enumerate([1, 3, 5, 8])}
    adaptive = {k: _row("adaptive", k, float(v) - 0.1) for k, v in enumerate([1, 3, 5, 8])}
    verdict, d, shared = compare(adaptive, fixed, "rms_vertical_accel_mps2")
    assert verdict == "better" and shared == 4
    assert d.mean == pytest.approx(-0.1) and d.high == pytest.approx(-0.1)
    mixed = {k: _row("adaptive", k, float(v) + (0.2 if k % 2 else -0.2)) for k, v in enumerate([1, 3, 5, 8])}
    assert compare(mixed, fixed, "rms_vertical_accel_mps2")[0] == "tie"  # ±0.2 alternating: the interval holds 0
    worse = {k: _row("adaptive", k, float(v) + 0.3) for k, v in enumerate([1, 3, 5, 8])}
    assert compare(worse, fixed, "rms_vertical_accel_mps2")[0] == "worse"


def test_a_missed_goal_counts_against_whatever_the_metric_says():
    fixed = {k: _row("fixed:base", k, 5.0) for k in range(3)}
    adaptive = {0: _row("adaptive", 0, 1.0), 1: _row("adaptive", 1, 1.0, goal=False), 2: _row("adaptive", 2, 1.0)}
    assert compare(adaptive, fixed, "rms_vertical_accel_mps2")[0] == "worse (fewer goals)"
    assert compare(fixed, adaptive, "rms_vertical_accel_mps2")[0] == "better (more goals)"


def test_the_summary_names_the_best_fixed_row_and_the_base_row():
    rows = [_row("adaptive", k, 2.0 + 0.01 * k) for k in range(3)]
    rows += [_row("fixed:base", k, 3.0 + 0.01 * k, stops=1 if k == 0 else 0) for k in range(3)]
    rows += [_row("fixed:ramp", k, 1.0 + 0.02 * k) for k in range(3)]
    md, verdicts = draw_summary(rows)
    # fixed:ramp has the lowest mean (1.02): adaptive (2.01) is 0.99 above it on every draw — worse; against
    # fixed:base (3.01) 1.0 below on every draw — better
    assert verdicts == ["closed loop ramp over 3 draws: adaptive reached 3 goals, 0 safety stops, 0 of 0 weight "
                        "solves refused; against the best fixed row (fixed:ramp) worse; against fixed:base better"]
    assert "| fixed:base | 3 | 3 | 1 |" in md and "lower is better" in md


def test_each_draw_is_a_drive_of_its_own_name():
    first, later = (Drive("ramp", "fixed:base", {}, 10.0, None, draw=k) for k in (0, 3))
    assert drive_name(first) == "ramp__fixed_base" and drive_name(later) == "ramp__fixed_base__draw3"
    costs = Drive("ramp", "fixed:base", {}, 10.0, None, selection="costs", draw=3)
    assert drive_name(costs) == "ramp__fixed_base__draw3__costs"  # a resume never takes another selection's drive


def test_a_refused_solve_is_named_by_its_cause():
    from planning.weights.weight_solver import REFUSAL_CAUSES, refusal_cause

    # the reasons WeightSolver.solve writes, each to one cause
    assert refusal_cause("not confident: the fitted scale Σw = 2.1 is below min_scale 5") == "not confident"
    assert refusal_cause("ended worse than it started (0.5 nats > 0.4 nats)") == "ended worse"
    assert refusal_cause("non-finite solution or no direction left") == "no direction"
    assert refusal_cause("L-BFGS-B failed: ValueError: x") == "optimiser failed"
    assert len(REFUSAL_CAUSES) == 4
