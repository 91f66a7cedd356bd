"""build_library on a small configuration (tests/primitives/conftest.py SMALL, 24 problems, tracked)."""

import math

import numpy as np
import pytest

from lab.primitive_build.build import FEASIBLE, INFEASIBLE, build_library
from tests.primitives.conftest import SMALL


def _outcome(report, name):
    (o,) = [o for o in report.outcomes if o.name == name]
    return o


def test_every_problem_has_exactly_one_outcome(small_build):
    lib, report = small_build
    assert [o.index for o in report.outcomes] == list(range(24))  # 2 speeds × 2 curvatures × 6 behaviours
    assert report.feasible_count + len(report.infeasible) + len(report.unverified) == 24
    assert report.unverified == ()
    np.testing.assert_array_equal(lib.feasible, [o.status == FEASIBLE for o in report.outcomes])


@pytest.mark.parametrize("name, reason", [
    ("accelerate@v=4.00m/s,k=+0.00/m", "no speed bin above 4.00 m/s"),
    ("turn_left@v=0.00m/s,k=+0.10/m", "no curvature bin left of +0.100 1/m"),
    ("turn_right@v=4.00m/s,k=+0.00/m", "no curvature bin right of +0.000 1/m"),
    ("shift_left@v=0.00m/s,k=+0.00/m", "a lateral shift needs speed"),
    # on the 0.1 1/m arc the outer track accelerates (1 + B'κ) = 1.111 times the mean: |a| ≤ 1.5 / 1.111
    # = 1.35 m/s², and 30 jerk-limited samples shed at most 0.1 s · (0.5 + 1.0 + 26 · 1.35 + 1.0 + 0.5)
    # = 3.81 m/s < 4 m/s: IPOPT finds no solution
    ("stop@v=4.00m/s,k=+0.10/m", "IPOPT: "),
    ("accelerate@v=0.00m/s,k=+0.10/m", "IPOPT: "),  # the same bound the other way: 0 → 4 m/s on the arc
])
def test_infeasible_problems_are_reported_by_name(small_build, name, reason):
    lib, report = small_build
    o = _outcome(report, name)
    assert o.status == INFEASIBLE and reason in o.reason
    assert not lib.feasible[o.index] and np.all(np.isnan(lib.states[o.index]))
    assert f"infeasible {name}: {o.reason}" in report.summary()


def test_feasible_ones_and_times(small_build):
    lib, report = small_build
    # straight, the same stop is feasible: 0.1 s · (0.5 + 1.0 + 26 · 1.5 + 1.0 + 0.5) = 4.2 m/s ≥ 4 m/s
    for name in ("keep@v=4.00m/s,k=+0.10/m", "stop@v=0.00m/s,k=+0.00/m", "accelerate@v=0.00m/s,k=+0.00/m",
                 "turn_left@v=4.00m/s,k=+0.00/m", "stop@v=4.00m/s,k=+0.00/m"):
        assert _outcome(report, name).status == FEASIBLE, name
    posed = [o for o in report.outcomes if o.solver_status != "not posed"]
    times = report.solve_times_s()
    assert len(times) == len(posed) and np.all(times > 0)


def test_keep_is_the_arc_and_accelerate_reaches_the_next_bin(small_build):
    lib, report = small_build
    keep = lib.states[_outcome(report, "keep@v=4.00m/s,k=+0.10/m").index]
    # s = 12 m, θ = 1.2 rad: x = sin 1.2 / 0.1 = 9.3204 m, y = (1 − cos 1.2) / 0.1 = 6.3764 m
    np.testing.assert_allclose(keep[-1, :3], [math.sin(1.2) / 0.1, (1 - math.cos(1.2)) / 0.1, 1.2], atol=1e-4)
    acc = lib.states[_outcome(report, "accelerate@v=0.00m/s,k=+0.00/m").index]
    assert acc[-1, 3] == pytest.approx(4.0, abs=1e-5)  # 0 → 4 m/s (the next bin) in 3 s
    # the problem is symmetric under t → T − t, v → 4 − v (and strictly convex), so the optimal speed profile
    # is point-symmetric about (1.5 s, 2 m/s): mean speed 2 m/s, distance 2 · 3 = 6 m, straight ahead
    np.testing.assert_allclose(acc[-1, :3], [6.0, 0.0, 0.0], atol=1e-4)
    assert np.all(np.diff(acc[:, 3]) >= -1e-6)  # never slows down


def test_build_is_deterministic_regardless_of_workers(small_build):
    lib1, report1 = small_build
    lib2, report2 = build_library("tracked", SMALL, workers=2, progress=False)
    for name in ("states", "controls", "start_bin", "end_bin", "behaviour", "feasible"):
        np.testing.assert_array_equal(getattr(lib1, name), getattr(lib2, name), err_msg=name)  # NaN == NaN here
    assert [(o.name, o.status, o.reason) for o in report1.outcomes] == \
           [(o.name, o.status, o.reason) for o in report2.outcomes]


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="unknown vehicle 'hover'"):
        build_library("hover", SMALL)
    with pytest.raises(ValueError, match="workers must be ≥ 1, got 0"):
        build_library("tracked", SMALL, workers=0)
