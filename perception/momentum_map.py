"""The ego momentum map M_u (paper §3.1 d, eqs. 6–7).

  M_u(x, y) = ζ |v| · cos∠(p, v) · (1 − |p| / |v|)          (eq. 6)
            = ζ (x v_x + y v_y) (1/|p| − 1/|v|)             (eq. 7)
with p = (x, y) the cell centre and v = (v_x, v_y) the ego velocity, both in the map frame. Eq. 6
compares a distance with a speed; the paper leaves the unit open. We divide p by the prediction
horizon T (``horizon_s``), so the momentum is zero exactly at |p| = |v| T, the distance covered in
the horizon: positive inside that radius ahead, negative beyond it and behind. At p = 0 the direction
is undefined; we take the limit along the motion, ζ|v|. Below ``min_speed_mps`` |v| is held at that
speed (along v, or +x at standstill) so the map stays finite.
"""

from __future__ import annotations

import numpy as np

from perception.map_config import MomentumConfig


def effective_velocity(velocity_xy_mps, cfg: MomentumConfig) -> np.ndarray:
    v = np.asarray(velocity_xy_mps, dtype=np.float64)
    speed = float(np.hypot(*v))
    if speed >= cfg.min_speed_mps:
        return v
    direction = v / speed if speed > 0.0 else np.array([1.0, 0.0])
    return direction * cfg.min_speed_mps


def momentum_map(centres_xy: tuple[np.ndarray, np.ndarray], velocity_xy_mps, cfg: MomentumConfig) -> np.ndarray:
    """M_u on the cell centres (eq. 7, positions in units of horizon-seconds)."""
    vx, vy = effective_velocity(velocity_xy_mps, cfg)
    x, y = centres_xy[0] / cfg.horizon_s, centres_xy[1] / cfg.horizon_s
    r = np.hypot(x, y)
    speed = float(np.hypot(vx, vy))
    with np.errstate(divide="ignore", invalid="ignore"):
        m = cfg.zeta * (x * vx + y * vy) * (1.0 / r - 1.0 / speed)
    return np.where(r > 0.0, m, cfg.zeta * speed)
