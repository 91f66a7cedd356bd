"""The side slope along a route: the roll the terrain imposes on a vehicle driving it, checked against the
planner's roll limit before a drive.

At each point of the route, every ``step_m`` along it, the heights under the two tracks are read from the
DEM — ``track_gauge_m / 2`` either side of the route, across its direction — and the roll is
``atan(|h_left − h_right| / track_gauge_m)``: the DEM's gradient across the route direction, taken over
the vehicle's own track width, as the primitive planner's roll limit reads M_h under the two tracks
(planning/candidate_stages.py). A route whose roll exceeds the limit anywhere cannot be driven along it: the
planner refuses the candidates there and the drive ends in a stop or a detour, so it is told before the drive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim_bridge.terrain.heightmap import Heightmap


@dataclass(frozen=True)
class SideSlopes:
    """The roll across the route at points ``along_m`` metres along it (world x, y)."""

    along_m: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    roll_deg: np.ndarray


def route_side_slopes(heightmap: Heightmap, route_xy_m: np.ndarray, track_gauge_m: float,
                      step_m: float = 1.0) -> SideSlopes:
    """The roll across the route every ``step_m`` (module docstring); points whose tracks leave the DEM are
    read at its edge."""
    route = np.asarray(route_xy_m, dtype=np.float64)
    seg = np.diff(route, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    starts = np.concatenate([[0.0], np.cumsum(seg_len)])
    along = np.arange(0.0, starts[-1] + 1e-9, step_m)
    k = np.clip(np.searchsorted(starts, along, side="right") - 1, 0, len(seg) - 1)
    u = seg[k] / seg_len[k, None]  # the route's direction at each point
    p = route[k] + u * (along - starts[k])[:, None]
    n = np.column_stack([-u[:, 1], u[:, 0]]) * (track_gauge_m / 2.0)  # to the left track
    left = heightmap.height_at(p[:, 0] + n[:, 0], p[:, 1] + n[:, 1])
    right = heightmap.height_at(p[:, 0] - n[:, 0], p[:, 1] - n[:, 1])
    roll = np.rad2deg(np.arctan(np.abs(left - right) / track_gauge_m))
    return SideSlopes(along, p[:, 0], p[:, 1], roll)


def side_slope_report(heightmap: Heightmap, route_xy_m: np.ndarray, track_gauge_m: float,
                      max_roll_deg: float) -> str | None:
    """One line naming where the route's side slope exceeds ``max_roll_deg`` and how steep it is (the worst
    point, and the stretches beyond the limit); None where it never does."""
    s = route_side_slopes(heightmap, route_xy_m, track_gauge_m)
    over = s.roll_deg > max_roll_deg
    if not over.any():
        return None
    worst = int(np.argmax(s.roll_deg))
    edges = np.flatnonzero(np.diff(np.concatenate([[0], over.astype(np.int8), [0]])))
    stretches = [(s.along_m[a], s.along_m[b - 1]) for a, b in zip(edges[::2], edges[1::2])]
    shown = ", ".join(f"{a:.0f}–{b:.0f} m" for a, b in stretches[:3]) + (
        f" and {len(stretches) - 3} more" if len(stretches) > 3 else "")
    return (f"the route crosses a {s.roll_deg[worst]:.1f}° side slope at ({s.x_m[worst]:.1f}, {s.y_m[worst]:.1f}) m, "
            f"{s.along_m[worst]:.0f} m along it, beyond the planner's roll limit of {max_roll_deg:.1f}° "
            f"(across the {track_gauge_m:.2f} m track gauge); beyond it along {shown} of its "
            f"{s.along_m[-1]:.0f} m")
