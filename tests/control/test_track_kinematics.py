"""Skid-steer kinematics and the curvature-keeping saturation."""

import math

import pytest

from vehicle.control.track_kinematics import saturate_tracks, tracks_from_twist, twist_from_tracks


def test_twist_to_tracks_and_back():
    # v = 2, ω = 0.5, B = 2: ω B / 2 = 0.5 -> l = 2 − 0.5 = 1.5, r = 2 + 0.5 = 2.5.
    assert tracks_from_twist(2.0, 0.5, 2.0) == pytest.approx((1.5, 2.5))
    # (1.5 + 2.5) / 2 = 2, (2.5 − 1.5) / 2 = 0.5.
    assert twist_from_tracks(1.5, 2.5, 2.0) == pytest.approx((2.0, 0.5))


def test_turn_on_the_spot():
    # v = 0, ω = −1, B = 2: l = +1, r = −1 (clockwise).
    assert tracks_from_twist(0.0, -1.0, 2.0) == pytest.approx((1.0, -1.0))


def test_within_limits_is_untouched():
    s = saturate_tracks(3.0, 5.0, 8.0, 4.0)
    assert (s.left_mps, s.right_mps, s.scale) == (3.0, 5.0, 1.0)


def test_track_over_the_cap_scales_both_and_keeps_curvature():
    # l = 6, r = 10, T = 8: k = 8 / 10 = 0.8 -> (4.8, 8.0); difference 3.2 ≤ 4.
    s = saturate_tracks(6.0, 10.0, 8.0, 4.0)
    assert (s.left_mps, s.right_mps, s.scale) == pytest.approx((4.8, 8.0, 0.8))
    # κ = 2 (r − l) / (B (r + l)) with B = 2: before 4 / 16 = 0.25, after 3.2 / 12.8 = 0.25.
    assert (s.right_mps - s.left_mps) / (s.right_mps + s.left_mps) == pytest.approx(4.0 / 16.0)


def test_difference_over_the_cap_scales_both():
    # l = 1, r = 7: difference 6 > D = 4 -> k = 4 / 6 -> (0.667, 4.667); ratio 7 : 1 kept.
    s = saturate_tracks(1.0, 7.0, 8.0, 4.0)
    assert s.right_mps - s.left_mps == pytest.approx(4.0)
    assert s.right_mps / s.left_mps == pytest.approx(7.0)


def test_both_caps_take_the_smaller_factor():
    # l = −9, r = 9: track cap k = 8/9, difference 18 · 8/9 = 16 > 4 -> k = 4 / 18; result (−2, 2).
    s = saturate_tracks(-9.0, 9.0, 8.0, 4.0)
    assert (s.left_mps, s.right_mps) == pytest.approx((-2.0, 2.0))


def test_non_finite_gives_zero_not_nan():
    s = saturate_tracks(math.nan, 1.0, 8.0, 4.0)
    assert (s.left_mps, s.right_mps, s.scale) == (0.0, 0.0, 0.0)
