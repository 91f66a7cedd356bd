"""The whole simulated vehicle behind its CAN interface: pybullet world, sensors, ECU (and LiDAR).

``step(now_ns) -> list[can.Message]`` advances the physics by one control period (10 ms) with the
ECU's current track targets and returns the frames the ECU sends at ``now_ns``; ``receive(msg, now_ns)``
hands it a frame off the bus. Sensors sample on their own rates (IMU 100 Hz, attitude 50 Hz, odometry
50 Hz, GNSS 10 Hz, LiDAR 10 Hz when enabled) on the simulation clock, so a lockstep test and the
real-time ``offroad vehicle-sim`` process see the same vehicle.

The drive mode is the ECU's (``mode``, reported as VEHICLE_STATUS.DRIVE_MODE): MANNED, the person's
controls (``driver_targets``) drive; UNMANNED, the controller's commands. ``mode_schedule`` is the
driver's mode switch flipped on the simulation clock: (from_ns, DriveMode) pairs, each applied at the
first ``step`` at or after its time — a run handed over mid-drive (e.g. MANNED -> UNMANNED -> MANNED for
the dataset's manned-only tests). Empty by default: the mode stays the one it was built with.
"""

from __future__ import annotations

import numpy as np

from foundation.geo.local_utm import LocalUtmFrame
from foundation.rates import NS_PER_S
from sim_bridge.lidar_packets.calibrated import CalibratedLidar
from sim_bridge.sensors.gnss import Gnss
from sim_bridge.sensors.imu import Imu
from sim_bridge.sensors.lidar import Lidar, LidarScan
from sim_bridge.sensors.track_odometry import TrackOdometer
from sim_bridge.sim_config import LidarConfig, SimConfig
from sim_bridge.terrain.scenario import Scenario
from sim_bridge.vehicle_ecu import DriveMode, EcuInputs, VehicleEcu

CONTROL_PERIOD_NS = 10_000_000
ATTITUDE_PERIOD_NS = 20_000_000
ODOMETRY_PERIOD_NS = 20_000_000
GNSS_PERIOD_NS = 100_000_000
LIDAR_PERIOD_NS = 100_000_000
ATTITUDE_NOISE_RAD = 0.002


class SimulatedVehicle:
    def __init__(self, scenario: Scenario, config: SimConfig, db, mode: DriveMode = DriveMode.UNMANNED,
                 lidar_config: LidarConfig | None = None, lidar_sweep: bool = False,
                 mode_schedule: tuple[tuple[int, DriveMode], ...] = (), lidar_calibration=None,
                 world: str = "pybullet", authenticator=None):
        """``lidar_sweep``: cast the revolution sector by sector, one per 10 ms cycle from that cycle's
        pose (a spinning sensor's motion skew; the cost spread so the loop stays real-time), instead of
        all rays at the revolution's start. ``mode_schedule``: (from_ns, DriveMode) switches of the drive
        mode during the run (the module docstring). ``lidar_calibration``: a vendor calibration
        (``LaserCalibration``, vehicle/pointcloud/laser_calibration.py) whose lasers the LiDAR casts
        (``CalibratedLidar``; ``lidar_config.beams`` must be its laser count), None: evenly spaced beams.
        ``world``: "pybullet" (the physics) or "kinematic" (sim_bridge/world/kinematic_world.py: skid-steer
        kinematics on the height map, no LiDAR — for a host where pybullet cannot keep real time)."""
        self.scenario, self.config = scenario, config
        if world == "kinematic":
            if lidar_config is not None:
                raise ValueError("the kinematic world has no LiDAR: drop the LiDAR or use world = 'pybullet'")
            from sim_bridge.world.kinematic_world import KinematicWorld

            self.world = KinematicWorld(scenario, config)
        elif world == "pybullet":
            from sim_bridge.world.physics_world import PhysicsWorld

            self.world = PhysicsWorld(scenario, config)
        else:
            raise ValueError(f"world {world!r}: expected 'pybullet' or 'kinematic'")
        self.frame = LocalUtmFrame(scenario.origin_lat_deg, scenario.origin_lon_deg)
        seeds = np.random.SeedSequence([config.seed, scenario.seed, 7]).spawn(5)
        imu_rng, gnss_rng, odo_rng, att_rng, lidar_rng = (np.random.default_rng(s) for s in seeds)
        self.imu = Imu(config.imu, imu_rng, CONTROL_PERIOD_NS / NS_PER_S)
        self.gnss = Gnss(config.gnss, self.frame, gnss_rng)
        self.odometer = TrackOdometer(config.odometry, odo_rng)
        self._att_rng = att_rng
        if lidar_config is not None and lidar_calibration is not None:
            self.lidar = CalibratedLidar(self.world.client, lidar_config, lidar_calibration, lidar_rng,
                                         scenario.heightmap)
        else:
            self.lidar = (Lidar(self.world.client, lidar_config, lidar_rng, scenario.heightmap)
                          if lidar_config is not None else None)
        self.ecu = VehicleEcu(db, mode, authenticator=authenticator)  # authenticator: signs its ESTOP (secoc)
        self.estop_active = False
        self._dt_ns = int(round(config.physics.timestep_s * NS_PER_S))
        if CONTROL_PERIOD_NS % self._dt_ns:
            raise ValueError(f"physics.timestep_s {config.physics.timestep_s} does not divide the 10 ms control period")
        self._odometry = (0.0, 0.0)
        self._truth = None  # (world.steps, VehicleTruth) of the state last read
        self.last_scan: LidarScan | None = None
        self.last_gnss = None  # the newest GNSS measurement (GnssMeasurement), for an NMEA receiver's output
        self._sweep = lidar_sweep
        self._sweep_ranges: np.ndarray | None = None
        self._sweep_stamp_ns = 0
        self.applied_targets: tuple[float, float] = (0.0, 0.0)
        self.driver_targets: tuple[float, float] | None = None  # MANNED: the person's controls (sim_bridge/human)
        self.mode_schedule: list[tuple[int, DriveMode]] = sorted(
            (int(t), DriveMode(m)) for t, m in mode_schedule)  # pending switches, the next first

    @property
    def mode(self) -> DriveMode:
        """The drive mode the ECU is in (and reports, unless the e-stop is active)."""
        return self.ecu.state.mode

    @mode.setter
    def mode(self, mode: DriveMode) -> None:
        self.ecu.set_mode(mode)

    def receive(self, msg, now_ns: int) -> None:
        self.ecu.receive(msg, now_ns)

    def truth(self):
        """The chassis's ground truth now: read from the world once per physics state (the loop, the
        sensors and a harness all ask between two steps), its arrays read-only as they are shared."""
        steps = getattr(self.world, "steps", None)
        if steps is None:  # a world that does not count its steps: read every time
            return self.world.vehicle.truth()
        if self._truth is None or self._truth[0] != steps:
            truth = self.world.vehicle.truth()
            for a in (truth.position_m, truth.quaternion_xyzw, truth.rpy_rad, truth.velocity_mps,
                      truth.angular_velocity_radps):
                a.flags.writeable = False
            self._truth = (steps, truth)
        return self._truth[1]

    def rotation(self, truth) -> np.ndarray:
        return self.world.rotation(truth.quaternion_xyzw)

    def step(self, now_ns: int) -> list:
        """Sense at ``now_ns``, send the due frames, then drive the physics to ``now_ns + 10 ms``."""
        while self.mode_schedule and self.mode_schedule[0][0] <= now_ns:
            self.mode = self.mode_schedule.pop(0)[1]
        truth = self.truth()
        rot = self.rotation(truth)
        imu = self.imu.measure(rot, truth.velocity_mps, truth.angular_velocity_radps, now_ns)
        attitude = None
        if now_ns % ATTITUDE_PERIOD_NS == 0:
            attitude = tuple(float(a) for a in truth.rpy_rad + self._att_rng.normal(0.0, ATTITUDE_NOISE_RAD, 3))
        if now_ns % ODOMETRY_PERIOD_NS == 0:
            m = self.odometer.measure(truth.track_speed_left_mps, truth.track_speed_right_mps, now_ns)
            self._odometry = (m.left_mps, m.right_mps)
        gnss = None
        if now_ns % GNSS_PERIOD_NS == 0:
            antenna = truth.position_m + rot @ np.array([0.0, 0.0, self.config.gnss.antenna_height_m])
            gnss = self.gnss.measure(antenna, truth.velocity_mps, now_ns, now_ns / NS_PER_S)
            self.last_gnss = gnss
        if self.lidar is not None:
            self._sense_lidar(now_ns)
        frames = self.ecu.step(EcuInputs(self._odometry, imu, attitude, gnss, self.estop_active), now_ns)
        if self.estop_active:
            left, right = 0.0, 0.0
        elif self.ecu.state.mode == DriveMode.MANNED:  # the driver drives; CAN commands are ignored
            left, right = self.driver_targets if self.driver_targets is not None else (0.0, 0.0)
        else:
            left, right = self.ecu.targets(now_ns)
        self.applied_targets = (left, right)
        for _ in range(CONTROL_PERIOD_NS // self._dt_ns):
            self.world.step(left, right)
        return frames

    def _sense_lidar(self, now_ns: int) -> None:
        origin, lidar_rot = self.world.vehicle.lidar_origin_world()
        if not self._sweep:
            if now_ns % LIDAR_PERIOD_NS == 0:
                self.last_scan = self.lidar.scan(origin, lidar_rot, now_ns)
            return
        sectors = LIDAR_PERIOD_NS // CONTROL_PERIOD_NS
        k = (now_ns % LIDAR_PERIOD_NS) // CONTROL_PERIOD_NS
        steps = self.lidar.config.azimuth_steps
        first, last = (k * steps) // sectors, ((k + 1) * steps) // sectors
        if k == 0:
            self._sweep_ranges = np.full((self.lidar.config.beams, steps), np.nan, dtype=np.float32)
            self._sweep_stamp_ns = now_ns
        if self._sweep_ranges is None:
            return  # joined mid-revolution: wait for the next one
        part = self.lidar.cast_rays(origin, lidar_rot, self.lidar.column_rays(first, last - first))
        self._sweep_ranges[:, first:last] = part.reshape(self.lidar.config.beams, last - first)  # beam-major
        if k == sectors - 1:
            ranges = self._sweep_ranges
            self.last_scan = LidarScan(self._sweep_stamp_ns, ranges, self.lidar.points_of(ranges), self.lidar.ring)
            self._sweep_ranges = None

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> "SimulatedVehicle":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

