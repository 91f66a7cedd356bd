"""`offroad replay LOG... --planner adaptive|fixed:SCENARIO --out OUT.mcap`: the planning stack on a
run's recorded maps and states (lab/replay/replay_runner.py). OUT holds, per recorded map stack,
/replay/plan (the planner, the weights it used, the chosen trajectory, the selectable candidates'
costs and — adaptive — their distances to the prediction) and, adaptive, /planning/weights. Pass every
file of a rotated run. A log that cannot be replayed is refused with its file and channel named (exit 2).
OUT is never one of the logs, nor an existing file without --force; it is recorded under a temporary
name beside it and renamed into place when complete (foundation/output_file.py)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPLAY = "/replay/plan"
_NUMS = {"type": "array", "items": {"type": "number"}}
SCHEMA = {"title": "offroad.ReplayPlan", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "planner": {"type": "string"}, "planned": {"type": "boolean"},
    "mode": {"type": "string"}, "weights": _NUMS, "chosen": {"type": "integer"}, "chosen_costs": _NUMS,
    "chosen_total": {"type": "number"}, "t_s": _NUMS, "x_m": _NUMS, "y_m": _NUMS,
    "costs": {"type": "array", "items": _NUMS}, "distances_m": _NUMS}}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("logs", nargs="+", type=Path, help="the run's MCAP files (all of a rotated run)")
    p.add_argument("--planner", required=True, help="adaptive, or fixed:SCENARIO (the paper's weight row)")
    p.add_argument("--out", type=Path, required=True,
                   help="the replay's MCAP file (never one of the logs; written under a temporary name, renamed "
                        "when complete)")
    p.add_argument("--force", action="store_true", help="replace --out if it exists")
    p.add_argument("--model", type=Path, help="adaptive: the CNN-LSTM (.pt or ONNX directory; default: shipped)")
    p.add_argument("--predictor", choices=("network", "recorded"), default="network",
                   help="adaptive: the learner learns from the CNN-LSTM's prediction (network, default) or from the "
                        "run's own driven future in its place (recorded: an evaluation instrument)")
    p.add_argument("--max-frames", type=int, help="replay only the first N map stacks")
    p.add_argument("--no-progress", action="store_true")


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    import numpy as np
    from tqdm import tqdm

    from foundation.mcap.recorder import McapRecorder
    from foundation.output_file import check_output, output_file
    from lab.replay.recorded_run import ReplayError, read_recorded_run
    from lab.replay.replay_runner import parse_planner, replay
    from planning.primitives.library import PrimitiveLibrary, default_library_path
    from planning.weights.weight_channels import write_weights

    try:
        parse_planner(args.planner)
    except ValueError as exc:
        print(f"offroad replay: --{exc}", file=sys.stderr)
        return 2
    inputs = [*args.logs, args.model]
    check_output(args.out, inputs, args.force)  # before the logs are read, not after the replay
    try:
        recorded = read_recorded_run(args.logs)
    except ReplayError as exc:
        print(f"offroad replay: {exc}", file=sys.stderr)
        return 2
    if args.max_frames is not None:
        if args.max_frames < 1:
            print(f"offroad replay: --max-frames must be ≥ 1, got {args.max_frames}", file=sys.stderr)
            return 2
        recorded = replace(recorded, stacks=recorded.stacks[:args.max_frames])
    library = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    with tqdm(total=len(recorded.stacks), disable=args.no_progress, desc="replay", unit="frame") as bar:
        frames = replay(recorded, args.planner, library, model=args.model, progress=bar.update,
                        predictor=args.predictor)
    solutions = 0
    with output_file(args.out, inputs, args.force) as tmp, McapRecorder(tmp) as rec:
        for f in frames:
            chosen = f.costs[f.chosen].tolist() if f.planned else []
            total = float(np.dot(f.costs[f.chosen], f.weights)) if f.planned else 0.0
            rec.write_json(REPLAY, "offroad.ReplayPlan", SCHEMA, {
                "stamp_ns": f.stamp_ns, "planner": args.planner, "planned": f.planned, "mode": f.mode,
                "weights": list(f.weights), "chosen": f.chosen, "chosen_costs": chosen, "chosen_total": total,
                "t_s": f.t_s.tolist(), "x_m": f.x_m.tolist(), "y_m": f.y_m.tolist(), "costs": f.costs.tolist(),
                "distances_m": f.distances_m.tolist() if f.distances_m is not None else []}, f.stamp_ns)
            if f.solution is not None and f.solution.stamp_ns == f.stamp_ns:
                write_weights(rec, f.solution, f.stamp_ns)
                solutions += 1
    planned = [f for f in frames if f.planned]
    mean = np.mean([f.costs[f.chosen] for f in planned], axis=0) if planned else np.full(4, np.nan)
    print(f"{args.planner}: {len(planned)} of {len(frames)} frames planned; chosen costs (J_h, J_r, J_Γ, J_s) mean "
          f"({', '.join(f'{x:.3f}' for x in mean)}); final weights ({', '.join(f'{x:.2f}' for x in frames[-1].weights)})"
          + (f"; {solutions} weight solves" if solutions else "") + f"; written to {args.out}")
    return 0
