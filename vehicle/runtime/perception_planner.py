"""The 10 Hz planner slot's work onboard: the newest LiDAR revolution -> the paper's maps, then the plan.

Wraps a planner: each call polls the point-cloud source (UDP HDL-64 packets, or in-process), builds
the map stack from the newest revolution with the current estimate (x, y, yaw from the estimator,
roll and pitch from the INS; the map frame only needs heights relative to the footprint, so z = 0),
records it (/perception/maps, /perception/map_info) and every ``point_cloud_every``-th revolution on
/lidar/points (foundation/mcap/vehicle_frames.py; packed on the log's writer thread, never on the 100 Hz
loop's; 0: none), then plans with the newest stack in ``inputs.maps``;
the planner's record of its choice goes to /planning/plan (planning/plan_record.py).
Map and plan times are kept (``map_ms``, ``plan_ms``, the last 100,000). A malformed frame is counted
(``rejected_frames``), never raised into the loop.
"""

from __future__ import annotations

import time
from collections import deque

import numpy as np

from foundation.mcap.vehicle_frames import write_points
from perception import map_channels
from perception.ego_state import EgoState, MapInputError
from perception.map_builder import MapBuilder, MapInputs
from planning.plan_record import write_plan
from planning.planner import Planner, PlannerInputs


class PerceptionPlanner:
    def __init__(self, planner: Planner, source, builder: MapBuilder, route_xy_m: np.ndarray, log=None,
                 point_cloud_every: int = 0):
        self.planner, self.source, self.builder = planner, source, builder
        self.point_cloud_every = int(point_cloud_every)
        self.first_plan_ns: int | None = None  # a revolution stamped before it precedes the first /tf: not recorded
        self.route_xy_m = np.asarray(route_xy_m, dtype=np.float64)
        self.log = log
        self.maps_built = 0
        self.rejected_frames = 0
        self.last_stack = None
        self.map_ms: deque[float] = deque(maxlen=100_000)
        self.plan_ms: deque[float] = deque(maxlen=100_000)

    def plan(self, inputs: PlannerInputs, now_ns: int):
        if self.first_plan_ns is None:
            self.first_plan_ns = now_ns
        frame = self.source.poll(now_ns)
        if frame is not None:
            t0 = time.perf_counter()
            try:
                ego = EgoState(np.array([inputs.x_m, inputs.y_m, 0.0]), inputs.roll_rad, inputs.pitch_rad,
                               inputs.yaw_rad, np.array([inputs.speed_mps, 0.0]))
                stack = self.builder.step(MapInputs(frame.points_sensor, ego, self.route_xy_m), now_ns)
            except MapInputError:
                self.rejected_frames += 1
            else:
                self.maps_built += 1
                self.last_stack = stack
                if (self.log is not None and self.point_cloud_every > 0 and frame.stamp_ns >= self.first_plan_ns
                        and (self.maps_built - 1) % self.point_cloud_every == 0):
                    write_points(self.log, frame.points_sensor, frame.ring, frame.stamp_ns, now_ns)
                self.map_ms.append((time.perf_counter() - t0) * 1e3)
                if self.log is not None:
                    map_channels.write_maps(self.log, stack, self.builder.mount, frame.stamp_ns, self.map_ms[-1],
                                            now_ns)
        t0 = time.perf_counter()
        plan = self.planner.plan(inputs.with_maps(self.last_stack), now_ns)
        self.plan_ms.append((time.perf_counter() - t0) * 1e3)
        record = self.planner.last_record()
        if self.log is not None and plan is not None and record is not None:
            age = (now_ns - self.last_stack.stamp_ns) / 1e6 if self.last_stack is not None else None
            write_plan(self.log, record, self.plan_ms[-1], age, now_ns)
        return plan

    def last_record(self):
        return self.planner.last_record()

    def close(self) -> None:
        self.planner.close()
