"""Measurement models h(s) with their Jacobians H, one per sensor, in filterpy's column convention.

- gyro: the world yaw rate from the body rates and the INS roll φ / pitch θ (ZYX Euler-rate relation
  ψ̇ = (sin φ·ω_y + cos φ·ω_z) / cos θ), measuring yaw_rate + gyro_bias.
- odometry: ground-plane belt speed (l + r)/2 · cos θ, measuring v·(1 + track_slip), and yaw rate
  (r − l)/B · cos φ / cos θ (the body z rate from the tracks taken to the world yaw rate; ω_y ignored),
  measuring yaw_rate. Skid-steer slip biases the yaw rate (a real tracked vehicle turns slower than
  (r − l)/B), so its noise grows with the turn.
- INS yaw: yaw directly (angle residual wrapped).
- GNSS: the antenna position p + [R(yaw, θ, φ)·a]_xy for the body-frame lever arm a; on a 10° slope
  a 1.6 m mast displaces the antenna 0.28 m, so the lever arm is not optional.
"""

from __future__ import annotations

import math

import numpy as np

from vehicle.estimation.motion_model import DIM, SLIP, YAW, B, V, W, X, Y, wrap_angle

H_GYRO = np.zeros((1, DIM))
H_GYRO[0, W] = H_GYRO[0, B] = 1.0
H_YAW = np.zeros((1, DIM))
H_YAW[0, YAW] = 1.0


def gyro_yaw_rate(gyro_radps: np.ndarray, roll_rad: float, pitch_rad: float) -> float:
    """ψ̇ from body rates (ZYX Euler-rate relation)."""
    return (math.sin(roll_rad) * gyro_radps[1] + math.cos(roll_rad) * gyro_radps[2]) / math.cos(pitch_rad)


def odometry_speed_yaw_rate(left_mps: float, right_mps: float, gauge_m: float, roll_rad: float,
                            pitch_rad: float) -> tuple[float, float]:
    """(ground-plane speed, world yaw rate) from the track speeds."""
    speed = 0.5 * (left_mps + right_mps) * math.cos(pitch_rad)
    yaw_rate = (right_mps - left_mps) / gauge_m * math.cos(roll_rad) / math.cos(pitch_rad)
    return speed, yaw_rate


def odometry_model(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(h(s), H) for [belt speed, yaw rate]: [v·(1 + slip), yaw_rate]."""
    v, slip = s[V, 0], s[SLIP, 0]
    h = np.zeros((2, DIM))
    h[0, V], h[0, SLIP], h[1, W] = 1.0 + slip, v, 1.0
    return np.array([[v * (1.0 + slip)], [s[W, 0]]]), h


def yaw_residual(z: np.ndarray, hx: np.ndarray) -> np.ndarray:
    return np.array([[wrap_angle(float(z[0, 0] - hx[0, 0]))]])


def antenna_offset_world(yaw: float, roll_rad: float, pitch_rad: float, lever_body_m: np.ndarray) -> np.ndarray:
    """The lever arm rotated by Ry(pitch) Rx(roll) (the tilt, before heading), as (3,)."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    ax, ay, az = lever_body_m
    # Rx(roll) · a
    y1, z1 = cr * ay - sr * az, sr * ay + cr * az
    # Ry(pitch) · (ax, y1, z1)
    return np.array([cp * ax + sp * z1, y1, -sp * ax + cp * z1])


def gnss_model(s: np.ndarray, tilted_lever_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(h(s) as a (2, 1) column, H) for the antenna position; ``tilted_lever_m`` from ``antenna_offset_world``."""
    c, sn = math.cos(s[YAW, 0]), math.sin(s[YAW, 0])
    wx, wy = tilted_lever_m[0], tilted_lever_m[1]
    hx = np.array([[s[X, 0] + c * wx - sn * wy], [s[Y, 0] + sn * wx + c * wy]])
    h = np.zeros((2, DIM))
    h[0, X] = h[1, Y] = 1.0
    h[0, YAW], h[1, YAW] = -sn * wx - c * wy, c * wx - sn * wy
    return hx, h
