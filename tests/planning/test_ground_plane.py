"""The cross slope a turn on the spot meets on the ground plane the vehicle's attitude gives
(planning/ground_plane.py), against the same plane built from scipy's ZYX rotation."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from planning.ground_plane import cross_slope_turning


def test_the_cross_slope_of_a_turn_matches_the_plane_under_the_rotated_body():
    rng = np.random.default_rng(7)
    for _ in range(200):
        roll, pitch = rng.uniform(-0.5, 0.5, 2)
        turn = rng.uniform(-np.pi, np.pi, 5)
        # the body's z axis in the heading frame (yaw 0), from scipy's intrinsic ZYX = R_z(0) R_y(θ) R_x(φ)
        n = Rotation.from_euler("ZYX", [0.0, pitch, roll]).apply([0.0, 0.0, 1.0])
        gradient = -n[:2] / n[2]  # dz per metre forward and left on the plane n · p = 0
        left = np.column_stack([-np.sin(turn), np.cos(turn)])  # the left direction after turning by Δ
        np.testing.assert_allclose(cross_slope_turning(roll, pitch, turn), np.abs(left @ gradient), atol=1e-12)


def test_the_cross_slope_reads_the_roll_ahead_and_the_pitch_across():
    # Rolled 10° and level fore-aft: facing on, tan 10°; turned 90°, the level axis lies across: 0.
    assert np.isclose(cross_slope_turning(np.deg2rad(10.0), 0.0, 0.0), np.tan(np.deg2rad(10.0)))
    assert np.isclose(cross_slope_turning(np.deg2rad(10.0), 0.0, np.pi / 2), 0.0, atol=1e-15)
    # Pitched 20° and level across: turned ±90°, the 20° slope lies across the tracks: tan 20° = 0.364.
    assert np.allclose(cross_slope_turning(0.0, np.deg2rad(-20.0), np.array([np.pi / 2, -np.pi / 2])),
                       np.tan(np.deg2rad(20.0)))
