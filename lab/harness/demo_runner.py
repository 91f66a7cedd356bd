"""The closed loop: the simulated vehicle driven by the onboard controller over CAN, to the goal.

Simulator (pybullet vehicle, ECU, sensors, LiDAR) <-> python-can virtual bus <-> controller (RX
validation, EKF, planner slot with the perception maps, tracker, ruckig, safety gate), stepped in
lockstep on the simulation clock (deterministic; slower or faster than real time as the machine
allows). The LiDAR reaches the controller through an in-process point-cloud source, as the UDP
source would deliver it onboard. Everything the controller logs (every revolution its maps were built from
on /lidar/points, and the Foxglove frames and scenes every command's log carries: docs/foxglove.md), plus
the simulator's ground truth, goes into one MCAP file: the controller's kill-safe runtime log, named as onboard,
``<prefix>_<scenario>_<UTC start>_<index>.mcap`` with no ':' in it (``demo_base_20261224T131112_000.mcap``;
a DEM scenario ``dem:hills.npz`` gives ``demo_dem_hills.npz_…``). A set ``stop`` event (SIGTERM or
Ctrl-C in `offroad demo`) ends the drive before the next cycle, and the log is closed with its summary.

``run_demo(...) -> DemoSummary``: time to goal, mean deviation from the route, max roll / pitch, RMS
vertical acceleration, safety events.
"""

from __future__ import annotations

import threading
import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from can_dbc.database import load_database
from can_dbc.values import DriveMode
from foundation.geo.local_utm import LocalUtmFrame
from foundation.mcap import foxglove_messages as fm
from foundation.mcap import vehicle_frames
from foundation.mcap.run_context import write_run_context
from lab.harness.lockstep_hil import LockstepHil
from perception.ego_state import lidar_mount
from perception.map_builder import MapBuilder
from perception.map_config import MapConfig
from planning.human_like_planner import HumanLikePlanner
from planning.primitive_planner import distance_to_polyline
from planning.weights.weight_config import WeightConfig
from planning.weights.weight_solver import refusal_cause
from sim_bridge.human.ground_truth import write_decision
from sim_bridge.recording import channels
from sim_bridge.sim_config import SimConfig
from sim_bridge.simulated_vehicle import CONTROL_PERIOD_NS, SimulatedVehicle
from sim_bridge.terrain.scenario import Scenario
from vehicle.logging.runtime_log import RuntimeLog, file_name_part
from vehicle.pointcloud.inprocess_source import InProcessPointCloudSource
from vehicle.pointcloud.source import PointCloudFrame
from vehicle.runtime.build import adaptive_weights, build_controller, build_planner, human_like_planner
from vehicle.runtime.log_records import write_can_protocol
from vehicle.runtime.perception_planner import PerceptionPlanner
from vehicle.runtime.realtime_loop import blas_threads, in_onboard_blas_setup
from vehicle.runtime.runtime_config import PlannerConfig, RouteConfig, RuntimeConfig, SafetyConfig

GRAVITY_MPS2 = 9.81


@dataclass
class DemoSummary:
    scenario: str
    planner: str
    goal_reached_s: float | None
    simulated_s: float
    wall_s: float
    distance_m: float
    mean_route_deviation_m: float
    max_roll_deg: float
    max_pitch_deg: float
    rms_vertical_accel_mps2: float
    safety_events: list = field(default_factory=list)
    engaged_fraction: float = 0.0
    rx_rejections: int = 0
    log_files: list = field(default_factory=list)
    plan_ms_p50: float = 0.0  # the planner's step (maps excluded), this machine, in the lockstep loop
    plan_ms_p99: float = 0.0
    map_ms_p50: float = 0.0
    weights: str = "fixed"  # "adaptive": learned from the network's prediction (paper §4.2)
    weight_solves: int = 0
    weight_failures: int = 0
    weight_refusals: dict = field(default_factory=dict)  # refused solves by cause (weight_solver.refusal_cause)
    learned_weights: tuple | None = None  # the last good solution's w/Σw (w_h, w_r, w_Γ, w_s)
    mean_learned_weights: tuple | None = None  # the mean of the learned w/Σw the plans were made with
    weight_ms_p50: float = 0.0
    weight_ms_p99: float = 0.0
    stage_ms: dict = field(default_factory=dict)  # per-stage times on this machine (ms), for `offroad eval timing`
    blas_threads: int | None = None  # the BLAS thread limit the drive ran under (None: no BLAS loaded)
    figure: str | None = None  # the PNG of the drive (lab/harness/drive_figure.py), where one was asked for
    stopped: bool = False  # ended by the stop event before the goal or the time limit
    trace: list = field(default_factory=list)  # (t s, x m, y m, speed m/s) of the vehicle's truth every 10th cycle (0.1 s)

    @property
    def safety_stops(self) -> list[str]:
        """The gate's transitions into SOFT_STOP or ESTOP (one per stop: leaving SOFT_STOP is no new stop)."""
        return [d for _, n, d in self.safety_events if n == "transition" and ("-> SOFT_STOP" in d or "-> ESTOP" in d)]

    @property
    def stopped_by_safety(self) -> bool:
        return bool(self.safety_stops)

    def line(self) -> str:
        goal = f"goal at {self.goal_reached_s:.1f} s" if self.goal_reached_s is not None else "goal NOT reached"
        if self.stopped:
            goal += " (stopped early)"
        return (f"{self.scenario} ({self.planner}): {goal}, {self.distance_m:.0f} m, mean deviation "
                f"{self.mean_route_deviation_m:.2f} m, max roll {self.max_roll_deg:.1f}°, max pitch "
                f"{self.max_pitch_deg:.1f}°, RMS vertical accel {self.rms_vertical_accel_mps2:.2f} m/s², "
                f"{len(self.safety_stops)} safety stops, {self.rx_rejections} CAN rejections, plan {self.plan_ms_p50:.1f}/"
                f"{self.plan_ms_p99:.1f} ms p50/p99, maps {self.map_ms_p50:.1f} ms "
                f"({self.simulated_s:.0f} s simulated in {self.wall_s:.0f} s)" + self._weights_text())

    def _weights_text(self) -> str:
        if self.weights != "adaptive":
            return ""
        w = ", ".join(f"{x:.2f}" for x in self.learned_weights) if self.learned_weights else "none yet"
        mean = ", ".join(f"{x:.2f}" for x in self.mean_learned_weights) if self.mean_learned_weights else "none yet"
        return (f"; adaptive weights (w_h, w_r, w_Γ, w_s) = ({w}) last, ({mean}) mean over the plans, "
                f"{self.weight_solves} solves "
                f"({self._refused_text()}), {self.weight_ms_p50:.1f}/{self.weight_ms_p99:.1f} ms p50/p99")

    def _refused_text(self) -> str:
        causes = ", ".join(f"{n} {cause}" for cause, n in sorted(self.weight_refusals.items(), key=lambda kv: -kv[1]))
        return f"{self.weight_failures} refused" + (f": {causes}" if causes else "")


def demo_config(planner_name: str = "primitives", weight_mode: str = "fixed",
                fixed_weights: tuple[float, float, float, float] | None = None,
                learner: WeightConfig | None = None, maps: MapConfig | None = None,
                selection: str | None = None) -> RuntimeConfig:
    """The runtime configuration of the demo: defaults, engaged once ready, the named planner; weights
    learned from the network's prediction (auto / adaptive) by ``learner`` (None: the onboard default
    WeightConfig) or fixed ones (``fixed_weights``, default the configuration's: the paper's base row);
    the onboard map builder's ``maps`` (None: the default MapConfig); the primitive planner's candidate
    ``selection`` ("stages" / "costs"; None: PlannerConfig's default)."""
    if planner_name not in ("primitives", "route"):
        raise ValueError(f"unknown planner {planner_name!r}; planners: primitives, route")
    weights = {} if fixed_weights is None else {"weights": tuple(fixed_weights)}
    if learner is not None:
        weights["learner"] = learner
    if selection is not None:
        weights["selection"] = selection
    extra = {} if maps is None else {"maps": maps}
    return RuntimeConfig(route=RouteConfig(file="scenario-route"), safety=SafetyConfig(engage_when_ready=True),
                         planner=PlannerConfig(kind=planner_name, weight_mode=weight_mode, **weights), **extra)


@in_onboard_blas_setup
def run_demo(scenario: Scenario, sim_config: SimConfig, out_dir, max_s: float = 200.0, progress: bool = True,
             planner_name: str = "primitives", clusters=None, human=None, prefix: str = "demo",
             weight_mode: str = "fixed", fixed_weights: tuple[float, float, float, float] | None = None,
             learner: WeightConfig | None = None, figure: bool = False,
             stop: threading.Event | None = None, live=None, selection: str | None = None) -> DemoSummary:
    """Driven in the onboard process's BLAS setup, one thread (``offroad run`` sets it process-wide:
    vehicle/runtime/realtime_loop.py), so the controller is timed as it runs onboard; the drives are the
    same either way (all 42 closed-loop drives of docs/RESULTS.md compare equal to the digit).
    ``planner_name``: "primitives" (the primitive planner, paper §4.3) or "route" (the stand-in);
    ``clusters``: warmed-up behaviour clusters to share between runs (None: built here, ~5 s).
    ``human``: a HumanDriver (sim_bridge/human) — the vehicle is then in MANNED mode and the person
    drives; the controller runs as onboard (estimator, maps, planner: everything recorded) but never
    engages, and each of the person's decisions goes to /ground_truth/human (never read by learning).
    The run ends on the goal (the person's: standing at the route's end). ``fixed_weights``: the
    (w_h, w_r, w_Γ, w_s) of a fixed-weight run (None: the configuration's); ``learner``: the weight
    learner of an adaptive run (None: the onboard default). The onboard map builder uses ``sim_config.maps``
    (its [maps]), so a map setting is driven where it is configured. ``figure``: also write a PNG of the
    drive beside the log (lab/harness/drive_figure.py), with the maps of the moment halfway through it.
    ``stop``: an event that ends the drive before the next cycle once set (the summary's ``stopped``).
    ``live``: a LiveView (foundation/mcap/live_view.py) that serves the log's channels as they are written."""
    db = load_database()
    frame = LocalUtmFrame(scenario.origin_lat_deg, scenario.origin_lon_deg)
    config = demo_config(planner_name, weight_mode, fixed_weights, learner, sim_config.maps, selection)  # [maps]: the onboard maps'
    if human is not None:
        config = config.model_copy(update={"safety": SafetyConfig(engage_when_ready=False)})
    log = RuntimeLog(out_dir, prefix=file_name_part(f"{prefix}_{scenario.name}"), fsync=False, live=live)
    source = InProcessPointCloudSource()
    started = time.perf_counter()
    mode = DriveMode.MANNED if human is not None else DriveMode.UNMANNED
    with SimulatedVehicle(scenario, sim_config, db, mode=mode, lidar_config=sim_config.lidar,
                          lidar_sweep=True) as vehicle:
        inner = build_planner(config, scenario.route_xy_m, clusters=clusters)
        if adaptive_weights(config, maps=True):
            inner = human_like_planner(config, inner, log, threaded=False)  # lockstep: the same weights every run
        mount = lidar_mount(config.vehicle.geometry)
        planner = PerceptionPlanner(inner, source, MapBuilder(config.maps, mount), scenario.route_xy_m, log,
                                    point_cloud_every=1)  # every revolution the maps are built from, as the sim
        controller = build_controller(config, db, scenario.route_xy_m, frame, log=log, planner=planner,
                                      threaded=False)
        hil = LockstepHil(controller, vehicle)
        write_run_context(log, scenario.route_xy_m, config.maps, hil.now_ns, scenario.name)  # for offroad replay
        write_can_protocol(log, controller.protocol, hil.now_ns)
        vehicle_frames.write_start(log, scenario.route_xy_m, mount.translation_m,
                                   (0.0, 0.0, sim_config.gnss.antenna_height_m), hil.now_ns)  # as `offroad run`
        route = scenario.route_xy_m
        goal = route[-1]
        rolls, pitches, vz_acc, deviations = [], [], [], []
        trace: list[tuple[float, float, float, float]] = []  # (t, x, y, speed) every 10th cycle: the path driven
        snapshots: list[tuple[int, object, object]] = []  # (time, map stack, plan) every 2 s, for the figure
        last_vz, distance, last_xy = None, 0.0, vehicle.truth().position_m[:2].copy()
        goal_s = None
        steps = int(max_s * 1e9 / CONTROL_PERIOD_NS)
        bar = tqdm(total=steps, disable=not progress, leave=False, desc=f"demo {scenario.name}", unit="cycle")
        stopped = False
        for k in range(steps):
            if stop is not None and stop.is_set():
                stopped = True
                break
            if human is not None:
                vehicle.driver_targets = human.step(vehicle.truth(), hil.now_ns)
                if human.decisions and human.decisions[-1].stamp_ns == hil.now_ns:
                    write_decision(log, human.decisions[-1], hil.now_ns)
            hil.step()
            now = hil.now_ns
            truth = vehicle.truth()
            if vehicle.last_scan is not None:  # the LiDAR's revolution, as the UDP source would hand it over
                scan = vehicle.last_scan
                source.push(PointCloudFrame(scan.stamp_ns, scan.points_sensor, scan.ring))  # recorded by the planner
                vehicle.last_scan = None
            if k % 10 == 0:
                log.write_proto(channels.TRUTH_POSE, fm.pose_in_frame(truth.position_m, truth.quaternion_xyzw,
                                                                      vehicle_frames.MAP, now), now)
            rolls.append(truth.rpy_rad[0])
            pitches.append(truth.rpy_rad[1])
            vz = float(truth.velocity_mps[2])
            if last_vz is not None:
                vz_acc.append((vz - last_vz) / (CONTROL_PERIOD_NS / 1e9))
            last_vz = vz
            xy = truth.position_m[:2]
            distance += float(np.hypot(*(xy - last_xy)))
            last_xy = xy.copy()
            if k % 10 == 0:
                deviations.append(float(distance_to_polyline(route, xy[None, :])[0]))
                trace.append((now / 1e9, float(xy[0]), float(xy[1]), float(np.hypot(*truth.velocity_mps[:2]))))
            if figure and k % 200 == 0 and planner.last_stack is not None:
                latest = controller.planner.latest()
                snapshots.append((now, planner.last_stack, latest[0] if latest is not None else None))
            at_goal = human.finished if human is not None else (
                np.hypot(*(xy - goal)) < 2.0 and np.hypot(*truth.velocity_mps[:2]) < 0.2)
            if goal_s is None and at_goal:
                goal_s = now / 1e9
                break
            bar.update(1)
        bar.close()
        simulated = hil.now_ns / 1e9
        rejections = sum(controller.rx.rejections.values())
        events = list(controller.stats.events)
        threads = blas_threads()
        stages = {"maps": list(planner.map_ms), "control cycle (no plan)": list(hil.control_cycle_ms),
                  "planning cycle (maps → command)": list(hil.planning_cycle_ms)}
        if isinstance(inner, HumanLikePlanner):
            stages.update({"network": list(inner.predict_ms), "weights": list(inner.learner.solve_ms),
                           "planner": list(inner.plan_ms)})
        hil.close()
        controller.planner.close()
    log.close()
    figure_path = None
    if figure:
        from lab.harness.drive_figure import DriveTrace, drive_figure

        ts, xs, ys, vs = (np.array(c) for c in zip(*trace)) if trace else (np.zeros(0),) * 4
        _, stack, plan = min(snapshots, key=lambda s: abs(s[0] - hil.now_ns / 2)) if snapshots else (0, None, None)
        plan_xy = np.column_stack([plan.x_m, plan.y_m]) if plan is not None else None
        goal_text = f"goal at {goal_s:.1f} s" if goal_s is not None else "goal NOT reached"
        png = log.files[0].with_name(log.files[0].stem.rsplit("_", 1)[0] + ".png")  # beside the run's first log file
        if png.exists():  # a drive started in the same second has that name: never written over, named as the log
            png = log.files[0].with_suffix(".png")
        figure_path = str(drive_figure(scenario, DriveTrace(xs, ys, vs, ts), stack, plan_xy,
                                       f"{scenario.name}: {goal_text}, {distance:.0f} m driven", png, events))
    learner = inner.learner if isinstance(inner, HumanLikePlanner) else None
    learned = learner.latest() if learner is not None else None
    return DemoSummary(
        weights="adaptive" if learner is not None else "fixed", stage_ms=stages, blas_threads=threads,
        weight_solves=learner.solves if learner is not None else 0,
        weight_failures=len(learner.events) if learner is not None else 0,
        weight_refusals=dict(Counter(refusal_cause(reason) for _, reason in learner.events)) if learner is not None
        else {},
        learned_weights=learned.weights if learned is not None else None,
        mean_learned_weights=inner.mean_learned_weights if isinstance(inner, HumanLikePlanner) else None,
        weight_ms_p50=_percentile(learner.solve_ms, 50) if learner is not None else 0.0,
        weight_ms_p99=_percentile(learner.solve_ms, 99) if learner is not None else 0.0,
        scenario=scenario.name, planner=planner_name, goal_reached_s=goal_s, simulated_s=simulated,
        wall_s=time.perf_counter() - started, distance_m=distance,
        mean_route_deviation_m=float(np.mean(deviations)) if deviations else 0.0,
        max_roll_deg=float(np.rad2deg(np.max(np.abs(rolls), initial=0.0))),  # initial: a drive stopped at once
        max_pitch_deg=float(np.rad2deg(np.max(np.abs(pitches), initial=0.0))),
        rms_vertical_accel_mps2=float(np.sqrt(np.mean(np.square(vz_acc)))) if vz_acc else 0.0,
        safety_events=events, engaged_fraction=controller.stats.states["ENGAGED"] / max(1, controller.stats.cycles), rx_rejections=rejections,
        log_files=[str(f) for f in log.files], figure=figure_path, stopped=stopped,
        trace=trace, plan_ms_p50=_percentile(planner.plan_ms, 50),
        plan_ms_p99=_percentile(planner.plan_ms, 99), map_ms_p50=_percentile(planner.map_ms, 50))


def _percentile(values, q: float) -> float:
    return float(np.percentile(np.asarray(values), q)) if len(values) else 0.0
