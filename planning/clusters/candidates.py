"""The candidate trajectories of one planning step: what the costs read and the planner expands."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Candidates:
    """m candidates × H points in the map frame (x forward, y left, θ from +x counter-clockwise, unwrapped).

    ``primitives[k]`` = (first, second, third) library indices candidate k was cut from, −1 where no third
    primitive was needed; it starts ``start_offset_s[k]`` into the first one. ``t_s`` is the time after
    the start pose of every point.
    """

    x_m: np.ndarray  # (m, H)
    y_m: np.ndarray  # (m, H)
    theta_rad: np.ndarray  # (m, H)
    speed_mps: np.ndarray  # (m, H)
    curvature_per_m: np.ndarray  # (m, H)
    t_s: np.ndarray  # (m, H)
    primitives: np.ndarray  # (m, 3) int
    start_offset_s: np.ndarray  # (m,)
    bin: tuple[int, int]  # (speed index, curvature index) of S_i

    def __len__(self) -> int:
        return self.x_m.shape[0]

    @property
    def points(self) -> int:
        return self.x_m.shape[1]
