"""ruckig velocity-interface retimer: limits respected, arrival at the time ruckig's profile predicts."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from ruckig import Result

from foundation.vehicle_config import VehicleLimits
from vehicle.control.track_speed_retimer import TrackSpeedRetimer

LIMITS = VehicleLimits()  # a = 1.5 m/s², j = 5 m/s³, T = 8.33 m/s
DT = 0.01


def run(retimer, left, right, max_cycles=2000):
    outs = []
    for _ in range(max_cycles):
        outs.append(retimer.step(left, right))
        if outs[-1].result == Result.Finished:
            break
    return outs


def test_zero_to_8_arrives_at_v_over_a_plus_a_over_j():
    # Jerk up for a/j = 0.3 s (Δv = a²/2j = 0.225), constant a, jerk down 0.3 s (0.225): 8 ≥ a²/j = 0.45,
    # so a is reached and T = v/a + a/j = 8/1.5 + 1.5/5 = 5.3333 + 0.3 = 5.6333 s -> Finished at cycle
    # ceil(563.33) = 564.
    outs = run(TrackSpeedRetimer(LIMITS, DT), 8.0, 8.0)
    assert len(outs) == 564 and outs[-1].result == Result.Finished
    assert outs[-2].result == Result.Working
    assert outs[-1].left_mps == pytest.approx(8.0, abs=1e-9)
    v = np.array([o.left_mps for o in outs])
    a = np.array([o.left_accel_mps2 for o in outs])
    assert np.max(np.abs(np.diff(v, prepend=0.0))) <= 1.5 * DT + 1e-9  # a·dt = 0.015 m/s per cycle
    assert np.max(np.abs(a)) <= 1.5 + 1e-9
    assert np.max(np.abs(np.diff(a, prepend=0.0))) <= 5.0 * DT + 1e-9  # j·dt = 0.05 m/s² per cycle
    # mid-way (t = 2.8 s) it is in the constant-accel phase: v = 0.225 + 1.5 (2.8 − 0.3) = 3.975
    assert v[279] == pytest.approx(3.975, abs=1e-6)


def test_small_step_never_reaches_a_max():
    # 0 -> 0.2 < a²/j = 0.45: triangular accel, peak √(v j) = √1 = 1 m/s², T = 2 √(v / j) = 0.4 s -> 40 cycles.
    outs = run(TrackSpeedRetimer(LIMITS, DT), 0.2, 0.2)
    assert len(outs) == 40
    assert max(o.left_accel_mps2 for o in outs) == pytest.approx(1.0, abs=0.05)


def test_phase_synchronisation_keeps_the_track_ratio():
    # (0, 0) -> (8, 4): both scaled copies of one profile, l / r = 2 all the way, both arrive at once.
    outs = run(TrackSpeedRetimer(LIMITS, DT), 8.0, 4.0)
    ratios = [o.left_mps / o.right_mps for o in outs]
    assert ratios == pytest.approx([2.0] * len(outs), rel=1e-9)
    assert len(outs) == 564  # the slower track (8 m/s) sets the duration


def test_reset_starts_from_a_state():
    r = TrackSpeedRetimer(LIMITS, DT)
    r.reset(3.0, -2.0)
    assert r.velocity_mps == (3.0, -2.0) and r.acceleration_mps2 == (0.0, 0.0)
    with pytest.raises(ValueError, match="finite"):
        r.reset(math.nan, 0.0)


def test_non_finite_and_huge_targets_are_counted():
    r = TrackSpeedRetimer(LIMITS, DT)
    r.reset(2.0, 2.0)
    out = r.step(math.nan, 1e308)
    assert r.rejected_targets == 1 and r.clamped_targets == 1
    # NaN -> target 0: left slows, 1e308 -> +8.33: right speeds up; first step of jerk j: Δv = j dt²/6 ≈ 8.3e−5
    assert out.left_mps < 2.0 < out.right_mps
    assert all(math.isfinite(v) for v in (out.left_mps, out.right_mps, out.left_accel_mps2, out.right_accel_mps2))


def test_ruckig_error_holds_and_decelerates():
    # j = 1e−300 is a valid VehicleLimits value, but ruckig cannot plan with it (Result.Error): each cycle the
    # speed drops by a·dt = 1.5 · 0.01 = 0.015 m/s toward zero, counted.
    r = TrackSpeedRetimer(VehicleLimits(max_jerk_mps3=1e-300), DT)
    r.reset(1.0, -0.5)
    out = r.step(5.0, 5.0)
    assert out.result == Result.Error and r.errors == 1
    assert (out.left_mps, out.right_mps) == pytest.approx((0.985, -0.485))
    assert (out.left_accel_mps2, out.right_accel_mps2) == pytest.approx((-1.5, 1.5))
    for _ in range(200):  # 1.0 / 0.015 = 66.7 cycles to zero
        out = r.step(5.0, 5.0)
    assert (out.left_mps, out.right_mps) == (0.0, 0.0)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.lists(st.tuples(st.floats(allow_nan=True, allow_infinity=True), st.floats(allow_nan=True, allow_infinity=True)),
                min_size=1, max_size=60))
def test_any_targets_keep_the_limits(targets):
    r = TrackSpeedRetimer(LIMITS, DT)
    prev_v, prev_a = (0.0, 0.0), (0.0, 0.0)
    for left, right in targets:
        for _ in range(5):
            out = r.step(left, right)
            v, a = (out.left_mps, out.right_mps), (out.left_accel_mps2, out.right_accel_mps2)
            assert all(math.isfinite(x) for x in v + a)
            assert max(abs(x) for x in v) <= LIMITS.max_track_speed_mps + 1e-9
            assert max(abs(x - y) for x, y in zip(v, prev_v)) <= 1.5 * DT + 1e-9
            assert max(abs(x) for x in a) <= 1.5 + 1e-9
            assert max(abs(x - y) for x, y in zip(a, prev_a)) <= 5.0 * DT + 1e-9
            prev_v, prev_a = v, a
