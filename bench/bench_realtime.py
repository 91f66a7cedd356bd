"""Real-time factor of the simulated vehicle, unpaced on one core, and where its time goes.

``vehicle-sim``: `offroad vehicle-sim`'s own 10 ms loop (offroad/commands/vehicle_sim.py ``_loop``, the same
objects its ``run`` builds: SimulatedVehicle with the LiDAR swept sector by sector, the CAN bus, the
HDL-64E packet stream to a UDP port and the NMEA epochs) run unpaced for ``--seconds`` simulated seconds
with the full 64 × 1024 LiDAR. The paced command is real-time capable where this factor is ≥ 1 (its busy
fraction of each period is 1 / factor). Nobody drives it over CAN here: the vehicle is in MANNED mode and
the route follower (sim_bridge/route_follower.py) sets its driver's targets, so it moves along the route
as it would under a controller; the follower's own time is listed but left out of the factor.

``demo``: the lockstep `offroad demo` (lab/harness/demo_runner.py ``run_demo``, the CLI's defaults: the
primitive planner, adaptive weights, LiDAR 64 × 512) for ``--seconds`` simulated seconds; its factor is the
simulated time over the wall time of the drive's loop (from its first cycle to its last: the controller's
planning, maps, network and weights included; the setup before the first cycle left out).

Each run is a fresh vehicle (the scenario and its Embree scene are built once); pinned to one core
(``os.sched_setaffinity``; the Embree caster on one process, ``[lidar] threads = 1``). Printed per run:
the factor (and for vehicle-sim also on the process's CPU time, less moved by what else the host runs)
and per stage p50 / p99 per cycle and per call (ms), calls and ms per simulated second; then the median
factor. "loop rest" is the remainder of the wall time (the loop's own lines), spread evenly over the cycles.

    python bench/bench_realtime.py vehicle-sim [--seconds 10] [--runs 3] [--scenario base] [--caster embree]
    python bench/bench_realtime.py demo [--seconds 20] [--runs 3] [--scenario base] [--caster pybullet]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import threading
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

STAGE_ORDER = ("physics", "LiDAR cast", "sensors", "ECU frames", "CAN bus", "packet encoding", "LiDAR UDP send",
               "NMEA", "loop rest", "driver (bench)")


class StageClock:
    """Per-cycle sums of the time spent in each wrapped call; a cycle ends where ``cycle()`` is called."""

    def __init__(self):
        self.cycles: dict[str, list[float]] = defaultdict(list)
        self.calls: dict[str, list[float]] = defaultdict(list)
        self._now: dict[str, float] = defaultdict(float)
        self.n_cycles = 0

    def wrap(self, name: str, fn):
        calls, now, clock = self.calls[name], self._now, time.perf_counter

        def timed(*a, **k):
            t0 = clock()
            try:
                return fn(*a, **k)
            finally:
                dt = clock() - t0
                now[name] += dt
                calls.append(dt)
        return timed

    def add(self, name: str, seconds: float) -> None:
        self._now[name] += seconds

    def cycle(self) -> None:
        if self.n_cycles:
            for name in set(self.cycles) | set(self._now):
                self.cycles[name].append(self._now.get(name, 0.0))
        self._now.clear()
        self.n_cycles += 1

    def table(self, sim_s: float) -> list[str]:
        rows = [f"  {'stage':16s} {'p50 ms/cycle':>12s} {'p99':>7s} {'per call p50':>12s} {'p99':>7s} "
                f"{'calls/sim s':>11s} {'ms/sim s':>9s}"]
        names = [n for n in STAGE_ORDER if n in self.cycles] + sorted(set(self.cycles) - set(STAGE_ORDER))
        for name in names:
            per_cycle = np.asarray(self.cycles[name]) * 1e3
            per_call = np.asarray(self.calls.get(name) or [0.0]) * 1e3
            calls = len(self.calls.get(name, ())) / sim_s
            rows.append(f"  {name:16s} {np.percentile(per_cycle, 50):12.3f} {np.percentile(per_cycle, 99):7.3f} "
                        f"{np.percentile(per_call, 50):12.3f} {np.percentile(per_call, 99):7.3f} {calls:11.0f} "
                        f"{per_cycle.sum() / sim_s:9.1f}")
        return rows


def load_line() -> str:
    """The host's load average (what else ran beside the bench)."""
    return "load average " + " ".join(open("/proc/loadavg").read().split()[:3]) + f" on {os.cpu_count()} cores"


def pin(core: int | None) -> int:
    """Pin this process (and the processes it forks) to one core: ``core``, or the last one allowed."""
    allowed = sorted(os.sched_getaffinity(0))
    chosen = allowed[-1] if core is None else core
    os.sched_setaffinity(0, {chosen})
    return chosen


def vehicle_sim_run(scenario, config, lidar_cfg, db, bus_spec: str, seconds: float, lidar_port: int,
                    nmea_port: int) -> tuple[float, StageClock, dict]:
    """One unpaced run of `offroad vehicle-sim`'s loop; (factor without the bench's driver, stages, summary)."""
    from can_dbc.values import DriveMode
    from offroad.commands import vehicle_sim
    from sim_bridge.lidar_packets.udp_sender import LidarUdpSender
    from sim_bridge.route_follower import FollowerConfig, Pose2D, RouteFollower
    from sim_bridge.sensors.nmea_udp_sender import NmeaUdpSender
    from sim_bridge.simulated_vehicle import SimulatedVehicle
    from vehicle.runtime.bus_spec import open_bus, parse_bus_spec

    clock = StageClock()
    bus = open_bus(*parse_bus_spec(bus_spec))
    sender, nmea = LidarUdpSender("127.0.0.1", lidar_port), NmeaUdpSender("127.0.0.1", nmea_port)
    follower = RouteFollower(scenario.route_xy_m, config.vehicle.geometry.track_gauge_m, FollowerConfig())
    encode = vehicle_sim.encode_scan
    try:
        with SimulatedVehicle(scenario, config, db, DriveMode.MANNED, lidar_cfg, lidar_sweep=True) as vehicle:
            nmea.bind(vehicle.frame)
            vehicle.world.step = clock.wrap("physics", vehicle.world.step)
            vehicle._sense_lidar = clock.wrap("LiDAR cast", vehicle._sense_lidar)
            vehicle.ecu.step = clock.wrap("ECU frames", vehicle.ecu.step)
            bus.send = clock.wrap("CAN bus", bus.send)
            bus.recv = clock.wrap("CAN bus", bus.recv)
            sender.send = clock.wrap("LiDAR UDP send", sender.send)
            nmea.send = clock.wrap("NMEA", nmea.send)
            vehicle_sim.encode_scan = clock.wrap("packet encoding", encode)
            step = vehicle.step

            def driven_step(now_ns):
                clock.cycle()
                t0 = time.perf_counter()
                truth = vehicle.truth()
                yaw = truth.rpy_rad[2]
                speed = float(np.dot(truth.velocity_mps[:2], [np.cos(yaw), np.sin(yaw)]))
                cmd = follower.step(Pose2D(truth.position_m[0], truth.position_m[1], yaw, speed), now_ns)
                vehicle.driver_targets = (cmd.left_mps, cmd.right_mps)
                t1 = time.perf_counter()
                clock.add("driver (bench)", t1 - t0)
                before = {n: clock._now[n] for n in ("physics", "LiDAR cast", "ECU frames")}
                frames = step(now_ns)
                spent = time.perf_counter() - t1 - sum(clock._now[n] - before[n] for n in before)
                clock.add("sensors", spent)
                return frames

            vehicle.step = driven_step
            started, cpu_started = time.perf_counter(), time.process_time()
            summary = vehicle_sim._loop(vehicle, bus, sender, lidar_cfg, threading.Event(), seconds, None, nmea,
                                        paced=False)
            wall, cpu = time.perf_counter() - started, time.process_time() - cpu_started
            clock.cycle()
    finally:
        vehicle_sim.encode_scan = encode
        bus.shutdown()
        sender.close()
        nmea.close()
    driver = sum(clock.cycles["driver (bench)"])
    staged = sum(sum(v) for k, v in clock.cycles.items())
    clock.cycles["loop rest"] = [max(0.0, (wall - staged) / max(1, clock.n_cycles - 1))] * (clock.n_cycles - 1)
    summary["cpu_factor"] = summary["sim_s"] / (cpu - driver)
    return summary["sim_s"] / (wall - driver), clock, summary


def bench_vehicle_sim(args) -> None:
    from can_dbc.vehicle_protocol import load_protocol
    from sim_bridge.scenario_source import load_scenario
    from sim_bridge.sim_config import LidarConfig, SimConfig

    config = SimConfig(lidar=LidarConfig(caster=args.caster, threads=1))
    lidar_cfg = config.lidar.model_copy(update={"azimuth_steps": args.steps})
    scenario = load_scenario(args.scenario, config.terrain, config.seed, None, None, None, None)
    db = load_protocol(["builtin"], None)
    print(f"vehicle-sim loop, unpaced: {args.scenario}, LiDAR {lidar_cfg.beams} × {lidar_cfg.azimuth_steps} on "
          f"{args.caster}, bus {args.bus}, {args.seconds:.0f} simulated s a run, core {args.pinned}")
    factors, cpu_factors = [], []
    for r in range(args.runs):
        factor, clock, summary = vehicle_sim_run(scenario, config, lidar_cfg, db, args.bus, args.seconds,
                                                 args.lidar_port, args.nmea_port)
        factors.append(factor)
        cpu_factors.append(summary["cpu_factor"])
        print(f"run {r + 1}: real-time factor {factor:.2f}, on CPU time {summary['cpu_factor']:.2f} "
              f"({summary['sim_s']:.1f} simulated s, "
              f"{summary['distance_m']:.1f} m driven, {summary['frames_sent']} CAN frames)")
        print("\n".join(clock.table(summary["sim_s"])), flush=True)
    print(f"vehicle-sim real-time factor, median of {args.runs}: {statistics.median(factors):.2f} "
          f"(runs {', '.join(f'{f:.2f}' for f in factors)}); on the process's CPU time "
          f"{statistics.median(cpu_factors):.2f} (runs {', '.join(f'{f:.2f}' for f in cpu_factors)})")
    print(load_line())


def bench_demo(args) -> None:
    import lab.harness.demo_runner as demo_runner
    from lab.harness.demo_runner import demo_config, run_demo
    from lab.harness.lockstep_hil import LockstepHil
    from offroad.commands.demo import demo_sim_config
    from sim_bridge.terrain.registry import make_scenario
    from vehicle.runtime.build import shared_clusters

    config = demo_sim_config(None)
    config = config.model_copy(update={"lidar": config.lidar.model_copy(update={"caster": args.caster, "threads": 1})})
    scenario = make_scenario(args.scenario)
    clusters = shared_clusters(demo_config("primitives", "adaptive"), scenario.route_xy_m)
    clocks: list[StageClock] = []

    class TimedHil(LockstepHil):
        def __init__(self, controller, vehicle, channel=None):
            super().__init__(controller, vehicle, channel)
            self.clock = clock = StageClock()
            clocks.append(clock)
            vehicle.world.step = clock.wrap("physics", vehicle.world.step)
            vehicle._sense_lidar = clock.wrap("LiDAR cast", vehicle._sense_lidar)
            vehicle.step = clock.wrap("vehicle step", vehicle.step)
            controller.step = clock.wrap("controller", controller.step)
            self.first = self.last = None

        def step(self):
            self.clock.cycle()
            t0 = time.perf_counter()
            if self.first is None:
                self.first = t0
            elif self.last is not None:
                self.clock.add("demo loop rest", t0 - self.last)  # the demo's own per-cycle work between steps
            super().step()
            self.last = time.perf_counter()

    print(f"lockstep demo: {args.scenario}, primitive planner, adaptive weights, LiDAR {config.lidar.beams} × "
          f"{config.lidar.azimuth_steps} on {args.caster}, {args.seconds:.0f} simulated s a run, core {args.pinned}")
    factors = []
    demo_runner.LockstepHil = TimedHil
    try:
        for r in range(args.runs):
            with tempfile.TemporaryDirectory() as out:
                s = run_demo(scenario, config, Path(out), max_s=args.seconds, progress=False, clusters=clusters,
                             weight_mode="adaptive")
            hil_clock = clocks[-1]
            hil_clock.cycle()
            # the vehicle's step less its physics and LiDAR: its sensors, ECU and CAN frames
            vs, ph, li = (np.asarray(hil_clock.cycles[n]) for n in ("vehicle step", "physics", "LiDAR cast"))
            hil_clock.cycles["sensors + ECU"] = list(vs - ph - li)
            del hil_clock.cycles["vehicle step"]
            loop = sum(sum(v) for v in hil_clock.cycles.values())
            factor = s.simulated_s / loop
            factors.append(factor)
            print(f"run {r + 1}: real-time factor {factor:.2f} ({s.simulated_s:.1f} simulated s, loop {loop:.1f} s "
                  f"of {s.wall_s:.1f} s with setup; {s.distance_m:.0f} m driven; plan p50 {s.plan_ms_p50:.1f} ms, "
                  f"maps p50 {s.map_ms_p50:.1f} ms, weights p50 {s.weight_ms_p50:.1f} ms)")
            print("\n".join(hil_clock.table(s.simulated_s)), flush=True)
    finally:
        demo_runner.LockstepHil = LockstepHil
    print(f"demo real-time factor, median of {args.runs}: {statistics.median(factors):.2f} "
          f"(runs {', '.join(f'{f:.2f}' for f in factors)})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("loop", choices=("vehicle-sim", "demo"))
    ap.add_argument("--seconds", type=float, default=None, help="simulated seconds a run (10 vehicle-sim, 20 demo)")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--scenario", default="base")
    ap.add_argument("--caster", choices=("embree", "pybullet"), default=None,
                    help="the LiDAR's caster (default: embree for vehicle-sim, the demo's default pybullet for demo)")
    ap.add_argument("--steps", type=int, default=1024, help="vehicle-sim: the LiDAR's azimuth steps")
    ap.add_argument("--bus", default="virtual:bench-realtime", help="vehicle-sim: its --bus")
    ap.add_argument("--lidar-port", type=int, default=23680)
    ap.add_argument("--nmea-port", type=int, default=23681)
    ap.add_argument("--core", type=int, default=None, help="the core to pin to (default: the last allowed)")
    args = ap.parse_args()
    args.pinned = pin(args.core)
    if args.loop == "vehicle-sim":
        args.seconds = args.seconds or 10.0
        args.caster = args.caster or "embree"
        bench_vehicle_sim(args)
    else:
        args.seconds = args.seconds or 20.0
        args.caster = args.caster or "pybullet"
        bench_demo(args)


if __name__ == "__main__":
    main()
