"""`offroad maps RUN.mcap --frame N --out maps.png`: replay one recorded scan through the map builder
and render its five maps side by side (with route, guide point and ego). A log with raw LiDAR
packets (`[lidar] record_packets = true`) and no point clouds: the scan is decoded from the packets
with the configuration and calibration recorded in the log (lab/maps/map_replay.py). The PNG is never
the recording, nor an existing file without --force, and is written through a temporary name."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from foundation.output_file import check_output
from lab.maps.map_render import render_maps
from lab.maps.map_replay import replay_frame
from perception.map_channels import GRID_FIELDS


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("recording", type=Path, help="an MCAP log: `offroad sim`'s, or a run log with raw LiDAR packets")
    p.add_argument("--frame", type=int, default=0, help="LiDAR scan (or decoded revolution) index from 0 (default 0)")
    p.add_argument("--out", type=Path, default=Path("maps.png"), help="PNG to write (default maps.png)")
    p.add_argument("--force", action="store_true", help="replace --out if it exists")


def run(args: argparse.Namespace) -> int:
    check_output(args.out, [args.recording], args.force)
    replay = replay_frame(args.recording, args.frame)
    stack = replay.stack
    render_maps(stack, replay.route_world_xy_m, args.out,
                title=f"{args.recording.name} frame {replay.frame}/{replay.frames_in_file - 1}")
    check = ""
    if replay.recorded_layers is not None:
        worst = max(float(np.max(np.abs(replay.recorded_layers[n] - stack.layer(n).astype(np.float32))))
                    if n != "observed_level" else
                    float(np.max(np.abs(replay.recorded_layers[n] - stack.observed_level)))
                    for n in GRID_FIELDS)
        check = f"; replay vs recorded grid: max |Δ| = {worst:.3g}"
    print(f"frame {replay.frame}: guide point {stack.guide_kind} at ({stack.guide_point_xy_m[0]:.1f}, "
          f"{stack.guide_point_xy_m[1]:.1f}) m, {int(stack.obstacle.sum())} obstacle cells{check}; wrote {args.out}")
    return 0
