"""Planar rigid transforms of trajectory states [x, y, θ, v, κ] (v and κ are frame-free)."""

from __future__ import annotations

import numpy as np


def place_at(states: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """``states`` (..., N, 5) given in a frame at ``pose`` = (x, y, θ) (... , 3): the states in the outer frame."""
    s = np.array(states, dtype=np.float64)
    x0, y0, th0 = (np.asarray(pose, dtype=np.float64)[..., k, None] for k in range(3))
    c, sn = np.cos(th0), np.sin(th0)
    x, y = s[..., 0].copy(), s[..., 1].copy()
    s[..., 0] = x0 + c * x - sn * y
    s[..., 1] = y0 + sn * x + c * y
    s[..., 2] += th0
    return s


def relative_to(states: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """The inverse of ``place_at``: ``states`` (..., N, 5) expressed in the frame at ``pose`` (..., 3)."""
    s = np.array(states, dtype=np.float64)
    x0, y0, th0 = (np.asarray(pose, dtype=np.float64)[..., k, None] for k in range(3))
    c, sn = np.cos(th0), np.sin(th0)
    dx, dy = s[..., 0] - x0, s[..., 1] - y0
    s[..., 0] = c * dx + sn * dy
    s[..., 1] = -sn * dx + c * dy
    s[..., 2] -= th0
    return s
