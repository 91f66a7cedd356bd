"""The slope of the ground under a standing vehicle, read from its own attitude, and the roll a turn on the
spot would meet on it.

A vehicle on its tracks lies on the ground plane under it, so its roll φ and pitch θ (ZYX: R_world_body =
Rz(ψ) Ry(θ) Rx(φ), x forward, y left, z up) give that plane: the body's z axis in the heading frame is
n = (sin θ cos φ, −sin φ, cos θ cos φ), and the plane's gradient (dz per metre forward, left) is
g = (−n_f, −n_l) / n_z = (−tan θ, tan φ / cos θ). Facing Δ away from the present heading, the left
direction is (−sin Δ, cos Δ) and the cross slope — dz per horizontal metre across the tracks, as the half
gauges across M_h read it — is |tan θ sin Δ + tan φ cos Δ / cos θ|. It is the roll's tangent where the
vehicle is level fore and aft, and larger where it is pitched: at 20° of pitch a 15° limit acts from ~14.1°
of roll, on the safe side.

Why not M_h alone: the LiDAR sees no ground under the vehicle (its minimum range and the body's shadow), so
M_h there is filled from coarser cells — piecewise constant over several metres — and a turn on the spot read
on it met ~0° of cross slope where the vehicle rolled through 19.9° (a DEM route forced across a 20° slope).
The attitude is measured where the map is blind.
"""

from __future__ import annotations

import numpy as np


def cross_slope_turning(roll_rad: float, pitch_rad: float, turn_rad: np.ndarray) -> np.ndarray:
    """The cross slope (dz per metre across the tracks) of the plane under the vehicle when it faces
    ``turn_rad`` (array) away from its present heading (module docstring); at ``turn_rad`` = 0, tan φ / cos θ."""
    d = np.asarray(turn_rad, dtype=np.float64)
    return np.abs(np.tan(pitch_rad) * np.sin(d) + np.tan(roll_rad) / np.cos(pitch_rad) * np.cos(d))
