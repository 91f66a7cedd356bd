"""`offroad vehicle-sim --scenario X --bus IFACE:CHANNEL`: the simulated vehicle as its own process (HIL).

The pybullet vehicle behind its ECU, in real time on a CAN bus: it sends status, IMU, attitude, GNSS
and the e-stop unit's frames at their DBC rates and follows TRACK_SPEED_CMD in UNMANNED mode, stopping
on its own 100 ms after the commands stop. ``--write-route`` exports the scenario's route as GPX for
`offroad run`; ``--lidar-port`` streams the LiDAR as HDL-64E packets over UDP to the controller (with
``--lidar-model`` and ``--lidar-calibration``: that sensor's packets, cast through its vendor calibration);
``--nmea-port`` sends the GNSS as NMEA 0183 over UDP (for a controller with ``[nmea]``); ``--dbc`` and
``--signal-map`` make it speak the vehicle's own protocol, as the controller's ``[can]`` does.
SIGTERM / SIGINT end it; ``--summary`` writes what happened (distance, command timeouts and how fast
the ECU zeroed its targets after the last command) as JSON. Neither file is ever one of the inputs
(configuration, DEM, DBC, signal map, calibration) or the other one, nor an existing file without
``--force``; both are written through a temporary name (foundation/output_file.py).
"""

from __future__ import annotations

import argparse
import json
import signal
import threading
import time
from pathlib import Path

import can
import numpy as np

from can_dbc.values import DriveMode
from can_dbc.vehicle_protocol import load_protocol
from foundation.config import load_config
from foundation.output_file import OutputError, atomic_write_text, check_output
from foundation.realtime.rate_keeper import RateKeeper
from offroad.arg_types import non_negative_float, port, positive_int
from sim_bridge.lidar_packets.encoder import encode_scan
from sim_bridge.frame_sender import frame_sender
from sim_bridge.scenario_source import load_scenario
from sim_bridge.sim_config import LidarConfig, SimConfig
from sim_bridge.simulated_vehicle import CONTROL_PERIOD_NS, SimulatedVehicle
from sim_bridge.terrain.registry import SCENARIO_NAMES
from vehicle.runtime.bus_spec import open_bus, parse_bus_spec
from vehicle.runtime.realtime_loop import use_realtime_switch_interval


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", default="base", help=f"built-in scenario ({', '.join(SCENARIO_NAMES)}) or a DEM file")
    p.add_argument("--bus", default="udp_multicast:239.74.163.2",
                   help="interface:channel (socketcan:vcan0, udp_multicast:GROUP, virtual:NAME)")
    p.add_argument("--config", type=Path, help="simulator configuration TOML")
    p.add_argument("--duration", type=non_negative_float, help="stop after this many simulated seconds")
    p.add_argument("--mode", choices=["unmanned", "manned"], default="unmanned", help="drive mode the ECU reports")
    p.add_argument("--write-route", type=Path, help="write the scenario's route as GPX here before starting")
    p.add_argument("--lidar-port", type=port, help="stream the LiDAR as HDL-64E UDP packets to 127.0.0.1:PORT")
    p.add_argument("--lidar-steps", type=positive_int, default=120,
                   help="azimuth steps of the streamed LiDAR (64 beams, swept one sector per 10 ms cycle; the "
                        "default 120 keeps simulator, controller and perception real-time on 2 cores)")
    p.add_argument("--summary", type=Path, help="write a JSON summary here on exit")
    p.add_argument("--force", action="store_true", help="replace --write-route / --summary if they exist")
    p.add_argument("--lidar-model", choices=("hdl64e", "vlp16", "vlp32c"),
                   help="with --lidar-calibration: the sensor whose packets are sent (default: hdl64e)")
    p.add_argument("--lidar-calibration", type=Path, metavar="FILE",
                   help="the sensor's calibration (db.xml or velodyne-decoder YAML): its lasers are cast")
    p.add_argument("--world", choices=("pybullet", "kinematic"), default="pybullet",
                   help="pybullet physics, or skid-steer kinematics on the height map (no LiDAR; for a host where "
                        "pybullet cannot keep real time, such as the user-mode Linux guest)")
    p.add_argument("--nmea-port", type=port, help="send the GNSS as NMEA 0183 epochs over UDP to 127.0.0.1:PORT")
    p.add_argument("--dbc", nargs="+", default=["builtin"], metavar="FILE",
                   help="the vehicle's DBC file(s) to speak, as the controller's [can] dbc (default: builtin)")
    p.add_argument("--signal-map", type=Path, help="the signal map of those DBC files, as the controller's "
                                                  "[can] signal_map (needed with --dbc)")
    p.add_argument("--secoc-key", type=Path, metavar="FILE",
                   help="the e-stop unit signs its ESTOP frames with this key, as the controller's [can] "
                        "secoc_key_file verifies them (can_dbc/secoc.py)")
    p.add_argument("--secoc-freshness", type=Path, metavar="FILE",
                   help="keep the e-stop unit's sent freshness in FILE across its restarts (resumed above the "
                        "stored value by the values two writes can send; written each second and at exit), so a "
                        "controller that keeps its own accepts it after either side restarts (needs --secoc-key)")


SENDER_WRITE_PERIOD_S = 1.0


def _sender_freshness(args: argparse.Namespace, authenticator, db):
    """The e-stop unit's sent freshness kept in ``--secoc-freshness`` (vehicle/can_io/secoc_freshness.py): resumed
    above the stored values by what two write periods can send (⌈2 × 1 s / 50 ms⌉ = 40 for ESTOP at 20 Hz), so
    no value sent before a kill is sent again; None without the option."""
    if args.secoc_freshness is None:
        return None
    if authenticator is None:
        raise ValueError("--secoc-freshness needs --secoc-key (only signed frames carry a freshness value)")
    from vehicle.can_io.secoc_freshness import FreshnessPersister, read_freshness, required_margin

    stored = read_freshness(args.secoc_freshness)  # None: a first start; an unreadable file: SecOcError by name
    margin = required_margin(SENDER_WRITE_PERIOD_S, {n: db.cycle_time_ns(n) for n in authenticator.names})
    for name, value in (stored or {}).items():
        if authenticator.covers(name):
            authenticator.start_freshness(name, value + margin)
    return FreshnessPersister(authenticator, args.secoc_freshness, SENDER_WRITE_PERIOD_S,
                              values=authenticator.sent_freshness)


def run(args: argparse.Namespace) -> int:
    check_outputs(args)  # before the bus and the world start, not at the end of the run
    use_realtime_switch_interval()
    config = load_config(args.config, SimConfig) if args.config else SimConfig()
    interface, channel = parse_bus_spec(args.bus)
    scenario = load_scenario(args.scenario, config.terrain, config.seed, None, None, None, None)
    if args.write_route:
        from foundation.geo.local_utm import LocalUtmFrame
        from planning.route import GlobalRoute, write_gpx

        frame = LocalUtmFrame(scenario.origin_lat_deg, scenario.origin_lon_deg)
        write_gpx(GlobalRoute.from_local_xy(scenario.route_xy_m, frame, name=scenario.name), args.write_route)
    lidar_cfg = sender = calibration = nmea = None
    if args.lidar_port:
        from sim_bridge.lidar_packets.udp_sender import LidarUdpSender

        lidar_cfg = config.lidar.model_copy(update={"azimuth_steps": args.lidar_steps})
        if args.lidar_calibration is not None or args.lidar_model not in (None, "hdl64e"):
            from vehicle.pointcloud.laser_calibration import load_calibration

            calibration = load_calibration(args.lidar_model or "hdl64e", args.lidar_calibration)
            lidar_cfg = lidar_cfg.model_copy(update={"beams": calibration.n_lasers})
        sender = LidarUdpSender("127.0.0.1", args.lidar_port)
    if args.nmea_port:
        from sim_bridge.sensors.nmea_udp_sender import NmeaUdpSender

        nmea = NmeaUdpSender("127.0.0.1", args.nmea_port)
    db = load_protocol(args.dbc, args.signal_map)  # the same DBC and map as the controller's [can]
    authenticator = None
    if args.secoc_key is not None:  # refused here, naming the file, before the bus opens
        from can_dbc.secoc import load_key, protocol_authenticator

        authenticator = protocol_authenticator(db, load_key(args.secoc_key), ["ESTOP"])
    freshness = _sender_freshness(args, authenticator, db)
    mode = DriveMode.UNMANNED if args.mode == "unmanned" else DriveMode.MANNED
    try:
        bus = open_bus(interface, channel)
    except BaseException:
        if freshness is not None:
            freshness.abandon()  # nothing was sent: the file keeps what it held
        raise
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    try:
        with SimulatedVehicle(scenario, config, db, mode, lidar_cfg, lidar_sweep=True,
                              lidar_calibration=calibration, world=args.world, authenticator=authenticator) as vehicle:
            if nmea is not None:
                nmea.bind(vehicle.frame)
            summary = _loop(vehicle, bus, sender, lidar_cfg, stop, args.duration, calibration, nmea)
    finally:
        bus.shutdown()
        if freshness is not None:
            freshness.close()  # the last sent values, so the next start continues above them
        if sender is not None:
            sender.close()
        if nmea is not None:
            nmea.close()
    if args.summary:
        atomic_write_text(args.summary, json.dumps(summary, indent=1))
    print(f"offroad vehicle-sim: {summary['sim_s']:.1f} s in {summary['wall_s']:.1f} s "
          f"(real-time factor {summary['real_time_factor']:.2f}), {summary['distance_m']:.1f} m driven, "
          f"{summary['command_timeouts']} command timeouts, {summary['overruns']} overruns, {summary['resyncs']} resyncs")
    return 0


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse --write-route / --summary where one is an input, both are one file, or one exists without
    --force (OutputError, exit 2)."""
    dem = None if args.scenario in SCENARIO_NAMES else Path(args.scenario)
    dbc = [Path(f) for f in args.dbc if f != "builtin"]
    inputs = [args.config, dem, *dbc, args.signal_map, args.lidar_calibration]
    if args.write_route and args.summary and args.write_route.resolve() == args.summary.resolve():
        raise OutputError(f"--write-route and --summary are both {args.summary}: name two files")
    for option, path in (("--write-route", args.write_route), ("--summary", args.summary)):
        if path is not None:
            check_output(path, inputs, args.force, option)


def _loop(vehicle: SimulatedVehicle, bus, sender, lidar_cfg: LidarConfig | None, stop: threading.Event,
          duration_s: float | None, calibration=None, nmea=None, paced: bool = True) -> dict:
    """The vehicle's 10 ms cycle until ``stop`` or ``duration_s``: step, send, receive, stream the LiDAR and
    the NMEA; kept to real time by a RateKeeper, or as fast as the host allows with ``paced`` False (the
    capacity bench/bench_realtime.py measures: the same cycle, unpaced)."""
    rk = RateKeeper(CONTROL_PERIOD_NS)
    epoch_ns = time.monotonic_ns()  # LiDAR packet stamps in the host's monotonic time base
    now = 0
    start_xy = vehicle.truth().position_m[:2].copy()
    distance, last_xy, sent, received, bus_errors = 0.0, start_xy.copy(), 0, 0, 0
    send = frame_sender(bus)  # one system call a frame on SocketCAN
    while not stop.is_set() and (duration_s is None or now < duration_s * 1e9):
        for msg in vehicle.step(now):
            try:
                send(msg)
                sent += 1
            except Exception:  # noqa: BLE001 — a full or lost bus is the controller's problem to detect
                pass
        try:
            while (msg := bus.recv(timeout=0.0)) is not None:
                vehicle.receive(msg, now)
                received += 1
        except can.CanError:  # the link went down: the ECU sees no commands, times out and stops the tracks
            bus_errors += 1
        if sender is not None and vehicle.last_scan is not None:  # a revolution completed this cycle
            sender.send(encode_scan(vehicle.last_scan, lidar_cfg, epoch_ns + vehicle.last_scan.stamp_ns,
                                    calibration=calibration))
            vehicle.last_scan = None
        if nmea is not None and vehicle.last_gnss is not None:  # a GNSS epoch this cycle
            nmea.send(vehicle.last_gnss)
            vehicle.last_gnss = None
        xy = vehicle.truth().position_m[:2]
        distance += float(np.hypot(*(xy - last_xy)))
        last_xy = xy.copy()
        now += CONTROL_PERIOD_NS
        if paced:
            rk.keep_time()
    st = vehicle.ecu.state
    wall_s = (time.monotonic_ns() - epoch_ns) / 1e9
    return {"sim_s": now / 1e9, "wall_s": wall_s,
            # < 1: the host could not keep the vehicle real-time (cycles over 10 ms; each resync after
            # 5 late periods drops the lag), so its frames came late — the controller sees stale inputs
            "real_time_factor": now / 1e9 / wall_s if wall_s > 0 else 1.0, "resyncs": rk.resyncs,
            "distance_m": distance, "frames_sent": sent, "frames_received": received, "bus_errors": bus_errors,
            "command_timeouts": st.command_timeouts, "active_commands": st.active_commands,
            "max_target_mps": st.max_target_mps,
            "timeout_events_ms": [((z - c) / 1e6) for c, z in st.timeout_events],
            "rx_rejections": {f"{k[0]}:{k[1]}": v for k, v in vehicle.ecu.rejections.items()},
            "overruns": rk.overruns, "final_xy": last_xy.tolist(), "start_xy": start_xy.tolist()}
