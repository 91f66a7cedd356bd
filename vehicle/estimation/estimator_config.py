"""Tuning of the state estimator: noises, gates, health rules and input ranges, validated at start.

Defaults suit the simulator's sensors (RTK GNSS 0.02 m at 10 Hz, gyro 0.002 rad/s white noise with a
0.0005 rad/s bias, track odometry 0.01 m/s, INS attitude 0.002 rad) with margins for what the models
leave out (side slip, time skew, skid-steer slip). Sensor timeouts derive from foundation/rates.py.
"""

from __future__ import annotations

import math
from typing import Literal

import pydantic
from pydantic import Field

from foundation.config import StrictModel
from foundation.rates import NS_PER_S, STALE_AFTER_PERIODS, Rate, rate
from foundation.vehicle_config import ABSOLUTE_MAX_SPEED_MPS

# The INS attitude message (CAN 0x220) is sent every 20 ms; the rate table (foundation/rates.py) has no
# entry for it, so its rate is defined here.
ATTITUDE_RATE = Rate("attitude", 50)


def sensor_timeouts_s(periods: int = STALE_AFTER_PERIODS) -> dict[str, float]:
    """The sensor timeouts at ``periods`` of each sensor's period (IMU 10 ms, track odometry and attitude
    20 ms): the defaults below at the rate table's 3, and what ``[safety] input_timeout_periods`` sets."""
    return {"imu_timeout_s": periods * rate("imu").period_ns / NS_PER_S,
            "odometry_timeout_s": periods * rate("track_odometry").period_ns / NS_PER_S,
            "attitude_timeout_s": periods * ATTITUDE_RATE.period_ns / NS_PER_S}


_DEFAULT_TIMEOUTS_S = sensor_timeouts_s()
# A GNSS heading (HDT / THS) comes with the receiver's epochs, at the GNSS rate of the rate table.
_DEFAULT_HEADING_TIMEOUT_S = STALE_AFTER_PERIODS * rate("gnss").period_ns / NS_PER_S

Sensor = Literal["imu", "attitude", "odometry", "gnss_heading"]
HeadingSource = Literal["attitude", "gnss_heading", "course_over_ground"]


class EstimatorConfig(StrictModel):
    # --- process noise (continuous white noise, integrated over each prediction step) ---
    position_noise_m_per_sqrt_s: float = Field(
        0.05, gt=0.0, le=10.0, description="unmodelled horizontal motion (side slip of the tracks, terrain)")
    yaw_noise_rad_per_sqrt_s: float = Field(0.002, gt=0.0, le=1.0)
    speed_noise_mps_per_sqrt_s: float = Field(1.0, gt=0.0, le=20.0, description="longitudinal acceleration")
    yaw_rate_noise_radps_per_sqrt_s: float = Field(0.5, gt=0.0, le=20.0, description="yaw acceleration")
    gyro_bias_walk_radps_per_sqrt_s: float = Field(1e-4, gt=0.0, le=0.1)
    track_slip_walk_per_sqrt_s: float = Field(
        0.1, gt=0.0, le=1.0, description="change of the track slip fraction: large enough to follow the belts "
                                          "going from ~2 % to ~25 % slip within a second when climbing a 30 % ramp")
    track_slip_time_constant_s: float = Field(
        30.0, gt=0.1, le=3600.0, description="Gauss–Markov correlation time of the slip (stationary σ: walk·√(τ/2))")

    # --- measurement noise (1σ) ---
    gyro_noise_std_radps: float = Field(0.004, gt=0.0, le=1.0)
    attitude_yaw_std_rad: float = Field(0.003, gt=0.0, le=1.0)
    odometry_speed_std_mps: float = Field(0.02, gt=0.0, le=5.0)
    odometry_speed_slip_std_per_mps: float = Field(
        0.05, ge=0.0, le=2.0, description="extra speed std per m/s of |v_right − v_left| (slip grows in turns)")
    odometry_yaw_rate_std_radps: float = Field(0.02, gt=0.0, le=5.0)
    odometry_yaw_rate_slip_fraction: float = Field(
        0.3, ge=0.0, le=2.0, description="extra yaw-rate std as a fraction of |(v_right − v_left)/B| (skid steer)")
    gnss_min_std_m: float = Field(0.01, gt=0.0, le=10.0, description="floor under the receiver's horizontal_std_m")
    gnss_velocity_std_mps: float = Field(
        0.3, gt=0.0, le=10.0,
        description="1σ of the GNSS ground velocity as a measurement of v along the heading: receiver noise plus "
                    "side slip and the antenna mast swinging with roll/pitch rates (0.3 rad/s × 1.6 m ≈ 0.5 m/s "
                    "on rough ground, hence generous). It makes track slip observable: climbing a 30 % ramp "
                    "the belts run ~25 % faster than the ground, which odometry alone cannot see")
    gnss_antenna_body_m: tuple[float, float, float] = Field(
        (0.0, 0.0, 1.6), description="antenna phase centre in the body frame from the estimated reference point")

    # --- initial uncertainty of the states GNSS and attitude do not give ---
    initial_speed_std_mps: float = Field(1.0, gt=0.0, le=20.0)
    initial_yaw_rate_std_radps: float = Field(0.2, gt=0.0, le=10.0)
    initial_gyro_bias_std_radps: float = Field(0.005, gt=0.0, le=1.0)
    initial_track_slip_std: float = Field(0.05, gt=0.0, le=1.0)

    # --- gating and recovery ---
    gate_probability: float = Field(
        0.999, gt=0.5, lt=1.0, description="χ² gate: a measurement whose NIS exceeds chi2.ppf(p, dof) is rejected")
    gnss_reinit_after_s: float = Field(
        3.0, gt=0.0, le=60.0, description="re-initialise position from GNSS after rejections persisting this long")
    gnss_reinit_consistency_m: float = Field(
        1.0, gt=0.0, le=100.0, description="... if the rejected fixes of that window agree within this radius")
    gnss_drift_reinit_m: float = Field(
        1.5, gt=0.0, le=20.0,
        description="rejected fixes all within this of the estimate are the estimate's own drift (a track slipping "
                    "on rough ground dead-reckons it ahead), not a GNSS fault: they re-initialise sooner …")
    gnss_drift_reinit_after_s: float = Field(
        0.5, gt=0.0, le=60.0,
        description="… after this long, well before gnss_outage_s declares the estimator degraded and stops the "
                    "vehicle: the sub-metre offset a slip leaves is otherwise rejected until the soft stop")
    gnss_speed_realign_after_s: float = Field(
        0.3, ge=0.0, le=60.0,
        description="re-align the speed to GNSS after GNSS velocities rejected this long (0: never): the ground "
                    "stopped or slowed the vehicle faster than the tracks (high-centred, dug in), and the odometry "
                    "it trusted dead-reckons on. The speed becomes the GNSS ground speed along the heading, the "
                    "track slip the belts' excess over it, the position the fix. Without it a vehicle stopped dead "
                    "is estimated at the belts' speed and the estimate runs away until it is unhealthy "
                    "(docs/estimation.md)")
    gnss_speed_realign_consistency_mps: float = Field(
        0.5, gt=0.0, le=20.0, description="... if the rejected velocities' innovations of that window agree within "
                                          "this (scattered ones — multipath, a failing receiver — stay rejected)")
    slip_realign_min_speed_mps: float = Field(
        1.0, gt=0.0, le=20.0,
        description="the slip is re-estimated from the belts only at a ground speed at least this (below it the "
                    "fraction belt / ground − 1 grows without bound: a standing vehicle with turning tracks keeps "
                    "its slip, and its odometry stays gated out until the belts agree again)")
    attitude_realign_after_s: float = Field(
        0.5, gt=0.0, le=60.0, description="re-align yaw to the INS after yaw rejections persisting this long")
    attitude_realign_consistency_rad: float = Field(
        0.05, gt=0.0, le=3.2, description="... if the rejected yaws of that window agree within this angle "
                                          "(the same rule re-aligns yaw to a GNSS heading, HDT / THS)")

    # --- the sensors a vehicle has, and where the first heading comes from ---
    expected_sensors: tuple[Sensor, ...] = Field(
        ("imu", "attitude", "odometry"),
        description="the sensors besides GNSS position this vehicle has: each must be fresh for healthy, and "
                    "only these are named in stale_sensors. A vehicle with an NMEA receiver and no INS leaves "
                    "out \"attitude\" (its yaw comes from a GNSS heading or the course over ground); "
                    "\"gnss_heading\" is a dual-antenna receiver's HDT / THS")
    initial_heading_sources: tuple[HeadingSource, ...] = Field(
        ("attitude", "gnss_heading", "course_over_ground"), min_length=1,
        description="what may give the yaw that the first usable fix initialises with, in order of preference: "
                    "an INS attitude, a GNSS true heading (HDT / THS) no older than max_sample_lag_s, the fix's "
                    "course over ground at cog_min_speed_mps or faster (robot_localization's navsat rule). "
                    "(\"attitude\",) waits for an INS alone")
    cog_min_speed_mps: float = Field(
        1.0, gt=0.0, le=20.0,
        description="the course over ground is a heading only at this ground speed or faster: below it the "
                    "direction of a small, noisy velocity says nothing of where the vehicle points")
    gnss_heading_min_std_rad: float = Field(
        0.002, gt=0.0, le=1.0, description="floor under a GNSS heading's own std_rad")
    gnss_heading_timeout_s: float = Field(_DEFAULT_HEADING_TIMEOUT_S, gt=0.0, le=10.0,
                                          description="a GNSS heading older than this is stale")

    # --- health ---
    gnss_outage_s: float = Field(1.0, gt=0.0, le=60.0, description="degraded once no fix was accepted this long")
    max_position_std_m: float = Field(0.5, gt=0.0, le=100.0, description="healthy only below this 1σ")
    imu_timeout_s: float = Field(_DEFAULT_TIMEOUTS_S["imu_timeout_s"], gt=0.0, le=10.0)
    odometry_timeout_s: float = Field(_DEFAULT_TIMEOUTS_S["odometry_timeout_s"], gt=0.0, le=10.0)
    attitude_timeout_s: float = Field(_DEFAULT_TIMEOUTS_S["attitude_timeout_s"], gt=0.0, le=10.0)

    # --- time handling ---
    max_sample_lag_s: float = Field(
        0.25, ge=0.0, le=5.0, description="a sample older than the filter time by more is rejected (stale)")
    max_future_s: float = Field(0.05, ge=0.0, le=5.0, description="a sample stamped later than now by more is rejected")
    max_predict_step_s: float = Field(0.05, gt=0.0, le=1.0, description="longer gaps are integrated in sub-steps")

    # --- input ranges (outside: rejected and counted) ---
    max_gyro_radps: float = Field(10.0, gt=0.0, le=100.0)
    max_accel_mps2: float = Field(160.0, gt=0.0, le=2000.0)
    max_tilt_rad: float = Field(1.2, gt=0.0, lt=1.5707963, description="|roll|, |pitch| above this are rejected")
    max_track_speed_mps: float = Field(1.25 * ABSOLUTE_MAX_SPEED_MPS, gt=0.0, le=100.0)
    max_distance_from_origin_m: float = Field(100_000.0, gt=0.0, le=1_000_000.0)
    min_satellites: int = Field(4, ge=0, le=64)
    accepted_fix_types: tuple[int, ...] = Field(
        (1, 2, 4, 5), min_length=1, description="NMEA GGA qualities used as measurements; others count as no fix")

    @pydantic.field_validator("accepted_fix_types")
    @classmethod
    def _position_fix_types(cls, v: tuple[int, ...]) -> tuple[int, ...]:
        bad = [t for t in v if t not in (1, 2, 4, 5)]
        if bad:
            raise ValueError(f"accepted_fix_types {bad} are not position fixes (allowed: 1, 2, 4, 5)")
        return v

    @pydantic.field_validator("expected_sensors", "initial_heading_sources")
    @classmethod
    def _no_repeats(cls, v: tuple[str, ...]) -> tuple[str, ...]:
        if len(set(v)) != len(v):
            raise ValueError(f"{list(v)} names an entry twice")
        return v

    @pydantic.field_validator("gnss_antenna_body_m")
    @classmethod
    def _antenna_near(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if not all(math.isfinite(c) and abs(c) <= 10.0 for c in v):
            raise ValueError(f"gnss_antenna_body_m {v} is not finite or more than 10 m from the reference point")
        return v
