"""The `offroad sim` job: drive a scenario's route with the route follower, sensing and recording.

One loop over fixed physics steps of integer nanoseconds; a sensor samples at the steps where its
period divides the time, so a run of D seconds holds exactly rate × D samples of each channel.
The follower sees the ground-truth pose and its track speeds drive the simulated vehicle directly: this
job records the world, it does not exercise the controller (the closed loop over CAN with the estimated
state is `offroad demo`, lab/harness/demo_runner.py).

The log is kill-safe (foundation/mcap/recorder.py): a kill leaves every chunk finished before it. A set
``stop`` event (SIGTERM or Ctrl-C in `offroad sim`) ends the loop before the next step and the file is
closed as at the end of a full run, with its summary.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from foundation.geo.local_utm import LocalUtmFrame
from foundation.mcap.recorder import McapRecorder
from foundation.rates import NS_PER_S, rate
from perception import map_channels
from perception.ego_state import EgoState, MapInputError, SensorMount, lidar_mount
from perception.map_builder import MapBuilder, MapInputs
from sim_bridge.recording import channels
from sim_bridge.route_follower import FollowerConfig, Pose2D, RouteFollower
from sim_bridge.sensors.gnss import Gnss
from sim_bridge.sensors.imu import Imu
from sim_bridge.sensors.lidar import Lidar
from sim_bridge.sensors.track_odometry import TrackOdometer
from sim_bridge.sim_config import SimConfig
from sim_bridge.terrain.scenario import Scenario
from sim_bridge.world.physics_world import PhysicsWorld

DEFAULT_EPOCH_NS = 1_700_000_000 * NS_PER_S  # log times = this + sim time: deterministic, plausible dates


@dataclass
class SimSummary:
    scenario: str
    duration_s: float
    setup_s: float  # terrain into pybullet, vehicle settle
    wall_s: float  # the simulation loop itself
    distance_m: float
    goal_reached_s: float | None
    mean_abs_cross_track_m: float
    max_abs_roll_deg: float
    max_abs_pitch_deg: float
    lidar_scans: int
    lidar_wall_ms_median: float
    maps_wall_ms_median: float | None = None
    map_rejections: int = 0  # scans whose map inputs were malformed (counted, not fatal)
    message_counts: dict[str, int] = field(default_factory=dict)
    stopped: bool = False  # ended by the stop event before the requested duration

    @property
    def real_time_factor(self) -> float:
        return self.duration_s / self.wall_s if self.wall_s > 0 else float("inf")

    def line(self) -> str:
        goal = f"goal at {self.goal_reached_s:.1f} s" if self.goal_reached_s is not None else "goal not reached"
        if self.stopped:
            goal += ", stopped early"
        maps = f", maps {self.maps_wall_ms_median:.1f} ms median" if self.maps_wall_ms_median is not None else ""
        if self.map_rejections:
            maps += f" ({self.map_rejections} scans rejected)"
        return (f"{self.scenario}: {self.duration_s:.0f} s simulated in {self.wall_s:.1f} s after {self.setup_s:.1f} s setup "
                f"(real-time factor {self.real_time_factor:.2f}), {self.distance_m:.0f} m driven, {goal}, "
                f"mean |cross-track| {self.mean_abs_cross_track_m:.2f} m, max |roll| {self.max_abs_roll_deg:.1f}°, "
                f"max |pitch| {self.max_abs_pitch_deg:.1f}°, {self.lidar_scans} scans "
                f"({self.lidar_wall_ms_median:.0f} ms median){maps}, {sum(self.message_counts.values())} messages")


def run_sim(scenario: Scenario, config: SimConfig, duration_s: float, out_path, progress: bool = True,
            follower_config: FollowerConfig = FollowerConfig(), epoch_ns: int = DEFAULT_EPOCH_NS,
            stop: threading.Event | None = None, live=None) -> SimSummary:
    """``live``: a LiveView (foundation/mcap/live_view.py) serving the recording's channels as they are written."""
    if not (duration_s > 0 and np.isfinite(duration_s)):  # inf: a run that never ends nor writes its summary
        raise ValueError(f"duration must be > 0 s and finite, got {duration_s}")
    dt_ns = int(round(config.physics.timestep_s * NS_PER_S))
    periods = {name: rate(name).period_ns for name in ("lidar", "gnss", "imu", "track_odometry", "ground_truth", "control")}
    for name, period in periods.items():
        if period % dt_ns:
            raise ValueError(f"physics.timestep_s {config.physics.timestep_s} does not divide the {name} period")
    rng = np.random.SeedSequence([config.seed, scenario.seed])
    lidar_rng, gnss_rng, imu_rng, odo_rng = (np.random.default_rng(s) for s in rng.spawn(4))
    frame = LocalUtmFrame(scenario.origin_lat_deg, scenario.origin_lon_deg)
    n_steps = int(round(duration_s * NS_PER_S)) // dt_ns
    started = time.perf_counter()
    with PhysicsWorld(scenario, config) as world, McapRecorder(out_path, live=live) as rec:
        veh = world.vehicle
        lidar = Lidar(world.client, config.lidar, lidar_rng, scenario.heightmap)
        gnss = Gnss(config.gnss, frame, gnss_rng)
        imu = Imu(config.imu, imu_rng, periods["imu"] / NS_PER_S)
        odometer = TrackOdometer(config.odometry, odo_rng)
        mount = lidar_mount(config.vehicle.geometry)
        maps = MapBuilder(config.maps, mount) if config.recording.maps else None
        if maps is not None:
            map_channels.write_config(rec, config.maps)
        follower = RouteFollower(scenario.route_xy_m, config.vehicle.geometry.track_gauge_m, follower_config)
        origin, rot = veh.lidar_origin_world()
        truth = veh.truth()
        lidar_offset = rot.T @ (origin - truth.position_m)
        rec.add_metadata("scenario", {"name": scenario.name, "seed": scenario.seed, "description": scenario.description,
                                      "duration_s": duration_s, "config_seed": config.seed})
        channels.write_static(rec, scenario, lidar_offset, frame.zone, frame.to_latlon(*scenario.route_xy_m.T), epoch_ns,
                              (0.0, 0.0, config.gnss.antenna_height_m))
        command = (0.0, 0.0)
        setup_s = time.perf_counter() - started
        loop_started = time.perf_counter()
        cross_track, rolls, pitches, lidar_ms, map_ms = [], [], [], [], []
        map_rejections = 0
        distance, last_xy, goal_s = 0.0, truth.position_m[:2].copy(), None
        bar = tqdm(total=n_steps * dt_ns / NS_PER_S, unit="sim s", disable=not progress, leave=False,
                   desc=f"sim {scenario.name}", bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} sim s [{elapsed}<{remaining}]")
        steps_done = 0
        for k in range(n_steps):
            if stop is not None and stop.is_set():
                break
            steps_done = k + 1
            t_ns = k * dt_ns
            log_ns = epoch_ns + t_ns
            truth = veh.truth()
            if t_ns % periods["imu"] == 0 or t_ns % periods["gnss"] == 0:  # only where a sensor needs it
                rot = np.array(world.client.getMatrixFromQuaternion(truth.quaternion_xyzw.tolist())).reshape(3, 3)
            if t_ns % periods["ground_truth"] == 0:
                channels.write_truth(rec, truth, log_ns)
                rolls.append(truth.rpy_rad[0])
                pitches.append(truth.rpy_rad[1])
            if t_ns % periods["imu"] == 0:
                channels.write_imu(rec, imu.measure(rot, truth.velocity_mps, truth.angular_velocity_radps, log_ns), log_ns)
            if t_ns % periods["track_odometry"] == 0:
                channels.write_odometry(rec, odometer.measure(truth.track_speed_left_mps, truth.track_speed_right_mps,
                                                              log_ns), log_ns)
            if t_ns % periods["gnss"] == 0:
                antenna = truth.position_m + rot @ np.array([0.0, 0.0, config.gnss.antenna_height_m])
                channels.write_gnss(rec, gnss.measure(antenna, truth.velocity_mps, log_ns, t_ns / NS_PER_S), log_ns)
            if t_ns % periods["lidar"] == 0:
                t0 = time.perf_counter()
                origin, lidar_rot = veh.lidar_origin_world()
                scan = lidar.scan(origin, lidar_rot, log_ns)
                lidar_ms.append((time.perf_counter() - t0) * 1e3)
                channels.write_lidar(rec, scan, log_ns)
                if maps is not None:
                    t0 = time.perf_counter()
                    try:
                        ego = ego_from_truth(origin, lidar_rot, truth.velocity_mps, mount)
                        stack = maps.step(MapInputs(scan.points_sensor, ego, scenario.route_xy_m), log_ns)
                    except MapInputError:  # counted, never fatal to the loop (the scan itself is recorded)
                        map_rejections += 1
                    else:
                        map_ms.append((time.perf_counter() - t0) * 1e3)
                        map_channels.write_maps(rec, stack, mount, scan.stamp_ns, map_ms[-1], log_ns)
            if t_ns % periods["control"] == 0:
                yaw = truth.rpy_rad[2]
                speed = float(np.dot(truth.velocity_mps[:2], [np.cos(yaw), np.sin(yaw)]))
                cmd = follower.step(Pose2D(truth.position_m[0], truth.position_m[1], yaw, speed), log_ns)
                command = (cmd.left_mps, cmd.right_mps)
                if cmd.goal_reached and goal_s is None:
                    goal_s = t_ns / NS_PER_S
                if not cmd.goal_reached:
                    cross_track.append(abs(cmd.cross_track_m))
            world.step(*command)
            xy = truth.position_m[:2]
            distance += float(np.hypot(*(xy - last_xy)))
            last_xy = xy.copy()
            if t_ns % NS_PER_S == 0 and k:
                bar.update(1.0)
        bar.close()
        loop_wall_s = time.perf_counter() - loop_started
        counts = dict(rec.message_counts)
    return SimSummary(
        scenario=scenario.name, duration_s=steps_done * dt_ns / NS_PER_S, setup_s=setup_s, wall_s=loop_wall_s,
        distance_m=distance, goal_reached_s=goal_s,
        mean_abs_cross_track_m=float(np.mean(cross_track)) if cross_track else 0.0,
        max_abs_roll_deg=float(np.rad2deg(np.max(np.abs(rolls), initial=0.0))),
        max_abs_pitch_deg=float(np.rad2deg(np.max(np.abs(pitches), initial=0.0))),  # initial: a run stopped at once
        lidar_scans=len(lidar_ms), lidar_wall_ms_median=float(np.median(lidar_ms)) if lidar_ms else 0.0,
        maps_wall_ms_median=float(np.median(map_ms)) if map_ms else None, map_rejections=map_rejections,
        message_counts=counts, stopped=steps_done < n_steps,
    )


def ego_from_truth(lidar_origin_world: np.ndarray, body_to_world: np.ndarray, velocity_world_mps: np.ndarray,
                   mount: SensorMount) -> EgoState:
    """Footprint = LiDAR origin minus the mount offset; velocity rotated into the map frame (yaw only)."""
    yaw = float(np.arctan2(body_to_world[1, 0], body_to_world[0, 0]))
    c, s = np.cos(yaw), np.sin(yaw)
    vx, vy = velocity_world_mps[0], velocity_world_mps[1]
    return EgoState.from_rotation(lidar_origin_world - body_to_world @ mount.translation_m, body_to_world,
                                  np.array([c * vx + s * vy, -s * vx + c * vy]))
