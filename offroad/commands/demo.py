"""`offroad demo`: the closed loop — simulator, perception maps, planner and the vehicle runtime over CAN.

No arguments: the built-in default scenario (`base`). ``--scenario NAME`` or ``--all`` (the six), or your own
terrain: ``--scenario FILE`` (a DEM: GeoTIFF, .npz, .npy, .asc) with ``--dem-cell-size``, ``--route``,
``--start`` and ``--origin``, through the same code as `offroad sim` (sim_bridge/scenario_source.py). A DEM
is placed by its own georeferencing, or where ``--origin`` says, or refused naming what is missing; a route
whose side slope exceeds the planner's roll limit is refused before the drive, naming where and how steep,
unless ``--force-route`` (then the line is printed and the drive goes ahead). Each run
writes its MCAP log(s) under ``--out`` and prints a one-line summary; the exit status is 1 if a scenario
missed its goal or a safety stop happened. SIGTERM or Ctrl-C end the drive at the next cycle, close its
log with the summary and skip the scenarios after it; the exit status is then 128 + the signal (143).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from foundation.config import load_config
from lab.harness.demo_runner import demo_config, run_demo
from offroad.arg_types import positive_float
from offroad.commands.stop_signals import StopSignals
from planning.weights.weight_config import WeightConfig
from sim_bridge.scenario_source import check_route_side_slope, load_scenario, parse_origin
from sim_bridge.sim_config import SimConfig
from sim_bridge.terrain.registry import SCENARIO_NAMES
from vehicle.runtime.build import shared_clusters

DEMO_LIDAR_AZIMUTH_STEPS = 512  # the demo's LiDAR: 64 × 512, about twice as fast as `offroad sim`'s 64 × 1024
# (bench_lidar); a --config that names [lidar] azimuth_steps sets it, one that does not leaves this default


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", default="base", help=f"built-in scenario ({', '.join(SCENARIO_NAMES)}) or a DEM file")
    p.add_argument("--all", action="store_true", help="every built-in scenario, one after the other")
    p.add_argument("--dem-cell-size", type=positive_float,
                   help="DEM grid spacing in metres, for a DEM that carries none (.npy, .npz without bounds, a "
                        "GeoTIFF without geotransform)")
    p.add_argument("--route", help="DEM only: route 'x,y;x,y;...' in local metres (default: chosen along the terrain)")
    p.add_argument("--start", help="DEM only: start pose 'x,y,yaw_deg' (default: the route's start)")
    p.add_argument("--origin", help="DEM without georeferencing only: 'lat,lon' in degrees of its south-west sample "
                                    "(a GeoTIFF with a CRS, a .npz with bounds, are placed by their own)")
    p.add_argument("--force-route", action="store_true",
                   help="drive a DEM route whose side slope exceeds the planner's roll limit (refused otherwise)")
    p.add_argument("--out", type=Path, default=Path("demo_logs"),
                   help="directory for the MCAP logs and pictures (default demo_logs); each gets a new name, no "
                        "file in it is written over")
    p.add_argument("--config", type=Path, help="simulator configuration TOML; it changes only the settings it names "
                                               f"(the demo's LiDAR: {DEMO_LIDAR_AZIMUTH_STEPS} azimuth steps "
                                               "unless it names [lidar] azimuth_steps)")
    p.add_argument("--max-time", type=positive_float, default=300.0, help="give up after this many simulated seconds")
    p.add_argument("--planner", choices=["primitives", "route"], default="primitives",
                   help="the 10 Hz planner: the primitive planner (paper §4.3, default) or the stand-in route planner")
    p.add_argument("--weights", choices=["adaptive", "fixed"], default="adaptive",
                   help="adaptive (default): the weights learned from the CNN-LSTM's prediction (paper §4.2); "
                        "fixed: the configured weights (the paper's base row)")
    p.add_argument("--learner", type=Path, help="WeightConfig TOML: the weight learner of --weights adaptive "
                                                "(default: the onboard one; e.g. candidate_set = \"drivable\")")
    p.add_argument("--selection", choices=["stages", "costs"],
                   help="the primitive planner's candidate selection ([planner] selection; default: its default)")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--live", action="store_true", help="serve the log's channels live over the Foxglove WebSocket "
                                                       "protocol at the configuration's [live] host:port "
                                                       "(default ws://127.0.0.1:8765; docs/foxglove.md)")


@contextlib.contextmanager
def _closing(live):
    try:
        yield live
    finally:
        if live is not None:
            live.close()


def demo_sim_config(path: Path | None) -> SimConfig:
    """The demo's simulator configuration: ``path``'s (None: the defaults), with the demo's own default
    LiDAR resolution (DEMO_LIDAR_AZIMUTH_STEPS) wherever the file does not name [lidar] azimuth_steps — a
    configuration changes only the settings it names."""
    config = load_config(path, SimConfig) if path is not None else SimConfig()
    named = "lidar" in config.model_fields_set and "azimuth_steps" in config.lidar.model_fields_set
    if not named:
        config = config.model_copy(update={"lidar": config.lidar.model_copy(
            update={"azimuth_steps": DEMO_LIDAR_AZIMUTH_STEPS})})
    return config


def run(args: argparse.Namespace) -> int:
    config = demo_sim_config(args.config)
    learner = load_config(args.learner, WeightConfig) if args.learner else None
    dem_options = [o for o, v in (("--dem-cell-size", args.dem_cell_size), ("--route", args.route),
                                  ("--start", args.start), ("--origin", args.origin)) if v is not None]
    if args.all and dem_options:
        raise ValueError(f"{', '.join(dem_options)} apply to a DEM file (--scenario FILE), not to --all")
    origin = parse_origin(args.origin) if args.origin is not None else None
    runtime = demo_config(args.planner, args.weights, selection=args.selection)  # its roll limit and track gauge, for the route check
    names = list(SCENARIO_NAMES) if args.all else [args.scenario]
    scenarios = {}
    for name in names:  # every scenario loaded and checked before the first drive: a refusal costs no drive
        scenario = load_scenario(name, config.terrain, config.seed, args.route, args.start, args.dem_cell_size, origin)
        if "placement" in scenario.metadata:
            print(f"offroad demo: {scenario.description}; origin {scenario.origin_lat_deg:.7f}, "
                  f"{scenario.origin_lon_deg:.7f}", flush=True)
        warning = check_route_side_slope(scenario, runtime.vehicle.geometry.track_gauge_m,
                                         runtime.planner.max_roll_deg, args.force_route)
        if warning is not None:
            print(f"offroad demo: warning: {warning}; driven anyway (--force-route)", file=sys.stderr, flush=True)
        scenarios[name] = scenario
    args.out.mkdir(parents=True, exist_ok=True)
    ok, cut = True, False
    clusters = None
    live = None
    if args.live:  # before the drive: a port in use refuses the start, naming it
        from foundation.mcap.live_view import LiveView

        live = LiveView(config.live.host, config.live.port, max_topic_rate_hz=config.live.max_topic_rate_hz)
        print(f"offroad demo: live view at {live.url} (Foxglove: Open connection, Foxglove WebSocket)", flush=True)
    with StopSignals() as signals, _closing(live):
        for name in names:
            if signals.stop.is_set():
                cut = True
                break
            scenario = scenarios[name]
            if clusters is None and len(names) > 1:  # warm the primitive planner's clusters once for all runs
                clusters = shared_clusters(runtime, scenario.route_xy_m)
            summary = run_demo(scenario, config, args.out, max_s=args.max_time, progress=not args.no_progress,
                               planner_name=args.planner, clusters=clusters,
                               weight_mode=args.weights if args.planner == "primitives" else "fixed",
                               learner=learner, figure=True, stop=signals.stop, live=live,
                               selection=args.selection)
            print(summary.line() + f"; log {', '.join(summary.log_files)}; picture {summary.figure}")
            ok &= summary.goal_reached_s is not None and not summary.stopped_by_safety
            if summary.stopped:
                cut = True
                break
    if live is not None:
        print(f"offroad demo: {live.stats().line()}", flush=True)
    if cut:
        print(f"offroad demo: stopped by {signals.name}; the logs written are closed", file=sys.stderr)
        return signals.exit_status
    return 0 if ok else 1
