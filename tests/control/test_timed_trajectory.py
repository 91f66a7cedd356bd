"""TimedTrajectory: the constructor checks structure only; problem() names what is wrong with the contents."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from foundation.vehicle_config import VehicleLimits
from planning.timed_trajectory import TimedTrajectory, TrajectoryShapeError

LIMITS = VehicleLimits()  # max_speed 8.33 m/s


def straight(n=11, speed=4.0, dt=0.1, **override):
    t = np.arange(n) * dt
    fields = dict(t_s=t, x_m=speed * t, y_m=np.zeros(n), yaw_rad=np.zeros(n), speed_mps=np.full(n, speed))
    fields.update(override)
    return TimedTrajectory(0, **fields)


def test_a_good_plan_has_no_problem():
    traj = straight()
    assert traj.problem(LIMITS) is None
    assert traj.end_ns == 1_000_000_000  # last t_s = 10 · 0.1 s = 1 s
    assert not traj.t_s.flags.writeable


@pytest.mark.parametrize("bad, message", [
    (dict(x_m=np.zeros((11, 2))), "must be 1-D"),
    (dict(y_m=np.zeros(10)), "differ in length"),
    (dict(speed_mps=["a"] * 11), "not numeric"),
])
def test_constructor_refuses_bad_structure(bad, message):
    with pytest.raises(TrajectoryShapeError, match=message):
        straight(**bad)


def test_stamp_must_be_an_integer():
    with pytest.raises(TrajectoryShapeError, match="stamp_ns"):
        TimedTrajectory(1.5, [0, 1], [0, 1], [0, 0], [0, 0], [1, 1])


def test_each_content_problem_is_named():
    nan_y = np.zeros(11)
    nan_y[3] = np.nan
    assert "y_m is not finite at index 3" in straight(y_m=nan_y).problem(LIMITS)
    assert "1 point(s)" in TimedTrajectory(0, [0.0], [0.0], [0.0], [0.0], [0.0]).problem(LIMITS)
    t = np.arange(11) * 0.1
    t[5] = t[4]
    assert "not strictly increasing at index 5" in straight(t_s=t).problem(LIMITS)
    assert "starts before its stamp" in straight(t_s=np.arange(11) * 0.1 - 1.0).problem(LIMITS)
    # 9 m/s > 8.33 m/s cap
    assert "exceeds max_speed_mps" in straight(speed_mps=np.full(11, 9.0)).problem(LIMITS)
    assert "from the local origin" in straight(x_m=np.full(11, 2e5)).problem(LIMITS)
    # a 10 m jump in 0.1 s = 100 m/s, more than 1.2 · 8.33 + 0.5 = 10.5 m/s
    x = 4.0 * np.arange(11) * 0.1
    x[6:] += 10.0
    assert "jumps between points 5 and 6" in straight(x_m=x).problem(LIMITS)


reals = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.integers(0, 12).flatmap(lambda n: st.tuples(*[arrays(np.float64, n, elements=reals)] * 5)))
def test_problem_never_raises_and_a_clean_bill_means_usable(arrays5):
    traj = TimedTrajectory(123, *arrays5)
    problem = traj.problem(LIMITS)
    assert problem is None or isinstance(problem, str)
    if problem is None:  # the promise the tracker relies on
        assert len(traj) >= 2 and np.all(np.isfinite(np.stack(arrays5)))
        assert np.all(np.diff(traj.t_s) > 0) and np.all(np.abs(traj.speed_mps) <= LIMITS.max_speed_mps)
