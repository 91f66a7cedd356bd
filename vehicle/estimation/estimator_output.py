"""What the estimator reports every control cycle."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class EstimatorOutput:
    """The state predicted to ``stamp_ns`` (the cycle's ``now_ns``) with its health and counters.

    Before initialisation (no good GNSS fix with a heading yet) ``initialised`` and ``healthy`` are
    False and the state fields are zeros with an all-NaN ``covariance`` and ``position_std_m`` = inf:
    nothing downstream may use them; ``waiting_for`` says in plain words what the estimator waits for
    ("waiting for: GNSS fix with ≥ 4 satellites; heading (INS attitude, GNSS heading HDT/THS, or course
    over ground at ≥ 1.0 m/s)"), "" once initialised. After it, every number is finite and
    ``initialised_from`` names the heading it started from ("attitude", "gnss_heading",
    "course_over_ground").

    - ``degraded``: no GNSS fix accepted for ``gnss_outage_s`` (dead reckoning); clears on the next
      accepted fix.
    - ``healthy``: initialised, not degraded, ``position_std_m`` ≤ ``max_position_std_m`` and no sensor
      stale (``stale_sensors`` names those whose last accepted sample is older than its timeout).
    - ``position_std_m``: 1σ along the worst horizontal direction (√ of P_xy's largest eigenvalue).
    - Counters are totals since construction or ``reset()``: ``gnss_rejected`` / ``odometry_rejected``
      / ``attitude_rejected`` are χ² gate rejections; ``inputs_rejected`` are malformed, non-finite,
      out-of-range, stale or future-stamped samples (never used; ``last_rejection`` says why the latest
      one was); ``gnss_no_fix`` are well-formed epochs without a usable position.
    - ``last_gnss_nis``: NIS of the latest fix that reached the gate (None: none yet).
    - ``heading_rejected`` / ``heading_realignments``: GNSS headings (HDT / THS) gated out, and yaw
      re-aligned to them by the rule of the INS yaw.
    """

    stamp_ns: int
    initialised: bool
    x_m: float
    y_m: float
    yaw_rad: float
    speed_mps: float
    yaw_rate_radps: float
    velocity_xy_mps: np.ndarray  # (2,) world frame (east, north)
    covariance: np.ndarray  # (7, 7) over [x, y, yaw, v, yaw_rate, gyro_bias, track_slip]
    position_std_m: float
    gyro_bias_radps: float
    track_slip: float  # fraction by which the mean belt speed exceeds the ground speed
    degraded: bool
    healthy: bool
    stale_sensors: tuple[str, ...]
    gnss_accepted: int
    gnss_rejected: int
    gnss_no_fix: int
    gnss_reinitialisations: int
    odometry_rejected: int
    gnss_velocity_rejected: int  # GNSS ground velocities gated out (the position's rejections are gnss_rejected)
    attitude_rejected: int
    attitude_realignments: int
    speed_realignments: int  # the speed re-aligned to GNSS (EstimatorConfig.gnss_speed_realign_after_s)
    inputs_rejected: int
    last_rejection: str | None
    last_gnss_nis: float | None
    heading_rejected: int = 0
    heading_realignments: int = 0
    initialised_from: str | None = None
    waiting_for: str = ""
