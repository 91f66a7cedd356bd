"""Human-likeness in closed loop (lab/evaluation/human_likeness.py): the path and speed-profile distances
between a planner's drive and the simulated human's, on hand-made paths whose distances are known, and the
table and verdicts over draws."""

from __future__ import annotations

import numpy as np
import pytest

from lab.evaluation.human_likeness import (distances_to_human, likeness_report, path_distance, route_progress,
                                           speed_profile_distance)

ROUTE = np.array([[0.0, 0.0], [100.0, 0.0]])


def straight(speed_mps: float, length_m: float = 100.0, y_m: float = 0.0, dt_s: float = 0.1) -> np.ndarray:
    """(t, x, y, speed) of a drive along y = y_m from x = 0 to x = length_m at a constant speed, sampled every
    dt_s or a little less (both ends are samples)."""
    t = np.linspace(0.0, length_m / speed_mps, int(np.ceil(length_m / speed_mps / dt_s)) + 1)
    return np.column_stack([t, speed_mps * t, np.full_like(t, y_m), np.full_like(t, speed_mps)])


def test_parallel_paths_2_m_apart_are_2_m_apart_and_standing_still_weighs_nothing():
    a, b = straight(3.0)[:, 1:3], straight(4.0, y_m=2.0)[:, 1:3]
    # every point of one line is 2 m from the other line, the ends included (their feet are the other's ends)
    assert path_distance(a, b) == pytest.approx(2.0, abs=1e-9)
    standing = np.vstack([np.repeat(a[:1], 300, axis=0), a])  # 30 s standing at the start first
    assert path_distance(standing, b) == pytest.approx(2.0, abs=1e-9)  # by arc length: the same path


def test_a_drive_that_stopped_halfway_pays_for_the_path_it_never_covered():
    stub, whole = straight(4.0, length_m=50.0)[:, 1:3], straight(4.0)[:, 1:3]
    # stub → whole: 0 (on it); whole → stub: its 201 points every 0.5 m, those past 50 m at x − 50:
    # 0.5·(1 + … + 100) = 2525 m over 201 points = 12.562 m; the symmetric mean ½(0 + 12.562) = 6.281 m
    assert path_distance(stub, whole) == pytest.approx(0.5 * 2525 / 201, abs=1e-6)


def test_speed_is_compared_in_the_same_place_not_at_the_same_time():
    # 3 against 4 m/s all the way: 1 m/s in every bin of progress
    assert speed_profile_distance(ROUTE, straight(3.0), straight(4.0)) == pytest.approx(1.0, abs=1e-9)
    # the same profile (2 m/s for 50 m, then 4 m/s) sampled every 0.1 s and every 0.05 s, so that no time
    # step lines up past the first: the same speeds in the same places → 0
    def two_speeds(dt):
        first = straight(2.0, 50.0, dt_s=dt)
        second = straight(4.0, 50.0, dt_s=dt)
        second[:, 0] += first[-1, 0] + dt
        second[:, 1] += 50.0 + 4.0 * dt
        return np.vstack([first, second])

    assert speed_profile_distance(ROUTE, two_speeds(0.1), two_speeds(0.05)) == pytest.approx(0.0, abs=1e-9)


def test_a_drive_that_stopped_short_pays_for_the_stretch_it_never_drove_in_speed_too():
    # the human drives 100 m at 4 m/s: bins 0–100 of progress (101); the stub the first 30 m at the same speed:
    # bins 0–30, then 0 m/s → 70 bins 4 m/s apart: RMS = 4·√(70/101) = 3.330 m/s
    stub, human = straight(4.0, length_m=30.0), straight(4.0)
    assert speed_profile_distance(ROUTE, stub, human) == pytest.approx(4.0 * np.sqrt(70 / 101), abs=1e-6)


def test_progress_is_searched_forward_so_a_route_that_comes_back_beside_itself_is_not_skipped_along():
    # out 50 m along y = 0, 5 m across, back along y = 5: a drive at y = 2.6 is nearer the way back (2.4 m)
    # than the way out (2.6 m), but it is on the way out: progress 0 → 40 m, not 105 m + (50 + 5 + 50 − x)
    hairpin = np.array([[0.0, 0.0], [50.0, 0.0], [50.0, 5.0], [0.0, 5.0]])
    x = np.linspace(0.0, 40.0, 81)
    progress = route_progress(hairpin, np.column_stack([x, np.full_like(x, 2.6)]))
    assert progress[-1] == pytest.approx(40.0, abs=0.25)  # the route sampled every 0.25 m
    assert np.all(np.diff(progress) >= 0)


def test_a_path_that_is_not_finite_is_refused_naming_the_drive():
    bad = straight(4.0)
    bad[10, 1] = np.nan
    with pytest.raises(ValueError, match=r"base / adaptive / draw 0: its path must be finite"):
        distances_to_human([_row("human", 0, straight(4.0)), _row("adaptive", 0, bad)])


def _row(planner, draw, path, goal=True):
    return {"scenario": "base", "planner": planner, "draw": draw, "goal_reached": goal,
            "path": path.tolist(), "route": ROUTE.tolist()}


def test_each_drive_is_measured_against_the_humans_drive_of_its_own_draw():
    rows = [_row("human", 0, straight(4.0)), _row("human", 1, straight(4.0, y_m=1.0)),
            _row("adaptive", 0, straight(4.0, y_m=0.5)), _row("adaptive", 1, straight(3.0, y_m=0.5)),
            _row("fixed:base", 0, straight(3.0, y_m=3.0), goal=False)]
    got = {(d["planner"], d["draw"]): d for d in distances_to_human(rows)}
    assert set(got) == {("adaptive", 0), ("adaptive", 1), ("fixed:base", 0)}  # the human is the reference
    assert got["adaptive", 0]["path_m"] == pytest.approx(0.5) and got["adaptive", 0]["speed_mps"] == pytest.approx(0.0)
    # draw 1's human drives at y = 1: 0.5 m off; 4 against 3 m/s → 1 m/s
    assert got["adaptive", 1]["path_m"] == pytest.approx(0.5) and got["adaptive", 1]["speed_mps"] == pytest.approx(1.0)
    assert got["fixed:base", 0]["path_m"] == pytest.approx(3.0)  # 3 m beside it, its goal missed or not


def test_the_report_ranks_adaptive_and_calls_a_difference_only_beyond_its_interval():
    d = []
    for k in range(8):
        wobble = 0.04 if k % 2 else 0.0
        # base: fixed:base 2 m (+ 0–0.04) farther from the human on every draw; its speed 0.05 m/s farther on
        # the mean but ±0.1 from draw to draw
        d += [{"scenario": "base", "planner": "adaptive", "draw": k, "path_m": 0.5 + 0.1 * k, "speed_mps": 0.3},
              {"scenario": "base", "planner": "fixed:base", "draw": k, "path_m": 2.5 + 0.1 * k + wobble,
               "speed_mps": 0.35 + (0.1 if k % 2 else -0.1)}]
        # ramp: fixed:ramp 0.2 + 0.01 k m closer than adaptive on every draw, and 0.1 m/s farther by speed
        d += [{"scenario": "ramp", "planner": "adaptive", "draw": k, "path_m": 1.2 + 0.02 * k, "speed_mps": 0.5},
              {"scenario": "ramp", "planner": "fixed:ramp", "draw": k, "path_m": 1.0 + 0.01 * k, "speed_mps": 0.6}]
    md, verdicts = likeness_report(d)
    rows = {line.split(" | ")[0].strip("| "): [c.strip() for c in line.strip("|").split("|")]
            for line in md.splitlines() if line.startswith("| fixed:")}
    base, ramp = rows["fixed:base"], rows["fixed:ramp"]
    # base path: adaptive − fixed:base = −2.0 or −2.04 m on every draw → the interval lies below 0: closer;
    # speed: −0.05 ± 0.1, mean −0.05 → the interval holds 0: a tie
    assert base[:2] == ["fixed:base", "8"] and base[2].startswith("2.87 [")  # 2.5 + 0.35 + 0.02
    assert base[3].startswith("-2.02 [") and base[4] == "closer" and base[5].startswith("0.35 [") and base[7] == "tie"
    assert ramp[3].startswith("0.23 [") and ramp[4] == "farther"  # 0.2 + 0.01·3.5 = 0.235 beyond 0 every draw
    # closest by the mean and beyond the interval on base's path; on its speed by the mean only (the paired
    # interval of −0.05 ± 0.1 holds 0): not counted as a win
    assert verdicts[0] == ("human-likeness base: path: adaptive closest (0.85; next fixed:base 2.87, beyond the "
                           "interval); speed profile: adaptive closest by the mean only (0.30; next fixed:base 0.35; "
                           "the interval holds 0)")
    # ramp's speed: adaptive 0.1 m/s closer on every draw — the same difference each time is its own interval
    assert verdicts[1] == ("human-likeness ramp: path: adaptive rank 2 of 2 (1.27; closest fixed:ramp 1.03); "
                           "speed profile: adaptive closest (0.50; next fixed:ramp 0.60, beyond the interval)")
    assert verdicts[2] == ("human-likeness over 2 scenarios: adaptive closest to the human beyond the interval on 1 "
                           "by path, 1 by speed profile; closest by the mean only or tied (not beyond the interval) "
                           "on 0 and 1")
