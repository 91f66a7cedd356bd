"""Roll and pitch from the IMU for a vehicle without an INS attitude (vehicle/estimation/imu_attitude.py: the
Fusion AHRS of imufusion): a static tilt read back, and a lockstep drive on the built-in protocol without its
ATTITUDE message — the estimator starts from the course over ground while a person drives, an operator engages,
and the AHRS's roll and pitch follow the simulator's true attitude on the cross slope."""

import math
import tomllib
from importlib import resources

import numpy as np
import pytest

from can_dbc.signal_map import SignalMap
from can_dbc.values import DriveMode
from can_dbc.vehicle_protocol import ProtocolError, build_protocol
from foundation.config import parse_config
from lab.harness.lockstep_run import Run
from vehicle.estimation import ImuSample
from vehicle.estimation.imu_attitude import STANDARD_GRAVITY, ImuAttitude
from vehicle.runtime.controller import check_feedback_coverage
from vehicle.runtime.runtime_config import SafetyConfig
from vehicle.runtime.stop_details import stale_inputs_detail

TICK_NS = 10_000_000


def test_a_static_tilt_is_read_back_once_the_start_up_has_passed():
    roll, pitch = 0.10, -0.05
    # specific force at rest, body x forward / y left / z up: Rᵀ(0, 0, g) for roll about x, then pitch about y
    f = STANDARD_GRAVITY * np.array([-math.sin(pitch), math.sin(roll) * math.cos(pitch), math.cos(roll) * math.cos(pitch)])
    ahrs = ImuAttitude()
    assert not ahrs.settled and math.isnan(ahrs.roll_rad)
    settled_at = None
    for k in range(500):  # 5 s at 100 Hz
        ahrs.add(ImuSample(k * TICK_NS, np.zeros(3), f))
        if settled_at is None and ahrs.settled:
            settled_at = k
    assert settled_at == pytest.approx(300, abs=2)  # Fusion's start-up: 3 s of high gain
    assert ahrs.roll_rad == pytest.approx(roll, abs=1e-3) and ahrs.pitch_rad == pytest.approx(pitch, abs=1e-3)
    ahrs.add(ImuSample(0, np.array([np.nan, 0, 0]), f))
    assert ahrs.rejected == 1 and ahrs.samples == 500  # a NaN sample is counted, never fed


def _without_attitude():
    raw = tomllib.loads(resources.files("can_dbc").joinpath("maps", "builtin.toml").read_text())
    del raw["messages"]["ATTITUDE"], raw["vehicle_messages"]["ATTITUDE"]
    return build_protocol(["builtin"], parse_config(raw, SignalMap))


def test_without_an_ins_the_imu_gives_roll_and_pitch_and_the_vehicle_engages():
    protocol = _without_attitude()
    run = Run("cross", protocol=protocol, safety=SafetyConfig(engage_when_ready=False))
    try:
        c = run.controller
        assert c.feedback.imu_attitude is not None and "ATTITUDE" not in c.rx.names
        run.vehicle.ecu.set_mode(DriveMode.MANNED)
        run.vehicle.driver_targets = (2.0, 2.0)  # a person drives straight at 2 m/s: the course over ground
        run.run(1.0)
        # 1 s in, Fusion is still in its 3 s start-up: the inputs are not valid, and the reason says why
        detail = stale_inputs_detail(c.rx, c._required, run.hil.now_ns, c.feedback.imu_attitude)
        assert detail.startswith("attitude from the IMU settling (") and not c.feedback.imu_attitude.settled
        errors = []

        def each(r, hil):
            t = r.vehicle.truth()
            if r.controller.feedback.imu_attitude.settled:
                rep = r.controller.feedback.report
                errors.append((rep.roll_rad - t.rpy_rad[0], rep.pitch_rad - t.rpy_rad[1]))
        run.run(3.0, each)
        assert c.estimate.initialised and c.estimate.initialised_from == "course_over_ground"
        run.vehicle.driver_targets = (0.0, 0.0)
        run.vehicle.ecu.set_mode(DriveMode.UNMANNED)
        c.engage_request = True
        start = run.vehicle.truth().position_m[:2].copy()
        run.run(20.0, each)
        assert c.stats.states["ENGAGED"] == 2000  # engaged for all 20 s (2,000 cycles) after the request
        assert np.linalg.norm(run.vehicle.truth().position_m[:2] - start) > 25.0  # ~1.5 m/s mean over 20 s, at least
        e = np.degrees(np.abs(np.array(errors)))
        # measured 2026-12-24 (gain and rejection chosen on `ramp`, reported here on `cross`): roll p50 0.50°,
        # max 1.47°; pitch p50 0.88°, max 1.93° — on a cross slope of up to 8.8° of roll
        assert np.median(e[:, 0]) < 1.0 and e[:, 0].max() < 3.0
        assert np.median(e[:, 1]) < 1.5 and e[:, 1].max() < 3.0
        assert not any(("ATTITUDE", reason) in c.rx.rejections for reason in ("NOT_EXPECTED", "BAD_CRC"))
    finally:
        run.close()


def test_without_attitude_and_without_an_imu_the_protocol_is_refused():
    with pytest.raises(ProtocolError, match="gives no IMU_ACCEL: the estimator needs the IMU's accelerations"):
        check_feedback_coverage({"VEHICLE_STATUS", "IMU_RATES", "ESTOP", "TRACK_SPEED_CMD"}, nmea=True)
