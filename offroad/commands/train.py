"""`offroad train DS --out DIR [--resume] [--model cnn_lstm|history_lstm] [--drop-channel NAME] ...`:
train a predictor on a built dataset (lab/training/trainer.py). DIR gets model.pt (the best
epoch by validation ADE), checkpoint.pt (to --resume), history.json and metrics.json, each written
through a temporary name. A non-empty DIR is refused unless --resume continues its training or --force
starts a new one there (the earlier files stay until the new run's first epoch replaces them); DIR is
never the dataset (foundation/output_file.py).

`torchrun --nproc-per-node N -m offroad.main train ...` trains on N processes (DistributedDataParallel,
lab/training/distributed.py; with --nnodes, on several machines sharing DS and DIR); rank 0 alone writes.
`--device cuda` trains on the GPU (process r on GPU LOCAL_RANK), refused where there is none."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from offroad.arg_types import positive_float, positive_int


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("dataset", type=Path, help="a dataset directory (offroad dataset build ... --out DS)")
    p.add_argument("--out", type=Path, required=True, help="directory for model.pt, checkpoint.pt, history.json")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its checkpoint")
    p.add_argument("--force", action="store_true",
                   help="start a new run in a non-empty --out, replacing its model.pt, checkpoint.pt, history.json "
                        "and metrics.json as it writes them")
    p.add_argument("--model", choices=["cnn_lstm", "history_lstm"], default="cnn_lstm")
    p.add_argument("--drop-channel", action="append", default=[], metavar="NAME",
                   help="train without this map layer (an ablation); repeatable")
    p.add_argument("--config", type=Path, help="a TOML of TrainConfig fields (lab/training/train_config.py)")
    p.add_argument("--epochs", type=positive_int)
    p.add_argument("--patience", type=int)
    p.add_argument("--max-minutes", type=positive_float, help="stop after the epoch that passes this much wall time")
    p.add_argument("--max-train-samples", type=positive_int, help="train on the first N training samples only")
    p.add_argument("--width", type=positive_int, help="the CNN's first-layer channels")
    p.add_argument("--seed", type=int)
    p.add_argument("--device", choices=["cpu", "cuda"], default="cpu",
                   help="where to train (cuda: refused where torch sees no GPU; under torchrun, GPU LOCAL_RANK)")
    p.add_argument("--no-progress", action="store_true")


def train_config_from(args: argparse.Namespace, channels: list[str]):
    from foundation.config import load_config
    from lab.training.train_config import TrainConfig

    config = load_config(args.config, TrainConfig) if args.config else TrainConfig()
    update = {k: v for k, v in (("model", args.model), ("epochs", args.epochs), ("patience", args.patience),
                                ("max_minutes", args.max_minutes), ("max_train_samples", args.max_train_samples),
                                ("width", args.width), ("seed", args.seed)) if v is not None}
    if args.drop_channel:
        unknown = sorted(set(args.drop_channel) - set(channels))
        if unknown:
            raise ValueError(f"--drop-channel {', '.join(unknown)}: the dataset's channels are {', '.join(channels)}")
        update["channels"] = [c for c in (config.channels or channels) if c not in args.drop_channel]
        if not update["channels"]:
            raise ValueError("--drop-channel dropped every map layer")
    return TrainConfig(**{**config.model_dump(), **update})


def check_out(args: argparse.Namespace) -> None:
    """Refuse an --out that is the dataset, or that is not empty without --resume or --force (OutputError)."""
    from foundation.output_file import OutputError, check_output_directory

    if args.resume and args.force:
        raise OutputError("--resume continues the run in --out, --force replaces it: pass one of them")
    checkpoint = args.out / "checkpoint.pt"
    if checkpoint.exists() and not (args.resume or args.force):
        raise OutputError(f"{checkpoint} exists: pass --resume to continue it, --force to replace it, or another --out")
    check_output_directory(args.out, [args.dataset, args.config], args.resume or args.force, replaced=False)


def run(args: argparse.Namespace) -> int:
    from foundation.output_file import atomic_write_text
    from lab.dataset.dataset_files import DatasetFiles
    from lab.training.trainer import Trainer

    check_out(args)
    ds = DatasetFiles(args.dataset)
    config = train_config_from(args, ds.channels)
    trainer = Trainer(ds, args.out, config, progress=not args.no_progress, device=args.device)
    metrics = trainer.run(resume=args.resume, replace=args.force)
    if not trainer.ranks.main:
        return 0  # rank 0 writes the metrics and says what was trained
    atomic_write_text(args.out / "metrics.json", json.dumps(metrics, indent=1))
    print(f"offroad train: {config.model} best at epoch {metrics['epoch']} (stopped by {metrics['stopped_by']}): "
          f"validation ADE {metrics['val_ade_m']:.3f} m, FDE {metrics['val_fde_m']:.3f} m on "
          f"{metrics['val_samples']} samples; {args.out / 'model.pt'}")
    return 0
