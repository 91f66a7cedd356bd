"""The cost layers of a map stack built at an earlier ego pose, resampled into the current ego's map frame.

A map stack is built from the last LiDAR revolution in the ego footprint frame of that moment, up to
~0.1 s (0.5 m at 5 m/s) before the plan; the candidates start at the current ego. Rather than moving
the m × H candidate points into the stack's frame (and losing their prepared sampler,
prepared_candidates.py), M_h and M_r are resampled bilinearly at the current frame's cell centres —
16,384 points instead of 61,000 (bench/bench_planner.py). Cells that fall beyond the old map read its
nearest edge value (map_sampling.py). The double interpolation smooths by at most one cell's bilinear
blend, within the map's own resolution.
"""

from __future__ import annotations

import numpy as np

from planning.costs.cost_matrix import CostLayers
from planning.costs.map_sampling import BilinearSampler


def relative_pose(from_xy_yaw, to_xy_yaw) -> tuple[float, float, float]:
    """(dx, dy, dyaw) of the pose ``to`` in the frame of the pose ``from`` (both world x, y, yaw)."""
    x0, y0, yaw0 = from_xy_yaw
    x1, y1, yaw1 = to_xy_yaw
    c, s = np.cos(yaw0), np.sin(yaw0)
    wx, wy = x1 - x0, y1 - y0
    return float(c * wx + s * wy), float(-s * wx + c * wy), float(np.angle(np.exp(1j * (yaw1 - yaw0))))


def layers_in_current_frame(layers, built_at_xy_yaw, now_xy_yaw, obstacle: bool = False) -> CostLayers:
    """M_h and M_r (and M_o with ``obstacle``, where it marks any cell) of ``layers`` (built in the frame of the
    ego pose ``built_at``) on the same grid in the frame of the ego pose ``now``."""
    g = layers.geometry
    dx, dy, dyaw = relative_pose(built_at_xy_yaw, now_xy_yaw)
    x, y = g.centres_xy  # cell centres of the current frame
    c, s = np.cos(dyaw), np.sin(dyaw)
    sampler = BilinearSampler(g, c * x - s * y + dx, s * x + c * y + dy)  # … in the stack's frame
    m_o = getattr(layers, "obstacle", None) if obstacle else None
    return CostLayers(g, sampler.sample(np.asarray(layers.elevation_m)), sampler.sample(np.asarray(layers.roughness_m2)),
                      obstacle=None if m_o is None or not np.any(m_o) else sampler.sample(np.asarray(m_o, dtype=np.float64)))
