"""What the controller records each cycle, besides the CAN frames: estimate, setpoints, gate, timing.

Channels (JSON, own schemas): /estimator/state, /control/setpoints, /safety/state (every cycle),
/safety/events (when they happen), /runtime/timing (from the real-time loop), the estimate as a
foxglove.PoseInFrame on /estimator/pose and as the map → odom → base_link transforms on /tf, and the GNSS
fixes the estimator received as a foxglove.LocationFix on /gnss/fix (foundation/mcap/vehicle_frames.py: the
channels every command's log shares, so Foxglove's 3D and Map panels draw the vehicle), and once at start /config/can_protocol:
the vehicle's DBC files (their text and SHA-256) and signal map, so the raw frames of /can/rx and /can/tx can
be decoded later without the vehicle's files; at the end /runtime/threads: each thread's role and the
scheduling the kernel gave it (foundation/realtime/thread_scheduling.py).
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame

from foundation.mcap import foxglove_messages as fm
from foundation.mcap import vehicle_frames

_NUM = {"type": "number"}
ESTIMATOR_SCHEMA = {"title": "offroad.EstimatorState", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "initialised": {"type": "boolean"}, "healthy": {"type": "boolean"},
    "degraded": {"type": "boolean"}, "x_m": _NUM, "y_m": _NUM, "yaw_rad": _NUM, "speed_mps": _NUM,
    "yaw_rate_radps": _NUM, "position_std_m": _NUM, "covariance_diagonal": {"type": "array", "items": _NUM},
    "track_slip": _NUM, "gnss_accepted": {"type": "integer"},
    "gnss_rejected": {"type": "integer"}, "gnss_velocity_rejected": {"type": "integer"},
    "odometry_rejected": {"type": "integer"}, "gnss_reinitialisations": {"type": "integer"},
    "speed_realignments": {"type": "integer"}, "inputs_rejected": {"type": "integer"}}}
SETPOINT_SCHEMA = {"title": "offroad.Setpoints", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "tracker_left_mps": _NUM, "tracker_right_mps": _NUM,
    "retimed_left_mps": _NUM, "retimed_right_mps": _NUM, "sent_left_mps": _NUM, "sent_right_mps": _NUM,
    "enable": {"type": "boolean"}, "cross_track_m": _NUM}}
SAFETY_SCHEMA = {"title": "offroad.SafetyState", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "state": {"type": "string"}, "faults": {"type": "integer"},
    "state_code": {"type": "integer", "description": "the state as its GateState number, for a Plot panel"}}}
EVENT_SCHEMA = {"title": "offroad.SafetyEvent", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "name": {"type": "string"}, "detail": {"type": "string"}}}
PROTOCOL_TOPIC = "/config/can_protocol"
PROTOCOL_SCHEMA = {"title": "offroad.CanProtocol", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "identity": {"type": "boolean"},
    "dbc": {"type": "array", "items": {"type": "object", "properties": {
        "file": {"type": "string"}, "sha256": {"type": "string"}, "text": {"type": "string"}}}},
    "signal_map": {"type": "object"}, "routes": {"type": "array", "items": {"type": "string"}}}}
TIMING_SCHEMA = {"title": "offroad.LoopTiming", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "cycle_cpu_us": _NUM, "period_error_us": _NUM, "lagging": {"type": "boolean"},
    "overruns": {"type": "integer"}}}


def _num(v) -> float | None:
    return float(v) if v is not None and math.isfinite(float(v)) else None


def estimator_record(now_ns: int, est) -> dict:
    return {
        "stamp_ns": now_ns, "initialised": bool(est.initialised), "healthy": bool(est.healthy),
        "degraded": bool(est.degraded), "x_m": _num(est.x_m), "y_m": _num(est.y_m), "yaw_rad": _num(est.yaw_rad),
        "speed_mps": _num(est.speed_mps), "yaw_rate_radps": _num(est.yaw_rate_radps),
        "position_std_m": _num(est.position_std_m),
        "covariance_diagonal": [_num(v) for v in np.diag(est.covariance)],  # [x, y, yaw, v, ω, gyro bias, slip]
        "track_slip": _num(est.track_slip), "gnss_accepted": int(est.gnss_accepted),
        "gnss_rejected": int(est.gnss_rejected), "gnss_velocity_rejected": int(est.gnss_velocity_rejected),
        "odometry_rejected": int(est.odometry_rejected), "gnss_reinitialisations": int(est.gnss_reinitialisations),
        "speed_realignments": int(est.speed_realignments), "inputs_rejected": int(est.inputs_rejected)}


def estimator_pose(now_ns: int, est) -> PoseInFrame:
    yaw = float(est.yaw_rad)
    return fm.pose_in_frame((est.x_m, est.y_m, 0.0), vehicle_frames.yaw_quaternion(yaw),
                            vehicle_frames.MAP, now_ns)


def setpoint_record(now_ns: int, gate_out, wanted, retimed, track) -> dict:
    return {
        "stamp_ns": now_ns, "tracker_left_mps": _num(wanted[0]), "tracker_right_mps": _num(wanted[1]),
        "retimed_left_mps": _num(retimed.left_mps), "retimed_right_mps": _num(retimed.right_mps),
        "sent_left_mps": _num(gate_out.left_mps), "sent_right_mps": _num(gate_out.right_mps),
        "enable": bool(gate_out.enable), "cross_track_m": _num(track.cross_track_m) if track is not None else None}


def write_cycle(log, now_ns: int, est, gate_out, wanted, retimed, track, gnss=None) -> None:
    """The cycle's records, built and serialised on the log's writer thread from the cycle's frozen
    outputs (EstimatorOutput, GateOutput, RetimerOutput, TrackerOutput; ``wanted`` a tuple; ``gnss``: the
    cycle's GnssFix input, None in most cycles), so the 100 Hz loop only queues them: /tf every cycle once
    the estimator is initialised, /gnss/fix with each fix that has a position. Safety events are rare and
    serialised at once. ``log``: a RuntimeLog or one of its batches (the controller's cycle:
    ``RuntimeLog.batch``)."""
    log.write_json_deferred("/estimator/state", ESTIMATOR_SCHEMA["title"], ESTIMATOR_SCHEMA,
                            lambda: estimator_record(now_ns, est), now_ns)
    if est.initialised:
        log.write_proto_deferred("/estimator/pose", PoseInFrame, lambda: estimator_pose(now_ns, est), now_ns)
        log.write_proto_deferred(vehicle_frames.TF, FrameTransforms, lambda: vehicle_frames.planar_transforms(
            est.x_m, est.y_m, est.yaw_rad, now_ns), now_ns)
    if gnss is not None and gnss.fix_type > 0:
        log.write_proto_deferred(vehicle_frames.LOCATION_FIX, LocationFix, lambda: vehicle_frames.location_fix(gnss),
                                 now_ns)
    wanted = tuple(wanted)
    log.write_json_deferred("/control/setpoints", SETPOINT_SCHEMA["title"], SETPOINT_SCHEMA,
                            lambda: setpoint_record(now_ns, gate_out, wanted, retimed, track), now_ns)
    state = gate_out.state
    faults = gate_out.faults
    log.write_json_deferred("/safety/state", SAFETY_SCHEMA["title"], SAFETY_SCHEMA, lambda: {
        "stamp_ns": now_ns, "state": state.name, "faults": int(faults), "state_code": int(state)}, now_ns)
    for name, detail in gate_out.events:
        log.write_json("/safety/events", EVENT_SCHEMA["title"], EVENT_SCHEMA,
                       {"stamp_ns": now_ns, "name": str(name), "detail": str(detail)}, now_ns)

THREADS_TOPIC = "/runtime/threads"
THREADS_SCHEMA = {"title": "offroad.ThreadScheduling", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "threads": {"type": "array", "items": {"type": "object", "properties": {
        "role": {"type": "string"}, "thread": {"type": "string"}, "tid": {"type": "integer"},
        "policy": {"type": "string"}, "priority": {"type": "integer"},
        "refused": {"type": ["string", "null"]}}}}}}


def write_threads(log, now_ns: int, threads: list[dict]) -> None:
    """Every thread that took a role, with the policy and priority it ran under (once, as the run ends)."""
    log.write_json(THREADS_TOPIC, THREADS_SCHEMA["title"], THREADS_SCHEMA,
                   {"stamp_ns": int(now_ns), "threads": threads}, now_ns)


def write_timing(log, now_ns: int, cycle_cpu_ns: int, period_error_ns: int, lagging: bool, overruns: int) -> None:
    """The loop's timing of the cycle at ``now_ns``, built on the log's writer thread (numbers only)."""
    lagging, overruns = bool(lagging), int(overruns)
    log.write_json_deferred("/runtime/timing", TIMING_SCHEMA["title"], TIMING_SCHEMA, lambda: {
        "stamp_ns": now_ns, "cycle_cpu_us": cycle_cpu_ns / 1e3, "period_error_us": period_error_ns / 1e3,
        "lagging": lagging, "overruns": overruns}, now_ns)


def write_can_protocol(log, protocol, now_ns: int) -> None:
    """The vehicle's protocol on /config/can_protocol (once, at start): the built-in DBC by name, any other
    file with its text and SHA-256, the signal map as read, one line per mapped message."""
    files = []
    for source in protocol.sources:
        if source == "builtin":
            files.append({"file": "builtin", "sha256": "", "text": ""})
            continue
        data = Path(source).read_bytes()
        files.append({"file": source, "sha256": hashlib.sha256(data).hexdigest(),
                      "text": data.decode("utf-8", errors="replace")})
    log.write_json(PROTOCOL_TOPIC, PROTOCOL_SCHEMA["title"], PROTOCOL_SCHEMA, {
        "stamp_ns": int(now_ns), "identity": bool(protocol.identity), "dbc": files,
        "signal_map": dict(protocol.signal_map), "routes": protocol.describe()}, now_ns)
