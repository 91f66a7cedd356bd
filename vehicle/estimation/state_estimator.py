"""The vehicle state estimator (docs/design.md §3): GNSS, INS attitude, IMU gyro and track odometry fused by
an EKF (filterpy; why not a UKF: see gated_ekf.py) into the ego state, once per 100 Hz control cycle.

``StateEstimator(config, frame, track_gauge_m).step(EstimatorInputs, now_ns) -> EstimatorOutput``.

Time: the filter keeps its own time, that of the latest sample used. Each cycle's samples are sorted by
stamp (at equal stamps: attitude, IMU, odometry, GNSS) and each is applied after predicting to its
stamp; a sample stamped before the filter time (late, out of order) by at most ``max_sample_lag_s`` is
applied at the filter time, an older one or one stamped after ``now_ns + max_future_s`` is rejected.
The output is the state predicted to ``now_ns`` without moving the filter, so a sample arriving one
cycle late is still usable.

Initialisation: the first usable GNSS fix with a heading sets position (minus the tilted lever arm),
yaw, speed and yaw rate (latest track odometry, else 0, or the fix's ground speed where the heading is
a GNSS one). The heading is the first of ``initial_heading_sources`` at hand: an INS attitude no older
than ``max_sample_lag_s`` than the fix (its yaw, with the INS's std), a GNSS true heading (HDT / THS)
as old at most (its own std), the fix's course over ground once the ground speed is at least
``cog_min_speed_mps`` (std atan(gnss_velocity_std_mps / speed); turned by π when the fresh odometry
says the vehicle reverses). A vehicle with GNSS alone therefore starts once it moves. Until then the
output says initialised=False, healthy=False and ``waiting_for`` names what is missing. After
initialisation a GNSS heading is a gated yaw measurement like the INS yaw; the course over ground is
not measured again on its own: the fix's ground velocity already updates speed and yaw.

Rules that change the state other than by a Kalman update (each counted in the output):
- GNSS re-initialisation: fixes rejected by the χ² gate without a break for ``gnss_reinit_after_s``,
  whose innovations over that window agree within ``gnss_reinit_consistency_m``, reset the position
  (and its covariance) to the latest fix: the vehicle really is there (rejection_streak.py). Rejected
  fixes that all lie within ``gnss_drift_reinit_m`` of the estimate do so after
  ``gnss_drift_reinit_after_s`` already: a small consistent offset is the filter's own drift (slip).
- INS re-alignment: the same rule for yaw (``attitude_realign_after_s``, ``..._consistency_rad``).
- Speed re-alignment (slip): the same rule for GNSS ground velocities (``gnss_speed_realign_after_s``,
  ``..._consistency_mps``). The tracks' odometry is the filter's most confident speed sensor, so when the
  ground stops or slows the vehicle faster than the belts (high-centred, dug into sand) the odometry
  keeps the speed and the GNSS velocity is gated out as the outlier, and then the position, until the
  estimator is unhealthy with an estimate running away. A consistent run of rejected GNSS velocities
  means the belts are slipping: the speed becomes the GNSS ground speed along the heading (its variance
  the velocity's), the track slip the belts' excess over it (at ``slip_realign_min_speed_mps`` or faster;
  below, it is left and the belts stay gated out until they agree again), and a fix of the same epoch
  that the gate rejected re-initialises the position (counted in ``gnss_reinitialisations`` too).
- Dead-reckoning limit: if the filter would have to predict over more than ``MAX_GAP_S`` without any
  sample, the estimate is dropped (initialised=False) and waits for a new fix and attitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

from foundation.rates import NS_PER_S
from vehicle.estimation.estimator_config import EstimatorConfig
from vehicle.estimation.estimator_inputs import AttitudeSample, EstimatorInputs, GnssFix, HeadingSample, TrackSpeeds
from vehicle.estimation.estimator_output import EstimatorOutput
from vehicle.estimation.gated_ekf import GatedEkf
from vehicle.estimation.measurements import (
    H_GYRO,
    H_YAW,
    antenna_offset_world,
    gnss_model,
    gyro_yaw_rate,
    odometry_model,
    odometry_speed_yaw_rate,
    yaw_residual,
)
from vehicle.estimation.motion_model import DIM, SLIP, YAW, B, V, W, X, Y, process_noise_density, wrap_angle
from vehicle.estimation.rejection_streak import RejectionStreak
from vehicle.estimation.validation import (
    attitude_problem,
    gnss_problem,
    gnss_usable,
    heading_problem,
    imu_problem,
    odometry_problem,
)
from vehicle.estimation.waiting_for import waiting_for

MAX_GAP_S = 2.0
MIN_SLIP, MAX_SLIP = -0.9, 9.0  # a re-estimated track slip is kept within: belts at 0.1 … 10 × the ground speed
_KIND_ORDER = {"attitude": 0, "heading": 1, "imu": 2, "odometry": 3, "gnss": 4}
REVERSING_MPS = -0.1  # odometry slower than this: the vehicle backs up, its course over ground points behind it


@dataclass
class _Counters:
    gnss_accepted: int = 0
    gnss_rejected: int = 0
    gnss_velocity_rejected: int = 0
    gnss_no_fix: int = 0
    gnss_reinitialisations: int = 0
    odometry_rejected: int = 0
    attitude_rejected: int = 0
    attitude_realignments: int = 0
    speed_realignments: int = 0
    inputs_rejected: int = 0
    heading_rejected: int = 0
    heading_realignments: int = 0


class StateEstimator:
    def __init__(self, config: EstimatorConfig, frame, track_gauge_m: float):
        """``frame``: the world frame (foundation.geo.LocalUtmFrame); ``track_gauge_m``: the vehicle
        config's geometry.track_gauge_m. A non-positive or non-finite gauge is a ValueError."""
        if not (isinstance(track_gauge_m, (int, float)) and math.isfinite(track_gauge_m) and track_gauge_m > 0.0):
            raise ValueError(f"track_gauge_m must be a positive finite number, got {track_gauge_m!r}")
        self.config = config
        self.frame = frame
        self.track_gauge_m = float(track_gauge_m)
        self._gate_1 = float(chi2.ppf(config.gate_probability, 1))
        self._gate_2 = float(chi2.ppf(config.gate_probability, 2))
        self._lever = np.array(config.gnss_antenna_body_m, dtype=np.float64)
        # what every cycle reads of the (frozen) configuration, worked out once: the constant measurement
        # noises, the time limits in ns, the expected sensors' timeouts
        self._r_gyro = np.array([[config.gyro_noise_std_radps ** 2]])
        self._r_attitude_yaw = np.array([[config.attitude_yaw_std_rad ** 2]])
        self._max_lag_ns = int(config.max_sample_lag_s * NS_PER_S)
        self._max_future_ns = int(config.max_future_s * NS_PER_S)
        self._timeouts_ns = tuple((k, timeout_s * NS_PER_S) for k, timeout_s in (
            ("imu", config.imu_timeout_s), ("attitude", config.attitude_timeout_s),
            ("odometry", config.odometry_timeout_s), ("gnss_heading", config.gnss_heading_timeout_s))
            if k in config.expected_sensors)
        self.reset()

    @property
    def gnss_gate(self) -> float:
        """The NIS threshold of a GNSS fix: chi2.ppf(gate_probability, 2)."""
        return self._gate_2

    def reset(self) -> None:
        """Forget everything: state, counters, sensor history. The next fix + attitude initialise."""
        cfg = self.config
        self._ekf = GatedEkf(process_noise_density(cfg), cfg.max_predict_step_s, cfg.track_slip_time_constant_s)
        self._counters = _Counters()
        self._last_rejection: str | None = None
        self._last_gnss_nis: float | None = None
        self._drop_estimate()
        self._attitude: AttitudeSample | None = None
        self._heading: HeadingSample | None = None
        self._odometry: TrackSpeeds | None = None
        self._last_fix: GnssFix | None = None  # the latest well-formed fix, usable or not (for waiting_for)
        self._last_usable_fix_ns: int | None = None
        self._last_ns = {"imu": None, "attitude": None, "odometry": None, "gnss_heading": None}

    def _drop_estimate(self) -> None:
        cfg = self.config
        self._initialised = False
        self._initialised_from: str | None = None
        self._t_ns: int | None = None
        self._last_gnss_accepted_ns: int | None = None
        self._gnss_streak = RejectionStreak(cfg.gnss_reinit_after_s, cfg.gnss_reinit_consistency_m)
        self._gnss_drift_streak = RejectionStreak(cfg.gnss_drift_reinit_after_s, cfg.gnss_reinit_consistency_m)
        self._yaw_streak = RejectionStreak(cfg.attitude_realign_after_s, cfg.attitude_realign_consistency_rad)
        self._heading_streak = RejectionStreak(cfg.attitude_realign_after_s, cfg.attitude_realign_consistency_rad)
        self._speed_streak = RejectionStreak(cfg.gnss_speed_realign_after_s, cfg.gnss_speed_realign_consistency_mps)

    # ------------------------------------------------------------------ step

    def step(self, inputs: EstimatorInputs, now_ns: int) -> EstimatorOutput:
        """Apply every sample that arrived since the last cycle; the state predicted to ``now_ns``."""
        events = []
        for s in (inputs.imu or ()):
            gyro, problem = imu_problem(s, self.config)
            self._collect(events, "imu", s, problem, gyro)
        if inputs.attitude is not None:
            self._collect(events, "attitude", inputs.attitude, attitude_problem(inputs.attitude, self.config))
        if inputs.odometry is not None:
            self._collect(events, "odometry", inputs.odometry, odometry_problem(inputs.odometry, self.config))
        if inputs.gnss is not None:
            self._collect(events, "gnss", inputs.gnss, gnss_problem(inputs.gnss))
        if inputs.heading is not None:
            self._collect(events, "heading", inputs.heading, heading_problem(inputs.heading))
        if len(events) > 1:
            events.sort(key=_event_order)
        future_ns = now_ns + self._max_future_ns
        for stamp_ns, kind, sample, payload in events:
            if stamp_ns > future_ns:
                self._reject(f"{kind} stamped {(stamp_ns - now_ns) / NS_PER_S:.3f} s after now")
                continue
            if self._initialised and stamp_ns < self._t_ns - self._max_lag_ns:
                self._reject(f"{kind} stamped {(self._t_ns - stamp_ns) / NS_PER_S:.3f} s before the filter time")
                continue
            _HANDLERS[kind](self, int(stamp_ns), sample, payload)
        return self._output(int(now_ns))

    def _collect(self, events: list, kind: str, sample, problem: str | None, payload=None) -> None:
        if problem is not None:
            self._reject(problem)
        else:
            events.append((int(sample.stamp_ns), kind, sample, payload))

    def _reject(self, reason: str) -> None:
        self._counters.inputs_rejected += 1
        self._last_rejection = reason

    def _advance(self, stamp_ns: int) -> bool:
        """Predict the filter to ``stamp_ns`` (no-op if earlier). False if the gap was too long to
        dead-reckon: the estimate is then dropped."""
        dt_ns = stamp_ns - self._t_ns
        if dt_ns <= 0:
            return True
        if dt_ns > MAX_GAP_S * NS_PER_S:
            self._drop_estimate()
            return False
        self._ekf.predict(dt_ns / NS_PER_S)
        self._t_ns = stamp_ns
        return True

    def _tilt(self) -> tuple[float, float]:
        a = self._attitude
        return (a.roll_rad, a.pitch_rad) if a is not None else (0.0, 0.0)

    # ------------------------------------------------------------------ sensors

    def _mark(self, kind: str, stamp_ns: int) -> None:
        last = self._last_ns[kind]
        self._last_ns[kind] = stamp_ns if last is None else max(last, stamp_ns)

    def _on_attitude(self, stamp_ns: int, a: AttitudeSample, _payload) -> None:
        if self._attitude is None or stamp_ns >= self._attitude.stamp_ns:
            self._attitude = a
        self._mark("attitude", stamp_ns)
        if not self._initialised or not self._advance(stamp_ns):
            return
        z = np.array([[wrap_angle(float(a.yaw_rad))]])
        hx = np.array([[self._ekf.x[YAW, 0]]])
        r = self._r_attitude_yaw
        applied, _ = self._ekf.update(z, hx, H_YAW, r, self._gate_1, residual=yaw_residual)
        if applied:
            self._yaw_streak.accepted()
            return
        self._counters.attitude_rejected += 1
        if self._yaw_streak.rejected(stamp_ns, yaw_residual(z, hx)):
            x, p = self._ekf.x.copy(), self._ekf.P.copy()
            x[YAW, 0] = z[0, 0]
            _reset_block(p, (YAW,), r[0, 0])
            self._ekf.set(x, p)
            self._counters.attitude_realignments += 1

    def _on_heading(self, stamp_ns: int, h: HeadingSample, _payload) -> None:
        """A GNSS true heading: a gated yaw measurement, re-aligned by the INS yaw's rule."""
        if self._heading is None or stamp_ns >= self._heading.stamp_ns:
            self._heading = h
        self._mark("gnss_heading", stamp_ns)
        if not self._initialised or not self._advance(stamp_ns):
            return
        z = np.array([[wrap_angle(float(h.yaw_rad))]])
        hx = np.array([[self._ekf.x[YAW, 0]]])
        r = np.array([[max(float(h.std_rad), self.config.gnss_heading_min_std_rad) ** 2]])
        applied, _ = self._ekf.update(z, hx, H_YAW, r, self._gate_1, residual=yaw_residual)
        if applied:
            self._heading_streak.accepted()
            return
        self._counters.heading_rejected += 1
        if self._heading_streak.rejected(stamp_ns, yaw_residual(z, hx)):
            x, p = self._ekf.x.copy(), self._ekf.P.copy()
            x[YAW, 0] = z[0, 0]
            _reset_block(p, (YAW,), r[0, 0])
            self._ekf.set(x, p)
            self._counters.heading_realignments += 1

    def _on_imu(self, stamp_ns: int, _sample, gyro: np.ndarray) -> None:
        self._mark("imu", stamp_ns)
        if not self._initialised or not self._advance(stamp_ns):
            return
        z = np.array([[gyro_yaw_rate(gyro, *self._tilt())]])
        self._ekf.update(z, H_GYRO @ self._ekf.x, H_GYRO, self._r_gyro, math.inf)

    def _on_odometry(self, stamp_ns: int, o: TrackSpeeds, _payload) -> None:
        if self._odometry is None or stamp_ns >= self._odometry.stamp_ns:
            self._odometry = o
        self._mark("odometry", stamp_ns)
        if not self._initialised or not self._advance(stamp_ns):
            return
        cfg = self.config
        speed, yaw_rate = odometry_speed_yaw_rate(float(o.left_mps), float(o.right_mps), self.track_gauge_m,
                                                  *self._tilt())
        difference = abs(float(o.right_mps) - float(o.left_mps))
        speed_std = cfg.odometry_speed_std_mps + cfg.odometry_speed_slip_std_per_mps * difference
        yaw_rate_std = cfg.odometry_yaw_rate_std_radps + cfg.odometry_yaw_rate_slip_fraction * abs(yaw_rate)
        r = np.array([[speed_std ** 2, 0.0], [0.0, yaw_rate_std ** 2]])  # np.diag's matrix, built directly
        hx, h = odometry_model(self._ekf.x)
        applied, _ = self._ekf.update(np.array([[speed], [yaw_rate]]), hx, h, r, self._gate_2)
        if not applied:
            self._counters.odometry_rejected += 1

    def _on_gnss(self, stamp_ns: int, g: GnssFix, _payload) -> None:
        cfg = self.config
        if self._last_fix is None or stamp_ns >= self._last_fix.stamp_ns:
            self._last_fix = g
        if not gnss_usable(g, cfg):
            self._counters.gnss_no_fix += 1
            return
        self._last_usable_fix_ns = stamp_ns if self._last_usable_fix_ns is None else max(self._last_usable_fix_ns,
                                                                                         stamp_ns)
        z = self._gnss_xy(g)
        if z is None:
            return
        std = max(float(g.horizontal_std_m), cfg.gnss_min_std_m)
        r = np.eye(2) * std ** 2
        if self._initialised:
            self._advance(stamp_ns)  # may drop the estimate after a long gap: then this fix initialises
        if not self._initialised:
            self._initialise(stamp_ns, z, std, g)
            return
        lever = antenna_offset_world(0.0, *self._tilt(), self._lever)
        hx, h = gnss_model(self._ekf.x, lever)
        applied, nis = self._ekf.update(z, hx, h, r, self._gate_2)
        self._last_gnss_nis = nis
        realigned = self._gnss_velocity(g, stamp_ns)
        if applied:
            self._counters.gnss_accepted += 1
            self._last_gnss_accepted_ns = stamp_ns
            self._gnss_streak.accepted()
            self._gnss_drift_streak.accepted()
            return
        self._counters.gnss_rejected += 1
        small = float(np.hypot(*(z - hx)[:, 0])) <= cfg.gnss_drift_reinit_m
        drift = self._gnss_drift_streak.rejected(stamp_ns, z - hx) if small else self._gnss_drift_streak.accepted()
        # a speed re-aligned this epoch says the dead-reckoned position is wrong too (the rejected velocity
        # update left the position as hx saw it)
        if self._gnss_streak.rejected(stamp_ns, z - hx) or drift or realigned:
            self._gnss_streak.accepted()
            self._gnss_drift_streak.accepted()
            x, p = self._ekf.x.copy(), self._ekf.P.copy()
            x[X, 0] += z[0, 0] - hx[0, 0]
            x[Y, 0] += z[1, 0] - hx[1, 0]
            _reset_block(p, (X, Y), std ** 2)
            self._ekf.set(x, p)
            self._counters.gnss_reinitialisations += 1
            self._last_gnss_accepted_ns = stamp_ns

    def _gnss_velocity(self, g: GnssFix, stamp_ns: int) -> bool:
        """Ground velocity update: z = (v_e, v_n), h(x) = v (cos θ, sin θ); gated like the position. True
        when its rejection completed a streak that re-aligned the speed (``_realign_speed``)."""
        ve, vn = float(g.velocity_east_mps), float(g.velocity_north_mps)
        if not (math.isfinite(ve) and math.isfinite(vn)) or math.hypot(ve, vn) > 100.0:
            return False
        x = self._ekf.x
        v, yaw = float(x[V, 0]), float(x[YAW, 0])
        c, s = math.cos(yaw), math.sin(yaw)
        hx = np.array([[v * c], [v * s]])
        h = np.zeros((2, DIM))
        h[0, YAW], h[0, V] = -v * s, c
        h[1, YAW], h[1, V] = v * c, s
        r = np.eye(2) * self.config.gnss_velocity_std_mps ** 2
        z = np.array([[ve], [vn]])
        applied, _ = self._ekf.update(z, hx, h, r, self._gate_2)
        if applied:
            self._speed_streak.accepted()
            return False
        self._counters.gnss_velocity_rejected += 1
        if self.config.gnss_speed_realign_after_s > 0.0 and self._speed_streak.rejected(stamp_ns, z - hx):
            self._realign_speed(ve * c + vn * s, stamp_ns)
            return True
        return False

    def _realign_speed(self, ground_speed_mps: float, stamp_ns: int) -> None:
        """v := the GNSS ground speed along the heading; track_slip := the belts' excess over it (eq. of
        odometry_model: belt = v (1 + slip)) where the latest odometry is fresh and the vehicle moves at
        slip_realign_min_speed_mps or more — else the slip is kept (a standing vehicle's belts say nothing
        of it). Both states lose their correlations (_reset_block)."""
        cfg = self.config
        x, p = self._ekf.x.copy(), self._ekf.P.copy()
        x[V, 0] = ground_speed_mps
        _reset_block(p, (V,), cfg.gnss_velocity_std_mps ** 2)
        o = self._odometry
        if (o is not None and abs(stamp_ns - o.stamp_ns) <= int(cfg.max_sample_lag_s * NS_PER_S)
                and abs(ground_speed_mps) >= cfg.slip_realign_min_speed_mps):
            belt, _ = odometry_speed_yaw_rate(float(o.left_mps), float(o.right_mps), self.track_gauge_m,
                                              *self._tilt())
            x[SLIP, 0] = min(max(belt / ground_speed_mps - 1.0, MIN_SLIP), MAX_SLIP)
            _reset_block(p, (SLIP,), cfg.initial_track_slip_std ** 2)
        self._ekf.set(x, p)
        self._counters.speed_realignments += 1

    def _gnss_xy(self, g: GnssFix) -> np.ndarray | None:
        """The fix in the world frame as a (2, 1) column, or None (rejected, counted)."""
        try:
            x, y = self.frame.from_latlon(float(g.latitude_deg), float(g.longitude_deg))
            x, y = float(x), float(y)
        except Exception as exc:  # pyproj raises its own errors on projection failure
            self._reject(f"gnss position ({g.latitude_deg}, {g.longitude_deg}) does not project: {exc}")
            return None
        if not (math.isfinite(x) and math.isfinite(y)) or math.hypot(x, y) > self.config.max_distance_from_origin_m:
            self._reject(f"gnss position ({g.latitude_deg}, {g.longitude_deg}) is {math.hypot(x, y):.0f} m from "
                         f"the frame origin (limit {self.config.max_distance_from_origin_m:.0f} m)")
            return None
        return np.array([[x], [y]])

    def _fresh(self, sample, stamp_ns: int) -> bool:
        return sample is not None and abs(stamp_ns - sample.stamp_ns) <= self._max_lag_ns

    def _initial_heading(self, stamp_ns: int, g: GnssFix) -> tuple[str, float, float] | None:
        """(source, yaw, yaw variance) of the first of ``initial_heading_sources`` at hand for the fix at
        ``stamp_ns``, or None: wait."""
        cfg = self.config
        for source in cfg.initial_heading_sources:
            if source == "attitude" and self._fresh(self._attitude, stamp_ns):
                return source, wrap_angle(float(self._attitude.yaw_rad)), cfg.attitude_yaw_std_rad ** 2
            if source == "gnss_heading" and self._fresh(self._heading, stamp_ns):
                h = self._heading
                return source, wrap_angle(float(h.yaw_rad)), max(float(h.std_rad), cfg.gnss_heading_min_std_rad) ** 2
            if source == "course_over_ground":
                speed, course = g.ground_speed_mps, g.course_over_ground_rad
                if math.isfinite(speed) and math.isfinite(course) and speed >= cfg.cog_min_speed_mps:
                    if self._fresh(self._odometry, stamp_ns) and \
                            0.5 * (float(self._odometry.left_mps) + float(self._odometry.right_mps)) < REVERSING_MPS:
                        course += math.pi
                    return source, wrap_angle(course), math.atan2(cfg.gnss_velocity_std_mps, speed) ** 2
        return None

    def _initialise(self, stamp_ns: int, z: np.ndarray, std_m: float, g: GnssFix) -> None:
        cfg = self.config
        heading = self._initial_heading(stamp_ns, g)
        if heading is None:
            return  # wait for a heading to go with a fix (waiting_for says which)
        source, yaw, yaw_var = heading
        a = self._attitude if self._fresh(self._attitude, stamp_ns) else None
        roll, pitch = (float(a.roll_rad), float(a.pitch_rad)) if a is not None else (0.0, 0.0)
        tilted = antenna_offset_world(0.0, roll, pitch, self._lever)
        c, s = math.cos(yaw), math.sin(yaw)
        x0 = np.zeros((DIM, 1))
        x0[X, 0] = z[0, 0] - (c * tilted[0] - s * tilted[1])
        x0[Y, 0] = z[1, 0] - (s * tilted[0] + c * tilted[1])
        x0[YAW, 0] = yaw
        speed_var = cfg.initial_speed_std_mps ** 2
        o = self._odometry
        if self._fresh(o, stamp_ns):
            x0[V, 0], x0[W, 0] = odometry_speed_yaw_rate(float(o.left_mps), float(o.right_mps), self.track_gauge_m,
                                                         roll, pitch)
        elif source != "attitude" and math.isfinite(g.ground_speed_mps):
            x0[V, 0] = float(g.velocity_east_mps) * c + float(g.velocity_north_mps) * s  # along the heading
            speed_var = cfg.gnss_velocity_std_mps ** 2
        p0 = np.diag([std_m ** 2, std_m ** 2, yaw_var, speed_var,
                      cfg.initial_yaw_rate_std_radps ** 2, cfg.initial_gyro_bias_std_radps ** 2,
                      cfg.initial_track_slip_std ** 2])
        self._ekf.set(x0, p0)
        self._t_ns = stamp_ns
        self._initialised = True
        self._initialised_from = source
        self._counters.gnss_accepted += 1
        self._last_gnss_accepted_ns = stamp_ns

    # ------------------------------------------------------------------ output

    def waiting_for(self, now_ns: int) -> str:
        """What initialisation waits for at ``now_ns``, in plain words ("" once initialised): see
        waiting_for.py."""
        if self._initialised:
            return ""
        return waiting_for(self.config, now_ns, last_fix=self._last_fix, last_usable_fix_ns=self._last_usable_fix_ns,
                           attitude=self._attitude, heading=self._heading)

    def _output(self, now_ns: int) -> EstimatorOutput:
        cfg = self.config
        last = self._last_ns
        stale = tuple(k for k, timeout_ns in self._timeouts_ns if last[k] is None or now_ns - last[k] > timeout_ns)
        if self._initialised and now_ns - self._t_ns > MAX_GAP_S * NS_PER_S:
            self._drop_estimate()
        c = self._counters
        common = dict(stamp_ns=now_ns, stale_sensors=stale, gnss_accepted=c.gnss_accepted,
                      gnss_rejected=c.gnss_rejected, gnss_no_fix=c.gnss_no_fix,
                      gnss_reinitialisations=c.gnss_reinitialisations, odometry_rejected=c.odometry_rejected,
                      attitude_rejected=c.attitude_rejected, attitude_realignments=c.attitude_realignments,
                      speed_realignments=c.speed_realignments, gnss_velocity_rejected=c.gnss_velocity_rejected,
                      inputs_rejected=c.inputs_rejected, last_rejection=self._last_rejection,
                      last_gnss_nis=self._last_gnss_nis, heading_rejected=c.heading_rejected,
                      heading_realignments=c.heading_realignments)
        if not self._initialised:
            return EstimatorOutput(initialised=False, x_m=0.0, y_m=0.0, yaw_rad=0.0, speed_mps=0.0,
                                   yaw_rate_radps=0.0, velocity_xy_mps=np.zeros(2),
                                   covariance=np.full((DIM, DIM), np.nan), position_std_m=math.inf,
                                   gyro_bias_radps=0.0, track_slip=0.0, degraded=False, healthy=False,
                                   waiting_for=self.waiting_for(now_ns), **common)
        x, p = self._ekf.predicted((now_ns - self._t_ns) / NS_PER_S)
        p00, p01, p10, p11 = p[:2, :2].ravel().tolist()  # Python floats: the same values, cheaper arithmetic
        position_std_m = _worst_std(((p00, p01), (p10, p11)))
        degraded = now_ns - self._last_gnss_accepted_ns > cfg.gnss_outage_s * NS_PER_S
        healthy = not degraded and not stale and position_std_m <= cfg.max_position_std_m
        s = x.ravel().tolist()
        yaw, v = s[YAW], s[V]
        return EstimatorOutput(initialised=True, x_m=s[X], y_m=s[Y], yaw_rad=yaw, speed_mps=v, yaw_rate_radps=s[W],
                               velocity_xy_mps=np.array([v * math.cos(yaw), v * math.sin(yaw)]),
                               covariance=p.copy(), position_std_m=position_std_m,
                               gyro_bias_radps=s[B], track_slip=s[SLIP], degraded=degraded,
                               healthy=healthy, initialised_from=self._initialised_from, **common)


def _event_order(event: tuple) -> tuple[int, int]:
    """A cycle's samples by stamp, at equal stamps attitude, heading, IMU, odometry, GNSS."""
    return event[0], _KIND_ORDER[event[1]]


_HANDLERS = {"attitude": StateEstimator._on_attitude, "heading": StateEstimator._on_heading,
             "imu": StateEstimator._on_imu, "odometry": StateEstimator._on_odometry, "gnss": StateEstimator._on_gnss}


def _reset_block(p: np.ndarray, indices: tuple[int, ...], variance: float) -> None:
    """In place: the states ``indices`` become uncorrelated with everything, with ``variance`` each."""
    for i in indices:
        p[i, :] = 0.0
        p[:, i] = 0.0
        p[i, i] = variance


def _worst_std(p_xy) -> float:
    """√ of the largest eigenvalue of a 2 × 2 covariance (closed form); ``p_xy`` indexable as [i][j]."""
    a, b, d = p_xy[0][0], p_xy[0][1], p_xy[1][1]
    half_trace = 0.5 * (a + d)
    return math.sqrt(max(half_trace + math.sqrt(max(0.25 * (a - d) ** 2 + b * b, 0.0)), 0.0))
