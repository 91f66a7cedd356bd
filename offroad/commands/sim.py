"""`offroad sim`: drive a scenario with the route follower and record everything to MCAP.

The file is kill-safe (foundation/mcap/recorder.py); SIGTERM or Ctrl-C end the run at the next step
and close the file with its summary, and the exit status is then 128 + the signal (SIGTERM: 143).

``--out`` is never an input (the DEM, the configuration). A new name is recorded in place, created
exclusively, so a kill leaves the recording valid under the name asked for. An existing file is
refused without ``--force``; with it the run records under a temporary name beside it
(``.NAME.<pid>.tmp.mcap``) and renames it over the old file when the file is closed (at the end, or
after SIGTERM / Ctrl-C), so the old recording is kept until the new one is complete; a ``kill -9``
then leaves the old file as it was and the new recording, valid up to its last chunk, under the
temporary name.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from foundation.config import load_config
from foundation.output_file import atomic_path, check_output
from foundation.vehicle_config import VehicleConfig
from offroad.arg_types import positive_float
from offroad.commands.stop_signals import StopSignals
from sim_bridge.scenario_source import check_route_side_slope, load_scenario, parse_origin
from sim_bridge.sim_config import SimConfig
from sim_bridge.sim_runner import run_sim
from sim_bridge.terrain.registry import SCENARIO_NAMES
from vehicle.runtime.runtime_config import PlannerConfig


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", default="base",
                   help=f"built-in scenario ({', '.join(SCENARIO_NAMES)}) or a DEM file (.tif GeoTIFF, .npz, .npy, "
                        ".asc); default base")
    p.add_argument("--duration", type=float, default=60.0, help="simulated seconds (default 60)")
    p.add_argument("--out", type=Path, default=Path("run.mcap"),
                   help="MCAP file to write (default run.mcap); a new name is recorded in place and stays valid "
                        "after a kill")
    p.add_argument("--force", action="store_true",
                   help="replace --out if it exists: the run records under .NAME.<pid>.tmp.mcap beside it and "
                        "renames it over the old file once closed (a kill -9 leaves the old file and that one)")
    p.add_argument("--config", type=Path, help="simulator configuration TOML (every section optional)")
    p.add_argument("--seed", type=int, help="overrides the configuration's seed")
    p.add_argument("--route", help="DEM only: route 'x,y;x,y;...' in local metres (default: chosen along the terrain)")
    p.add_argument("--start", help="DEM only: start pose 'x,y,yaw_deg' (default: the route's start)")
    p.add_argument("--dem-cell-size", type=positive_float,
                   help="DEM grid spacing in metres, for a DEM that carries none (.npy, .npz without bounds, a "
                        "GeoTIFF without geotransform)")
    p.add_argument("--origin", help="DEM without georeferencing only: 'lat,lon' in degrees of its south-west sample "
                                    "(a GeoTIFF with a CRS, a .npz with bounds, are placed by their own)")
    p.add_argument("--force-route", action="store_true",
                   help="drive a DEM route whose side slope exceeds the planner's roll limit (refused otherwise)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--live", action="store_true", help="serve the recording's channels live over the Foxglove "
                                                       "WebSocket protocol at the configuration's [live] host:port")


def run(args: argparse.Namespace) -> int:
    dem = Path(args.scenario) if args.scenario not in SCENARIO_NAMES else None
    out = check_output(args.out, [dem, args.config], args.force)
    config = load_config(args.config, SimConfig) if args.config else SimConfig()
    if args.seed is not None:
        config = config.model_copy(update={"seed": args.seed})
    origin = parse_origin(args.origin) if args.origin else None
    scenario = load_scenario(args.scenario, config.terrain, config.seed, args.route, args.start,
                             args.dem_cell_size, origin)
    if "placement" in scenario.metadata:
        print(f"offroad sim: {scenario.description}; origin {scenario.origin_lat_deg:.7f}, "
              f"{scenario.origin_lon_deg:.7f}", flush=True)
    # the onboard defaults' roll limit and track gauge, for the route check
    warning = check_route_side_slope(scenario, VehicleConfig().geometry.track_gauge_m, PlannerConfig().max_roll_deg,
                                     args.force_route)
    if warning is not None:
        print(f"offroad sim: warning: {warning}; driven anyway (--force-route)", file=sys.stderr, flush=True)
    live = None
    if args.live:  # before the drive: a port in use refuses the start, naming it
        from foundation.mcap.live_view import LiveView

        live = LiveView(config.live.host, config.live.port, max_topic_rate_hz=config.live.max_topic_rate_hz)
        print(f"offroad sim: live view at {live.url} (Foxglove: Open connection, Foxglove WebSocket)", flush=True)
    try:
        summary, signals = _record(args, scenario, config, out, live)
    finally:
        if live is not None:
            live.close()
    size_mb = args.out.stat().st_size / 1e6
    print(f"{summary.line()}; wrote {args.out} ({size_mb:.1f} MB)")
    if summary.stopped:
        print(f"offroad sim: stopped by {signals.name} after {summary.duration_s:.2f} simulated s; "
              f"{args.out} is closed", file=sys.stderr)
        return signals.exit_status
    return 0


def _record(args, scenario, config, out, live):
    """The recording, under a temporary name where it replaces one (--force); its summary and the signals."""
    with StopSignals() as signals:
        if out.exists():  # --force: the old recording stays until the new one is closed
            with atomic_path(out) as tmp:
                summary = run_sim(scenario, config, args.duration, tmp, progress=not args.no_progress,
                                  stop=signals.stop, live=live)
        else:  # created exclusively: valid under its own name at every moment, a kill included
            summary = run_sim(scenario, config, args.duration, out, progress=not args.no_progress,
                              stop=signals.stop, live=live)
    return summary, signals
