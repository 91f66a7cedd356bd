"""`offroad dataset build LOGS... --out DS [--history T] [--block-s S] [--validation-fraction F] [--held-out]
[--seed N] [--min-future-distance M] [--mode-change-margin S] [--jobs N] [--ray ADDRESS] [--resume]`:
training samples from MANNED driving logs (lab/dataset/dataset_builder.py: only the time the vehicle
reported MANNED, away from every mode change); `offroad dataset info DS` prints a built dataset's manifest
counts — what was dropped and why, and the seconds of each drive mode. Each run is read by a task of
its own — here one after the other, `--jobs N` at once on the process pool, or as Ray tasks with
`--ray local|HOST:PORT` (lab/cluster) — that writes the run's frames and samples as a part of the
dataset; the parts are merged into the same files whichever way they were built. The dataset is built
in ``.DS.build.tmp`` beside DS and renamed into place when complete; a build stopped part way keeps
its finished parts there and `--resume` (the same arguments) reads only the runs still missing. DS is
never one of the logs' directories, nor an existing non-empty directory without --force
(foundation/output_file.py)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from offroad.arg_types import fraction, positive_float, positive_int
from offroad.commands.ray_option import add_ray_option


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="dataset_command", metavar="SUBCOMMAND")
    sub.required = True
    b = sub.add_parser("build", help="samples (T map stacks, 6 s future, cluster label) from MCAP logs",
                       description="samples (T map stacks, 6 s future, cluster label) from MCAP logs")
    b.add_argument("logs", nargs="+", type=Path, help="MCAP files or directories (an offroad collect --out DIR)")
    b.add_argument("--out", type=Path, required=True,
                   help="dataset directory to write (built beside it under a temporary name, renamed when complete)")
    b.add_argument("--force", action="store_true", help="replace --out if it exists and is not empty")
    b.add_argument("--history", type=positive_int, default=5, help="T: map stacks per sample (default 5)")
    b.add_argument("--block-s", type=positive_float, default=30.0, help="train/validation blocks of time, s (default 30)")
    b.add_argument("--validation-fraction", type=fraction, default=0.05, help="share of blocks held out (default 0.05)")
    b.add_argument("--held-out", action="store_true",
                   help="every sample is validation (a test set from a fresh collection no model trains on)")
    b.add_argument("--split-by", choices=("scenario", "collection"), default="scenario",
                   help="validation blocks: every k-th of each scenario's runs (default), or of all runs in order "
                        "(which can alias with the collection's cycle over the scenarios)")
    b.add_argument("--seed", type=int, default=0)
    b.add_argument("--min-future-distance", type=float, default=1.0, metavar="M",
                   help="drop samples whose 6 s future stays within M metres of its start: the vehicle stuck "
                        "(default 1; 0 keeps them)")
    b.add_argument("--mode-change-margin", type=float, default=2.0, metavar="S",
                   help="only MANNED time is used; also drop samples within S seconds of a drive-mode change "
                        "(default 2; 0: no margin)")
    b.add_argument("--jobs", type=positive_int, default=1, help="runs read at once, each in its own process")
    add_ray_option(b)
    b.add_argument("--resume", action="store_true",
                   help="continue a build that stopped part way (the same arguments): its finished runs' parts are "
                        "kept, the others read")
    b.add_argument("--no-progress", action="store_true")
    i = sub.add_parser("info", help="a built dataset's counts", description="a built dataset's counts")
    i.add_argument("dataset", type=Path)


def run(args: argparse.Namespace) -> int:
    if args.dataset_command == "info":
        from lab.dataset.dataset_files import DatasetFiles

        m = DatasetFiles(args.dataset).manifest
        info = {k: m[k] for k in ("samples", "per_scenario", "dropped", "mode_s", "label_fit_m", "map_shape") if k in m}
        if "mode_s" in m:  # seconds of each drive mode per run (a dataset built before the manned-only rule has none)
            info["mode_s_per_run"] = {r["run"]: r["mode_s"] for r in m["runs"] if "mode_s" in r}
        print(json.dumps(info, indent=1))
        return 0
    from foundation.output_file import check_output_directory, resumable_output_directory
    from lab.dataset.run_part import PARTS
    from lab.dataset.cluster_labels import ClusterLabeler
    from lab.dataset.dataset_builder import build_dataset
    from lab.dataset.dataset_config import DatasetConfig
    from lab.dataset.run_logs import discover_runs
    from planning.clusters import BehaviourClusters, ClusterConfig
    from planning.primitives.library import PrimitiveLibrary, default_library_path
    from sim_bridge.terrain.registry import SCENARIO_NAMES

    config = DatasetConfig(history_steps=args.history, block_s=args.block_s,
                           validation_fraction=args.validation_fraction, held_out=args.held_out,
                           seed=args.seed, min_future_distance_m=args.min_future_distance,
                           split_by=args.split_by, mode_change_margin_s=args.mode_change_margin)
    check_output_directory(args.out, args.logs, args.force)  # before reading the logs
    runs = discover_runs(args.logs, SCENARIO_NAMES)
    library = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    clusters = BehaviourClusters(library, ClusterConfig(start_step_s=0.1, include_start_point=True))
    # kept after a stop only with a run's part finished in it (lab/dataset/run_part.py): what --resume reuses
    with resumable_output_directory(args.out, args.logs, args.force, args.resume,
                                    finished_pieces=f"{PARTS}/*.npz") as work:
        manifest = build_dataset(runs, work, ClusterLabeler(clusters, config.horizon_steps), config,
                                 progress=not args.no_progress, jobs=args.jobs, ray_address=args.ray,
                                 resume=args.resume)
    s = manifest["samples"]
    print(f"offroad dataset: {s['train']} train + {s['validation']} validation samples from {len(runs)} runs in "
          f"{args.out}; label fit {manifest['label_fit_m']['p50']:.2f} m p50; dropped {manifest['dropped']}; "
          f"seconds per drive mode {manifest['mode_s']}")
    return 0
