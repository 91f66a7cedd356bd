"""Accepted feedback frames -> this cycle's estimator inputs and the vehicle's reported state.

IMU_RATES and IMU_ACCEL of one 10 ms sample are joined (the accel frame completes the sample);
GNSS_LATITUDE and GNSS_LONGITUDE are paired by their shared alive counter (docs/can_protocol.md) and
completed with the latest GNSS_STATUS; a half fix (its partner lost or rejected) is never used. A vehicle
without ATTITUDE gets roll and pitch from its IMU samples (``imu_attitude``, vehicle/estimation/imu_attitude.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vehicle.estimation import AttitudeSample, EstimatorInputs, GnssFix, ImuSample, TrackSpeeds

FEEDBACK_MESSAGES = ("VEHICLE_STATUS", "IMU_RATES", "IMU_ACCEL", "ATTITUDE", "GNSS_LATITUDE", "GNSS_LONGITUDE",
                     "GNSS_STATUS", "GNSS_VELOCITY", "ESTOP", "OPERATOR_REQUEST")
REQUIRED_MESSAGES = ("VEHICLE_STATUS", "IMU_RATES", "IMU_ACCEL", "ATTITUDE", "ESTOP")  # GNSS may drop out


@dataclass
class VehicleReport:
    drive_mode: int | None = None  # DriveMode value from VEHICLE_STATUS
    vehicle_faults: int = 0
    left_speed_mps: float = 0.0
    right_speed_mps: float = 0.0
    estop_active: bool = False
    roll_rad: float = 0.0  # the INS attitude (ATTITUDE), or the IMU's AHRS where there is none
    pitch_rad: float = 0.0
    gnss_ground_speed_mps: float = float("nan")  # |(VEL_EAST, VEL_NORTH)| of the last GNSS_VELOCITY


class FeedbackAssembler:
    def __init__(self, imu_attitude=None):
        """``imu_attitude``: an ``ImuAttitude`` for a protocol without ATTITUDE (None: roll and pitch from it)."""
        self.report = VehicleReport()
        self.imu_attitude = imu_attitude
        self._gyro: tuple[int, np.ndarray] | None = None
        self._lat: tuple[int, dict] | None = None
        self._lon: tuple[int, dict] | None = None
        self._gnss_status: dict | None = None
        self._gnss_velocity: tuple[float, float] | None = None
        self.unpaired_gnss = 0
        self._reset_cycle()

    def _reset_cycle(self) -> None:
        self._imu: list[ImuSample] = []
        self._attitude: AttitudeSample | None = None
        self._odometry: TrackSpeeds | None = None
        self._gnss: GnssFix | None = None

    def add(self, name: str, signals: dict, counter: int | None, rx_ns: int) -> None:
        if name == "IMU_RATES":
            self._gyro = (rx_ns, np.array([signals["GYRO_X"], signals["GYRO_Y"], signals["GYRO_Z"]], dtype=float))
        elif name == "IMU_ACCEL" and self._gyro is not None:
            accel = np.array([signals["ACCEL_X"], signals["ACCEL_Y"], signals["ACCEL_Z"]], dtype=float)
            sample = ImuSample(rx_ns, self._gyro[1], accel)
            self._imu.append(sample)
            self._gyro = None
            if self.imu_attitude is not None:
                self.imu_attitude.add(sample)
                self.report.roll_rad, self.report.pitch_rad = self.imu_attitude.roll_rad, self.imu_attitude.pitch_rad
        elif name == "ATTITUDE":
            self._attitude = AttitudeSample(rx_ns, float(signals["ROLL"]), float(signals["PITCH"]), float(signals["YAW"]))
            self.report.roll_rad, self.report.pitch_rad = self._attitude.roll_rad, self._attitude.pitch_rad
        elif name == "VEHICLE_STATUS":
            r = self.report
            r.drive_mode = int(signals["DRIVE_MODE"])
            r.vehicle_faults = int(signals["VEHICLE_FAULTS"])
            r.left_speed_mps, r.right_speed_mps = float(signals["LEFT_SPEED_MEAS"]), float(signals["RIGHT_SPEED_MEAS"])
            self._odometry = TrackSpeeds(rx_ns, r.left_speed_mps, r.right_speed_mps)
        elif name == "ESTOP":
            self.report.estop_active = int(signals["ESTOP_ACTIVE"]) == 1
        elif name == "GNSS_STATUS":
            self._gnss_status = dict(signals)
        elif name == "GNSS_VELOCITY":
            self._gnss_velocity = (float(signals["VEL_EAST"]), float(signals["VEL_NORTH"]))
            self.report.gnss_ground_speed_mps = float(np.hypot(*self._gnss_velocity))
        elif name == "GNSS_LATITUDE":
            self._lat = (counter, dict(signals))
            self._pair_gnss(rx_ns)
        elif name == "GNSS_LONGITUDE":
            self._lon = (counter, dict(signals))
            self._pair_gnss(rx_ns)

    def _pair_gnss(self, rx_ns: int) -> None:
        if self._lat is None or self._lon is None:
            return
        if self._lat[0] != self._lon[0]:  # halves of different fixes: keep the newer half, wait for its partner
            self.unpaired_gnss += 1
            return
        lat, lon, st = self._lat[1], self._lon[1], self._gnss_status or {}
        ve, vn = self._gnss_velocity if self._gnss_velocity is not None else (float("nan"), float("nan"))
        self._gnss = GnssFix(rx_ns, float(lat["LATITUDE"]), float(lon["LONGITUDE"]), float(lat["ALTITUDE"]),
                             float(lon["HORIZONTAL_STD"]), int(st.get("FIX_TYPE", 1)), int(st.get("SATELLITES", 0)),
                             float(st.get("HDOP", 99.0)), ve, vn)
        self._gnss_velocity = None
        self._lat = self._lon = None

    def take(self) -> EstimatorInputs:
        """The inputs gathered since the last call (then cleared)."""
        out = EstimatorInputs(self._imu, self._attitude, self._odometry, self._gnss)
        self._reset_cycle()
        return out
