"""The simulated human's own trajectory family: Frenet lanes along the route (not our primitive library).

A human driver thinks "stay on the track", "move over 4 m to the left", "go round on the far side":
each path moves from the vehicle's current lateral offset d0 (and its heading relative to the route)
to a lane at offset d_end over a blend length L with a quintic (zero lateral slope and curvature at
both ends), then holds the lane. Points are laid out along the route's arc length at the speed the
driver will hold, every ``dt`` over the horizon, so each path is a timed trajectory comparable with
a prediction of H points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planning.route.resample import resample_route


@dataclass(frozen=True)
class RouteFrame:
    """Arc-length parametrisation of the route: position, unit tangent and left normal at s."""

    s_m: np.ndarray  # (K,)
    xy: np.ndarray  # (K, 2)
    tangent: np.ndarray  # (K, 2)

    @classmethod
    def of(cls, route_xy_m: np.ndarray, step_m: float = 0.5) -> "RouteFrame":
        grid, xy = resample_route(route_xy_m, step_m)
        t = np.gradient(xy, grid, axis=0)
        return cls(grid, xy, t / np.linalg.norm(t, axis=1, keepdims=True))

    @property
    def length_m(self) -> float:
        return float(self.s_m[-1])

    def project(self, x_m: float, y_m: float) -> tuple[float, float, float]:
        """(s, d, route heading) of the nearest route sample: arc length, signed left offset, direction."""
        k = int(np.argmin(np.hypot(self.xy[:, 0] - x_m, self.xy[:, 1] - y_m)))
        t = self.tangent[k]
        rel = np.array([x_m, y_m]) - self.xy[k]
        return float(self.s_m[k] + rel @ t), float(t[0] * rel[1] - t[1] * rel[0]), float(np.arctan2(t[1], t[0]))

    def at(self, s_m: np.ndarray, d_m: np.ndarray) -> np.ndarray:
        """World (x, y) of Frenet (s, d). Beyond the route's ends the route is extended straight along its
        end direction, so lanes stay lanes when the horizon reaches past the goal (clipped, every lane
        would collapse onto the end point and their costs stop meaning anything)."""
        s_m = np.asarray(s_m, dtype=np.float64)
        s = np.clip(s_m, 0.0, self.length_m)
        beyond = s_m - s  # < 0 before the start, > 0 past the end
        tx = np.interp(s, self.s_m, self.tangent[:, 0])
        ty = np.interp(s, self.s_m, self.tangent[:, 1])
        x = np.interp(s, self.s_m, self.xy[:, 0]) + tx * beyond
        y = np.interp(s, self.s_m, self.xy[:, 1]) + ty * beyond
        return np.stack([x - ty * d_m, y + tx * d_m], axis=-1)


@dataclass(frozen=True)
class LanePaths:
    xy: np.ndarray  # (n, H, 2) world positions at t = dt … horizon
    offset_m: np.ndarray  # (n, H) lateral offset from the route
    end_offset_m: np.ndarray  # (n,) the lane
    blend_m: np.ndarray  # (n,) the blend length


def lane_paths(frame: RouteFrame, s0_m: float, d0_m: float, heading_error_rad: float, speed_mps: float,
               offsets_m, blends_m, horizon_s: float = 6.0, dt_s: float = 0.1) -> LanePaths:
    """Every (lane, blend length) path from the state (s0, d0, heading error to the route)."""
    ends, blends = np.meshgrid(np.asarray(offsets_m, float), np.asarray(blends_m, float), indexing="ij")
    ends, blends = ends.ravel(), blends.ravel()
    t = np.arange(1, int(round(horizon_s / dt_s)) + 1) * dt_s
    ds = max(float(speed_mps), 0.1) * t  # arc length travelled (standing: 0.1 m/s so the lanes still differ)
    slope0 = np.tan(np.clip(heading_error_rad, -1.2, 1.2))  # dd/ds now
    u = np.clip(ds[None, :] / blends[:, None], 0.0, 1.0)
    # quintic from (d0, slope0·L, 0) to (d_end, 0, 0) in the normalised u = s / L
    delta = ends[:, None] - d0_m
    m0 = slope0 * blends[:, None]
    h_shape = 10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5
    slope_shape = u - 6 * u ** 3 + 8 * u ** 4 - 3 * u ** 5
    d = d0_m + delta * h_shape + m0 * slope_shape
    xy = frame.at(s0_m + ds[None, :], d)
    return LanePaths(xy, d, ends, blends)
