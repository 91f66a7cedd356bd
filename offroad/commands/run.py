"""`offroad run --config FILE`: the onboard controller process (systemd runs this on the vehicle).

Start-up refuses before anything moves: a bad configuration, a malformed or empty route file, a
bus that cannot be opened, a log directory that cannot be written. Then: READY to systemd, the
100 Hz loop until SIGTERM / SIGINT (or ``--duration``), and on the way out three inactive commands
(ENABLE 0, zero speeds) so the ECU stops at once rather than after its 100 ms timeout.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import signal
import threading
import time
from pathlib import Path

import numpy as np

from foundation.config import load_config
from foundation.geo.local_utm import LocalUtmFrame
from foundation.mcap.run_context import write_run_context
from foundation.mcap.vehicle_frames import write_start
from foundation.output_file import atomic_write_text, check_output
from foundation.realtime.memory_lock import lock_process_memory, locked_bytes
from foundation.realtime.process_clock import process_age_s
from foundation.realtime.thread_scheduling import SchedulingPlan, ThreadRole, configure, enter_thread
from offroad.arg_types import positive_float
from perception.ego_state import lidar_mount
from perception.map_builder import MapBuilder
from planning.human_like_planner import HumanLikePlanner
from planning.route.route_file import load_route
from vehicle.can_io.receiver import CanReceiveThread
from vehicle.can_io.transmitter import CanTransmitter, allowed_ids_for_sender
from vehicle.logging.runtime_log import RuntimeLog
from vehicle.runtime import log_records
from vehicle.runtime.build import (
    CYCLE_NS,
    adaptive_weights,
    build_controller,
    build_planner,
    human_like_planner,
    secoc_authenticator,
    vehicle_protocol,
)
from vehicle.runtime.bus_spec import open_bus
from vehicle.runtime.log_records import write_can_protocol
from vehicle.runtime.realtime_loop import run_loop, use_realtime_switch_interval
from vehicle.runtime.runtime_config import RuntimeConfig
from vehicle.service.can_link import check_unit_channel
from vehicle.service.notifier import ServiceNotifier


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, required=True, help="deployment TOML (see deploy/config.example.toml)")
    p.add_argument("--duration", type=positive_float, help="stop after this many seconds (default: run until SIGTERM)")
    p.add_argument("--engage-when-ready", action="store_true",
                   help="request engagement once, the first time everything has been ready for 1 s (HIL)")
    p.add_argument("--summary", type=Path, help="write a JSON summary of the run here on exit (never over the "
                                                "configuration or the route; written whole, renamed into place)")
    p.add_argument("--force", action="store_true", help="replace --summary if it exists")
    p.add_argument("--live", action="store_true", help="serve the log's channels live over the Foxglove WebSocket "
                                                       "protocol at [live] host:port (docs/foxglove.md)")
    p.add_argument("--channel", help="the CAN link the unit was started for (offroad-pilot@CHANNEL): refused "
                                     "unless it is [can] channel")


def run(args: argparse.Namespace) -> int:
    use_realtime_switch_interval()
    cfg = load_config(args.config, RuntimeConfig)
    check_unit_channel(cfg.can.channel, args.channel, str(args.config))
    if args.summary:  # refused now, not after the run
        check_output(args.summary, (args.config, cfg.route.file, cfg.can.secoc_key_file), args.force, "--summary")
    rt = cfg.realtime  # per-thread real-time scheduling and the memory lock: refused here, naming the limit
    scheduling = configure(SchedulingPlan(rt.policy, rt.control_priority, rt.receive_priority,
                                           rt.background_priority))
    scheduling.check()
    locked = lock_process_memory() if rt.lock_memory else None
    protocol = vehicle_protocol(cfg)  # the vehicle's DBC and signal map: refused here, before anything moves
    secoc_authenticator(cfg, protocol)  # the SecOC key file and messages too
    first = load_route(cfg.route.file, None, max_segment_m=cfg.route.max_point_gap_m)
    lat0 = cfg.route.origin_latitude_deg if cfg.route.origin_latitude_deg is not None else float(first.latitude_deg[0])
    lon0 = cfg.route.origin_longitude_deg if cfg.route.origin_longitude_deg is not None else float(first.longitude_deg[0])
    frame = LocalUtmFrame(lat0, lon0)
    route = load_route(cfg.route.file, frame, max_segment_m=cfg.route.max_point_gap_m)
    # The planner first: a bad [planner] (library missing, for another vehicle) fails here, before the bus
    # is opened or anything is sent; its behaviour clusters are built here (~1 s, their orders read from a file).
    inner_planner = build_planner(cfg, route.xy_m)
    if adaptive_weights(cfg, maps=cfg.lidar.source == "udp"):  # the model too: refused here, before the bus opens
        inner_planner = human_like_planner(cfg, inner_planner)
    live = None
    if args.live:  # before the bus opens: a port in use refuses the start, naming it
        from foundation.mcap.live_view import LiveView

        live = LiveView(cfg.live.host, cfg.live.port, max_topic_rate_hz=cfg.live.max_topic_rate_hz)
        print(f"offroad run: live view at {live.url} (Foxglove: Open connection, Foxglove WebSocket)", flush=True)
    try:
        bus = open_bus(cfg.can.interface, cfg.can.channel, cfg.can.bitrate,
                       receive=protocol.received_frames() if cfg.can.receive_filters else None)
    except BaseException:
        if live is not None:
            live.close()
        raise
    lc = cfg.log
    try:
        log = RuntimeLog(lc.directory, prefix=lc.prefix, max_file_bytes=lc.max_file_bytes,
                         chunk_size=lc.chunk_size_bytes, flush_period_s=lc.flush_period_s, queue_size=lc.queue_size,
                         fsync=lc.fsync, live=live)
    except BaseException:
        bus.shutdown()
        if live is not None:
            live.close()
        raise
    write_run_context(log, route.xy_m, cfg.maps, time.monotonic_ns(), route.name or str(cfg.route.file))  # replay
    write_can_protocol(log, protocol, time.monotonic_ns())  # how to read the raw frames later
    # Foxglove's frames: the LiDAR's mounting and the GNSS antenna's lever arm, as the estimator applies it
    write_start(log, route.xy_m, lidar_mount(cfg.vehicle.geometry).translation_m, cfg.estimator.gnss_antenna_body_m,
                time.monotonic_ns())
    notifier = ServiceNotifier(cfg.service.stall_limit_ns)
    source = planner = controller = control = nmea = freshness = None
    try:
        if cfg.lidar.source == "udp":
            from vehicle.pointcloud.configured_source import point_cloud_source
            from vehicle.runtime.perception_planner import PerceptionPlanner

            source = point_cloud_source(cfg.lidar, log)  # the sensor's model, calibration and return mode
            if isinstance(inner_planner, HumanLikePlanner):
                inner_planner.log = log
            planner = PerceptionPlanner(inner_planner, source,
                                        MapBuilder(cfg.maps, lidar_mount(cfg.vehicle.geometry)), route.xy_m, log,
                                        point_cloud_every=lc.point_cloud_every)
        if args.engage_when_ready:
            cfg = cfg.model_copy(update={"safety": cfg.safety.model_copy(update={"engage_when_ready": True})})
        if cfg.nmea is not None:  # GNSS from an NMEA receiver (serial or UDP) in place of the CAN GNSS frames
            from vehicle.gnss.factory import open_nmea_source

            nmea = open_nmea_source(cfg.nmea, frame)
        controller = build_controller(cfg, protocol, route.xy_m, frame, log=log,
                                      planner=planner if planner is not None else inner_planner, nmea=nmea)
        if controller.rx.authenticator is not None:  # its freshness kept across restarts, written off the loop
            from vehicle.can_io.secoc_freshness import FreshnessPersister

            print(f"offroad run: {controller.rx.authenticator.resumed_from}", flush=True)
            freshness = FreshnessPersister(controller.rx.authenticator, cfg.can.secoc_freshness_file,
                                           cfg.can.secoc_freshness_write_period_s)
        if cfg.control.socket is not None:  # offroad ctl: engage, disengage, reset, status
            from vehicle.service.control_socket import ControlServer

            status = controller.status
            control = ControlServer(cfg.control.socket, controller.operator_requests,
                                    lambda: {**status(), "threads": scheduling.grants()},
                                    mode=cfg.control.socket_mode, answer_timeout_s=cfg.control.answer_timeout_s)
        transmitter = CanTransmitter(bus, allowed_ids_for_sender(protocol))
        stop = threading.Event()
        for sig in (signal.SIGTERM, signal.SIGINT):
            signal.signal(sig, lambda *_: stop.set())
        enter_thread(ThreadRole.CONTROL)  # this thread runs the loop; threads it starts take their own roles
        print(f"offroad run: {_scheduling_words(rt)}" + (f"; memory locked ({locked})" if locked else ""),
              flush=True)
        with CanReceiveThread(bus) as receiver:
            # the watchdog vouches for every critical thread: a dead or stuck one stops the pings (a restart)
            svc = cfg.service
            notifier.watch("can-receive", lambda: receiver.progress_ns, svc.deadline_ns("can-receive"))
            notifier.watch("log-writer", lambda: log.progress_ns, svc.deadline_ns("log-writer"))
            slot = controller.planner
            if slot.threaded:
                notifier.watch("planner", lambda: slot.progress_ns, svc.deadline_ns("planner"))
            notifier.ready()
            ready_s, ready_ns = process_age_s(), time.monotonic_ns()
            notifier.status(f"running: route {route.name or cfg.route.file} ({route.length_m:.0f} m)")
            stats = run_loop(controller, receiver, transmitter, CYCLE_NS, stop, notifier, log,
                             duration_s=args.duration)
            for _ in range(3):
                for frame in controller.stop_frames():
                    transmitter.send(frame)
        notifier.stopping()
        threads = scheduling.grants()
        log_records.write_threads(log, time.monotonic_ns(), threads)  # what each thread ran under
    finally:
        if control is not None:
            control.close()
        if nmea is not None:
            nmea.close()
        if freshness is not None:
            freshness.close()  # the last accepted values, at a clean stop
        if controller is not None:
            controller.planner.close()
        if source is not None:
            source.close()
        log.close()
        if live is not None:
            live.close()
        notifier.close()
        bus.shutdown()
    cpu = np.array(stats.cpu_ns) / 1e3
    err = np.array(stats.period_errors_ns) / 1e3
    states = dict(controller.stats.states)
    summary = {
        "cycles": stats.cycles, "overruns": stats.overruns, "states": states,
        "cycle_cpu_us_p50": float(np.median(cpu)) if len(cpu) else None,
        "period_error_us_p99": float(np.percentile(err, 99)) if len(err) else None,
        "rx_rejections": {f"{k[0]}:{k[1]}": v for k, v in controller.rx.rejections.items()},
        "tx_refused": transmitter.refused, "tx_bus_errors": transmitter.bus_errors,
        "events": [(t, n, d) for t, n, d in controller.stats.events[-50:]],
        "threads": threads, "locked_bytes": locked_bytes() if locked else None,
        "watchdog": {"watched": ["control", *notifier.watched], "pings": notifier.pings_sent,
                     "stalls": notifier.stalls},
        "log_files": [str(f) for f in log.files], "log_dropped": log.stats().dropped_queue_full,
        "maps_built": planner.maps_built if planner is not None else 0, "plans": controller.planner.plans,
        "lidar": dataclasses.asdict(source.stats) if source is not None else None,
        "live_view": None if live is None else dataclasses.asdict(live.stats()),
        "secoc_freshness": None if freshness is None else {"writes": freshness.writes, "failures": freshness.failures,
                                                           "last_error": freshness.last_error},
        # seconds from the process's start to READY and to the first cycle's frames sent (bench/bench_start.py)
        "ready_s": ready_s, "first_cycle_s": None if ready_s is None or stats.first_cycle_ns is None
        else ready_s + (stats.first_cycle_ns - ready_ns) / 1e9,
    }
    if args.summary:
        atomic_write_text(args.summary, json.dumps(summary, indent=1))
    print(f"offroad run: {stats.cycles} cycles, {stats.overruns} overruns, states {states}, "
          f"{sum(controller.rx.rejections.values())} rx rejections, log {', '.join(summary['log_files'])}")
    return 0


def _scheduling_words(rt) -> str:
    """What the journal's first line says of [realtime]."""
    if rt.policy == "none":
        return "real-time none"
    rest = f"SCHED_RR {rt.background_priority}" if rt.background_priority else "SCHED_OTHER"
    return (f"real-time {rt.policy} (control {rt.control_priority}, CAN receive {rt.receive_priority}, "
            f"every other thread {rest})")
