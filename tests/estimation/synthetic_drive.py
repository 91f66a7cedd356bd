"""A seeded synthetic ground truth and sensor models like the simulator's, to drive the estimator.

Truth (1 kHz internally, sampled at the 100 Hz control ticks): 60 s; standing for 1 s, accelerating at
1.25 m/s² to 5 m/s, three turns (+0.25, −0.30, +0.15 rad/s, smooth entries), a 0.15 rad slope (climb,
pitch −0.15: nose up) between 18 s and 38 s and a slow ±0.05 rad roll. Sensors (defaults of the brief):
GNSS RTK 0.02 m at 10 Hz on a 1.6 m mast, delivered one cycle late; gyro 0.002 rad/s white noise with a
0.0005 rad/s bias on every axis; accelerometer 0.03 m/s²; track odometry 0.01 m/s with 3 % slip at full
turn rate (belts run faster than the ground and their differential over-states the yaw rate); INS
attitude 0.002 rad at 50 Hz.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from foundation.geo.local_utm import LocalUtmFrame
from vehicle.estimation import AttitudeSample, EstimatorInputs, GnssFix, ImuSample, TrackSpeeds

ORIGIN_LAT_DEG, ORIGIN_LON_DEG = 40.05, 94.6  # the simulator's desert origin
TICK_NS = 10_000_000
GAUGE_M = 2.0
ANTENNA_BODY_M = np.array([0.0, 0.0, 1.6])


def _smooth_box(t: np.ndarray, start: float, end: float, ramp: float) -> np.ndarray:
    """0 → 1 over [start, start + ramp], 1 → 0 over [end − ramp, end], cosine ramps."""
    up = np.clip((t - start) / ramp, 0.0, 1.0)
    down = np.clip((end - t) / ramp, 0.0, 1.0)
    return 0.5 * (1 - np.cos(np.pi * np.minimum(up, down)))


@dataclass(frozen=True)
class Truth:
    t_s: np.ndarray  # (N,) at the 100 Hz ticks
    x_m: np.ndarray
    y_m: np.ndarray
    yaw_rad: np.ndarray
    roll_rad: np.ndarray
    pitch_rad: np.ndarray
    speed_mps: np.ndarray  # ground-plane speed
    yaw_rate_radps: np.ndarray
    body_rates_radps: np.ndarray  # (N, 3)
    accel_world_mps2: np.ndarray  # (N, 3)


def make_truth(duration_s: float = 60.0, stop: tuple[float, float] | None = None) -> Truth:
    """``stop`` = (at_s, fraction): from ``at_s`` the speed falls to ``fraction`` of itself within 0.2 s
    (linearly: 25 m/s² from 5 m/s to 0) and stays there — the ground stopping the vehicle (high-centred,
    dug into soft sand) while its tracks may keep turning (SensorModel.belts_hold_from_s)."""
    dt = 1e-3
    t = np.arange(int(round(duration_s / dt)) + 1) * dt
    along = np.clip((t - 1.0) * 1.25, 0.0, 5.0)  # speed along the slope
    if stop is not None:
        at_s, fraction = stop
        along = along * (1.0 - (1.0 - fraction) * np.clip((t - at_s) / 0.2, 0.0, 1.0))
    yaw_rate = 0.25 * _smooth_box(t, 10, 18, 1.0) - 0.30 * _smooth_box(t, 25, 32, 1.0) + 0.15 * _smooth_box(t, 42, 52, 1.0)
    pitch = -0.15 * _smooth_box(t, 18, 38, 3.0)
    roll = 0.05 * np.sin(2 * np.pi * t / 20.0)
    yaw = 0.3 + np.concatenate([[0.0], np.cumsum(0.5 * (yaw_rate[1:] + yaw_rate[:-1]) * dt)])
    speed = along * np.cos(pitch)
    vx, vy, vz = speed * np.cos(yaw), speed * np.sin(yaw), -along * np.sin(pitch)
    integrate = lambda v: np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * dt)])
    x, y = 12.0 + integrate(vx), -7.0 + integrate(vy)
    roll_dot, pitch_dot = np.gradient(roll, dt), np.gradient(pitch, dt)
    body = np.stack([roll_dot - np.sin(pitch) * yaw_rate,
                     np.cos(roll) * pitch_dot + np.sin(roll) * np.cos(pitch) * yaw_rate,
                     -np.sin(roll) * pitch_dot + np.cos(roll) * np.cos(pitch) * yaw_rate], axis=1)
    accel = np.stack([np.gradient(vx, dt), np.gradient(vy, dt), np.gradient(vz, dt)], axis=1)
    k = slice(None, None, 10)  # 1 kHz -> 100 Hz
    return Truth(t[k], x[k], y[k], yaw[k], roll[k], pitch[k], speed[k], yaw_rate[k], body[k], accel[k])


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1.0]])
    ry = np.array([[cp, 0, sp], [0, 1.0, 0], [-sp, 0, cp]])
    rx = np.array([[1.0, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


@dataclass
class SensorModel:
    """Which sensor events to corrupt: ``gnss_outage_s`` = (start, end) without fix; ``gnss_offset`` maps
    a fix time (s, rounded to 0.1) to an (east, north) offset in metres."""

    seed: int = 0
    gnss_std_m: float = 0.02
    gyro_noise_radps: float = 0.002
    gyro_bias_radps: float = 0.0005
    accel_noise_mps2: float = 0.03
    odometry_noise_mps: float = 0.01
    slip_at_full_turn: float = 0.03
    attitude_noise_rad: float = 0.002
    gnss_outage_s: tuple[float, float] | None = None
    gnss_offset: dict[float, tuple[float, float]] = field(default_factory=dict)
    gnss_velocity_offset: dict[float, tuple[float, float]] = field(default_factory=dict)  # as gnss_offset, m/s
    belts_hold_from_s: float | None = None  # from then on the belts turn as they did then, whatever the ground does


def cycle_inputs(truth: Truth, model: SensorModel, frame: LocalUtmFrame) -> list[tuple[int, EstimatorInputs]]:
    """(now_ns, inputs) for every 100 Hz control cycle: IMU every cycle, attitude and odometry on even
    cycles, GNSS epochs every 10th cycle delivered in the following cycle (one cycle of latency)."""
    rng = np.random.default_rng(model.seed)
    cycles = []
    pending_gnss = None
    for k, t in enumerate(truth.t_s):
        stamp = k * TICK_NS
        roll, pitch, yaw = truth.roll_rad[k], truth.pitch_rad[k], truth.yaw_rad[k]
        r = rotation(roll, pitch, yaw)
        gyro = truth.body_rates_radps[k] + model.gyro_bias_radps + rng.normal(0, model.gyro_noise_radps, 3)
        accel = r.T @ (truth.accel_world_mps2[k] + np.array([0, 0, 9.81])) + rng.normal(0, model.accel_noise_mps2, 3)
        imu = [ImuSample(stamp, gyro, accel)]
        attitude = odometry = None
        if k % 2 == 0:
            noise = rng.normal(0, model.attitude_noise_rad, 3)
            attitude = AttitudeSample(stamp, roll + noise[0], pitch + noise[1], yaw + noise[2])
            held = k if model.belts_hold_from_s is None else min(k, int(round(model.belts_hold_from_s * 1e9 / TICK_NS)))
            along = truth.speed_mps[held] / np.cos(truth.pitch_rad[held])
            body_z = truth.body_rates_radps[held, 2]
            slip = 1.0 + model.slip_at_full_turn * min(1.0, abs(truth.yaw_rate_radps[held]) / 0.25)
            n = rng.normal(0, model.odometry_noise_mps, 2)
            odometry = TrackSpeeds(stamp, (along - body_z * GAUGE_M / 2) * slip + n[0],
                                   (along + body_z * GAUGE_M / 2) * slip + n[1])
        gnss, pending_gnss = pending_gnss, None
        if k % 10 == 0:
            pending_gnss = _gnss_fix(truth, k, r, model, frame, rng)
        cycles.append((stamp, EstimatorInputs(imu=imu, attitude=attitude, odometry=odometry, gnss=gnss)))
    return cycles


def _gnss_fix(truth: Truth, k: int, r: np.ndarray, model: SensorModel, frame: LocalUtmFrame,
              rng: np.random.Generator) -> GnssFix:
    t = round(float(truth.t_s[k]), 1)
    stamp = k * TICK_NS
    noise = rng.normal(0, model.gnss_std_m, 2)
    if model.gnss_outage_s is not None and model.gnss_outage_s[0] <= t < model.gnss_outage_s[1]:
        return GnssFix(stamp, float("nan"), float("nan"), float("nan"), float("nan"), 0, 0, 99.0)
    antenna = np.array([truth.x_m[k], truth.y_m[k], 0.0]) + r @ ANTENNA_BODY_M
    east, north = model.gnss_offset.get(t, (0.0, 0.0))
    lat, lon = frame.to_latlon(antenna[0] + noise[0] + east, antenna[1] + noise[1] + north)
    # The receiver's ground velocity, as the simulator's and a real INS/GNSS unit's (0.03 m/s noise).
    v_noise = rng.normal(0, 0.03, 2) + np.asarray(model.gnss_velocity_offset.get(t, (0.0, 0.0)))
    ve = truth.speed_mps[k] * np.cos(truth.yaw_rad[k]) + v_noise[0]
    vn = truth.speed_mps[k] * np.sin(truth.yaw_rad[k]) + v_noise[1]
    return GnssFix(stamp, float(lat), float(lon), 1200.0, model.gnss_std_m, 4, 14, 0.8, float(ve), float(vn))


def run(estimator, cycles) -> list:
    """Every cycle's output."""
    return [estimator.step(inputs, now) for now, inputs in cycles]


def position_errors(outputs, truth: Truth) -> np.ndarray:
    """Horizontal error of each cycle's output against the truth at that cycle (m)."""
    x = np.array([o.x_m for o in outputs])
    y = np.array([o.y_m for o in outputs])
    return np.hypot(x - truth.x_m[:len(x)], y - truth.y_m[:len(y)])
