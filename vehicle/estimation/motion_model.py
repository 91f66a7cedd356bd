"""The state and its motion model: a planar unicycle with constant speed and yaw rate between samples.

State s = [x_m, y_m, yaw_rad, v_mps, yaw_rate_radps, gyro_bias_radps, track_slip] of the vehicle
reference point in the world frame (local UTM, ENU). v is the ground-plane speed along the heading;
yaw_rate is the rate of the world yaw angle; gyro_bias is the bias of the yaw rate derived from the
gyro; track_slip is the fraction by which the tracks' mean belt speed exceeds the ground speed (a few
per cent, more in turns and on loose ground). Slip is a state, not white noise, because it is a
correlated error: at 5 m/s a 3 % slip is 0.75 m over a 5 s GNSS outage, and only a state lets the
covariance grow to cover it while GNSS is lost (and lets GNSS calibrate it while it is there). It is a
first-order Gauss–Markov process (decays toward 0 with time constant τ), so while standing, where it is
unobservable, its variance settles at σ_walk²·τ/2 instead of growing without bound.

Integration uses the mid-step heading (yaw + ω·dt/2), exact to second order in a constant turn. Process
noise is continuous white noise on each state, integrated over dt (Q = diag(σ²)·dt); correlations
arise through F across steps, which at 100 Hz differs from the exact discretisation by O(dt²).
"""

from __future__ import annotations

import math

import numpy as np

from vehicle.estimation.estimator_config import EstimatorConfig

X, Y, YAW, V, W, B, SLIP = range(7)
DIM = 7
_EYE = np.eye(DIM)
STATE_NAMES = ("x_m", "y_m", "yaw_rad", "speed_mps", "yaw_rate_radps", "gyro_bias_radps", "track_slip")


def wrap_angle(a: float) -> float:
    """Angle in [−π, π)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def process_noise_density(cfg: EstimatorConfig) -> np.ndarray:
    """σ² per second of each state (the diagonal of Q / dt)."""
    return np.array([cfg.position_noise_m_per_sqrt_s, cfg.position_noise_m_per_sqrt_s,
                     cfg.yaw_noise_rad_per_sqrt_s, cfg.speed_noise_mps_per_sqrt_s,
                     cfg.yaw_rate_noise_radps_per_sqrt_s, cfg.gyro_bias_walk_radps_per_sqrt_s,
                     cfg.track_slip_walk_per_sqrt_s]) ** 2


def propagate(s: np.ndarray, dt_s: float, slip_time_constant_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(s after dt_s, Jacobian F = ∂s'/∂s). ``s`` is a (7, 1) column as filterpy keeps it. The arithmetic is
    on Python floats (the same IEEE operations as on numpy's scalars, a third cheaper at 100 Hz)."""
    decay = math.exp(-dt_s / slip_time_constant_s)
    x, y, yaw, v, w, b, slip = s.ravel().tolist()
    mid = yaw + 0.5 * w * dt_s
    c, sn = math.cos(mid), math.sin(mid)
    out = np.array([x + v * c * dt_s, y + v * sn * dt_s, wrap_angle(yaw + w * dt_s), v, w, b,
                    slip * decay]).reshape(DIM, 1)
    f = _EYE.copy()  # a copy of one identity: cheaper than building np.eye every 10 ms step
    f[X, YAW], f[X, V], f[X, W] = -v * sn * dt_s, c * dt_s, -v * sn * 0.5 * dt_s * dt_s
    f[Y, YAW], f[Y, V], f[Y, W] = v * c * dt_s, sn * dt_s, v * c * 0.5 * dt_s * dt_s
    f[YAW, W] = dt_s
    f[SLIP, SLIP] = decay
    return out, f
