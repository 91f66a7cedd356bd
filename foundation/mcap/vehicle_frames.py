"""The channels every log carries for Foxglove's 3D and Map panels, whichever command wrote it.

`offroad run`, `offroad demo`, `offroad collect` and `offroad sim` all record through these writers, so a
log of any of them opens the same way (docs/foxglove.md):

/tf          foxglove.FrameTransforms: map → odom (identity) and odom → base_link (the vehicle's pose),
             REP-105's chain. One state estimate fuses GNSS into the map frame directly, so there is no
             separate drift-free / continuous pair: map → odom stays the identity and odom → base_link is
             the estimate (the simulator without a controller: the true pose).
/tf_static   foxglove.FrameTransform, once at the start: base_link → lidar and base_link → gnss, the
             sensor mounting from the vehicle configuration.
/gnss/fix    foxglove.LocationFix in frame gnss: the fixes the vehicle measured, for the Map panel.
/lidar/points foxglove.PointCloud in frame lidar.
/route/scene foxglove.SceneUpdate in frame map: the route as a line strip, once at the start.

Frames follow REP-103 (x forward, y left, z up; map x east, y north) and REP-105 (map, odom,
base_link) with the sensors' frames lidar and gnss below base_link.
"""

from __future__ import annotations

import math

import numpy as np
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud

from foundation.mcap import foxglove_messages as fm

MAP, ODOM, BASE_LINK, LIDAR_FRAME, GNSS_FRAME = "map", "odom", "base_link", "lidar", "gnss"
TF, TF_STATIC = "/tf", "/tf_static"
LOCATION_FIX = "/gnss/fix"
POINTS = "/lidar/points"
ROUTE_SCENE = "/route/scene"
IDENTITY = (0.0, 0.0, 0.0, 1.0)
ROUTE_RGBA = (0.2, 0.5, 1.0, 1.0)
ROUTE_THICKNESS_M = 0.3


def yaw_quaternion(yaw_rad: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(yaw_rad / 2.0), math.cos(yaw_rad / 2.0)


def pose_transforms(position_m, quaternion_xyzw, stamp_ns: int) -> FrameTransforms:
    """map → odom (identity) and odom → base_link at ``position_m`` / ``quaternion_xyzw``, one /tf message."""
    return fm.frame_transforms([fm.frame_transform(MAP, ODOM, (0.0, 0.0, 0.0), IDENTITY, stamp_ns),
                                fm.frame_transform(ODOM, BASE_LINK, position_m, quaternion_xyzw, stamp_ns)])


def planar_transforms(x_m: float, y_m: float, yaw_rad: float, stamp_ns: int) -> FrameTransforms:
    """``pose_transforms`` of a planar estimate (x, y, yaw; z = 0: the estimator keeps no height)."""
    return pose_transforms((x_m, y_m, 0.0), yaw_quaternion(yaw_rad), stamp_ns)


def write_proto_deferred(log, topic: str, message_type: type, make, log_ns: int) -> None:
    """A protobuf record built on the writer thread where the log has one (vehicle/logging/runtime_log.py),
    at once otherwise (foundation/mcap/recorder.py: the simulator writes on its own thread anyway)."""
    deferred = getattr(log, "write_proto_deferred", None)
    if deferred is not None:
        deferred(topic, message_type, make, log_ns)
    else:
        log.write_proto(topic, make(), log_ns)


def write_pose(log, position_m, quaternion_xyzw, stamp_ns: int) -> None:
    write_proto_deferred(log, TF, FrameTransforms, lambda: pose_transforms(position_m, quaternion_xyzw, stamp_ns),
                         stamp_ns)


def write_static_frames(log, lidar_offset_m, gnss_offset_m, stamp_ns: int) -> None:
    """/tf_static: base_link → lidar and base_link → gnss (translations in base_link, axes = body's)."""
    log.write_proto(TF_STATIC, fm.frame_transform(BASE_LINK, LIDAR_FRAME, lidar_offset_m, IDENTITY, stamp_ns),
                    stamp_ns)
    log.write_proto(TF_STATIC, fm.frame_transform(BASE_LINK, GNSS_FRAME, gnss_offset_m, IDENTITY, stamp_ns),
                    stamp_ns)


def write_route_scene(log, route_xy_m, stamp_ns: int) -> None:
    """/route/scene: the route (map frame, metres) as one blue line strip on the ground plane."""
    xy = np.asarray(route_xy_m, dtype=np.float64)
    points = np.column_stack([xy, np.zeros(len(xy))])
    log.write_proto(ROUTE_SCENE, fm.scene_update([fm.line_strip_entity(
        "route", points, ROUTE_RGBA, ROUTE_THICKNESS_M, MAP, stamp_ns, metadata={"points": len(xy)})]), stamp_ns)


def write_points(log, points_sensor: np.ndarray, ring: np.ndarray, stamp_ns: int, log_ns: int) -> None:
    """/lidar/points: one revolution in frame lidar, packed on the writer thread where the log has one (the
    arrays must not change after the call: a source hands over a new pair every revolution)."""
    write_proto_deferred(log, POINTS, PointCloud,
                         lambda: fm.point_cloud(points_sensor, ring, LIDAR_FRAME, stamp_ns), log_ns)


def location_fix(fix) -> LocationFix:
    """A GnssFix (vehicle/estimation/measurements.py or the simulator's, with latitude_deg, longitude_deg,
    altitude_m, horizontal_std_m) as a LocationFix in frame gnss; the vertical σ, never reported on the
    bus, is taken as twice the horizontal one (a GNSS receiver's usual ratio)."""
    h = float(fix.horizontal_std_m)
    v = float(getattr(fix, "vertical_std_m", 2.0 * h))
    return fm.location_fix(float(fix.latitude_deg), float(fix.longitude_deg), float(fix.altitude_m), h, v,
                           GNSS_FRAME, int(fix.stamp_ns))


def write_location_fix(log, fix, log_ns: int) -> None:
    write_proto_deferred(log, LOCATION_FIX, LocationFix, lambda: location_fix(fix), log_ns)


def write_start(log, route_xy_m, lidar_offset_m, gnss_offset_m, stamp_ns: int) -> None:
    """What every log records once at its start for the 3D panel: /tf_static and /route/scene."""
    write_static_frames(log, lidar_offset_m, gnss_offset_m, stamp_ns)
    write_route_scene(log, route_xy_m, stamp_ns)
