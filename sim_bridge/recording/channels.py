"""The simulator's MCAP channels: topic names, JSON Schemas, and one writer function per record.

What the vehicle measures: /lidar/points, /gnss/fix, /gnss/status, /imu, /odometry/tracks, /route.
Ground truth, kept apart under /ground_truth/ and never read by anything that learns: /ground_truth/pose,
/ground_truth/terrain. With no controller (no estimate), the true pose gives the map → odom → base_link
transforms on /tf; /tf_static, /route/scene, /lidar/points and /gnss/fix are written by the writers every
command's log shares (foundation/mcap/vehicle_frames.py), so Foxglove opens a simulator log as it opens a
run's (docs/foxglove.md).
"""

from __future__ import annotations

import math

import numpy as np

from foundation.mcap import foxglove_messages as fm
from foundation.mcap import vehicle_frames
from foundation.mcap.recorder import McapRecorder
from foundation.mcap.run_context import ROUTE, ROUTE_SCHEMA
from sim_bridge.sensors.gnss import GnssMeasurement
from sim_bridge.sensors.imu import ImuMeasurement
from sim_bridge.sensors.lidar import LidarScan
from sim_bridge.sensors.track_odometry import TrackOdometry
from sim_bridge.terrain.scenario import Scenario
from sim_bridge.world.tracked_vehicle import VehicleTruth

LIDAR = vehicle_frames.POINTS
GNSS_FIX = vehicle_frames.LOCATION_FIX
GNSS_STATUS = "/gnss/status"
IMU = "/imu"
TRACK_ODOMETRY = "/odometry/tracks"
TF = vehicle_frames.TF
TRUTH_POSE = "/ground_truth/pose"
TRUTH_TERRAIN = "/ground_truth/terrain"

WORLD, BASE, LIDAR_FRAME, GNSS_FRAME = (vehicle_frames.MAP, vehicle_frames.BASE_LINK, vehicle_frames.LIDAR_FRAME,
                                       vehicle_frames.GNSS_FRAME)  # the world frame is REP-105's map

_VEC3 = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
IMU_SCHEMA = {"title": "offroad.Imu", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "frame_id": {"type": "string"},
    "angular_velocity_radps": _VEC3, "linear_acceleration_mps2": _VEC3}}
ODOMETRY_SCHEMA = {"title": "offroad.TrackOdometry", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "left_mps": {"type": "number"}, "right_mps": {"type": "number"}}}
GNSS_STATUS_SCHEMA = {"title": "offroad.GnssStatus", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "fix_quality": {"type": "integer"}, "fix_name": {"type": "string"},
    "satellites": {"type": "integer"}, "hdop": {"type": "number"}, "velocity_enu_mps": _VEC3}}


def _finite_or_none(values) -> list:
    return [float(v) if math.isfinite(v) else None for v in values]


def write_lidar(rec: McapRecorder, scan: LidarScan, log_ns: int) -> None:
    vehicle_frames.write_points(rec, scan.points_sensor, scan.ring, scan.stamp_ns, log_ns)


def write_gnss(rec: McapRecorder, m: GnssMeasurement, log_ns: int) -> None:
    rec.write_json(GNSS_STATUS, "offroad.GnssStatus", GNSS_STATUS_SCHEMA, {
        "stamp_ns": m.stamp_ns, "fix_quality": int(m.fix), "fix_name": m.fix.name, "satellites": m.satellites,
        "hdop": m.hdop, "velocity_enu_mps": _finite_or_none(m.velocity_enu_mps)}, log_ns)
    if m.fix:
        vehicle_frames.write_location_fix(rec, m, log_ns)


def write_imu(rec: McapRecorder, m: ImuMeasurement, log_ns: int) -> None:
    rec.write_json(IMU, "offroad.Imu", IMU_SCHEMA, {
        "stamp_ns": m.stamp_ns, "frame_id": BASE, "angular_velocity_radps": m.angular_velocity_radps.tolist(),
        "linear_acceleration_mps2": m.linear_acceleration_mps2.tolist()}, log_ns)


def write_odometry(rec: McapRecorder, m: TrackOdometry, log_ns: int) -> None:
    rec.write_json(TRACK_ODOMETRY, "offroad.TrackOdometry", ODOMETRY_SCHEMA,
                   {"stamp_ns": m.stamp_ns, "left_mps": m.left_mps, "right_mps": m.right_mps}, log_ns)


def write_truth(rec: McapRecorder, truth: VehicleTruth, stamp_ns: int) -> None:
    rec.write_proto(TRUTH_POSE, fm.pose_in_frame(truth.position_m, truth.quaternion_xyzw, WORLD, stamp_ns), stamp_ns)
    vehicle_frames.write_pose(rec, truth.position_m, truth.quaternion_xyzw, stamp_ns)


def write_static(rec: McapRecorder, scenario: Scenario, lidar_offset_m: np.ndarray, utm_zone: int,
                 route_latlon: tuple[np.ndarray, np.ndarray], stamp_ns: int, gnss_offset_m=(0.0, 0.0, 0.0)) -> None:
    """Once per file: the route (a user input, also drawn on /route/scene), the sensor mounting (/tf_static:
    base_link → lidar, base_link → gnss at ``gnss_offset_m``), and the true terrain."""
    lat, lon = route_latlon
    rec.write_json(ROUTE, "offroad.Route", ROUTE_SCHEMA, {
        "scenario": scenario.name, "origin_lat_deg": scenario.origin_lat_deg,
        "origin_lon_deg": scenario.origin_lon_deg, "utm_zone": utm_zone, "latitude_deg": np.asarray(lat).tolist(),
        "longitude_deg": np.asarray(lon).tolist(), "x_m": scenario.route_xy_m[:, 0].tolist(),
        "y_m": scenario.route_xy_m[:, 1].tolist()}, stamp_ns)
    vehicle_frames.write_start(rec, scenario.route_xy_m, lidar_offset_m, gnss_offset_m, stamp_ns)
    hm = scenario.heightmap
    rec.write_proto(TRUTH_TERRAIN, fm.grid({"elevation_m": hm.heights_m, "terrain_class": scenario.classes},
                                           hm.cell_m, (hm.origin_x_m, hm.origin_y_m), WORLD, stamp_ns), stamp_ns)
