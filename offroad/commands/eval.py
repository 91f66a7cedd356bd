"""`offroad eval SUBCOMMAND`: the experiments as tables (CSV + Markdown) and figures.

`offroad eval prediction --dataset TEST_DS --models DIR --out OUT [--train TRAIN_DS]`: the paper's
prediction table (full model, each map removed, LSTM-only, constant velocity) on TEST_DS's validation
samples (a `--held-out` dataset: all of them), with a figure per scenario. Models come from DIR
(lab/evaluation/prediction_methods.py); with --train the missing ones are trained first — one after the
other, `--jobs N` at once on the process pool or as Ray tasks with `--ray local|HOST:PORT` (lab/cluster),
each into a model directory of its own renamed into place when complete — and an interrupted training
resumes from its checkpoint. Methods also trained with other seeds
(DIR/<method>.seed<K>) are compared averaged over their seeds as well.

Every subcommand writes its tables and figures into OUT, each file through a temporary name. OUT is never
one of the inputs, and a non-empty OUT is refused without --force (with it, the files of the subcommand's
names are replaced and the others kept: a cached replay, another subcommand's tables); so is an existing
results page of `eval all` (foundation/output_file.py).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from offroad.arg_types import positive_float, positive_int
from offroad.commands.ray_option import add_ray_option


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="eval_command", metavar="SUBCOMMAND")
    sub.required = True
    e = sub.add_parser("prediction", help="ADE/FDE of the CNN-LSTM, its map ablations and the baselines",
                       description="ADE/FDE of the CNN-LSTM, its map ablations and the baselines")
    e.add_argument("--dataset", type=Path, required=True, help="the test dataset (its validation samples are used)")
    e.add_argument("--models", type=Path, required=True, help="directory of the methods' models")
    e.add_argument("--out", type=Path, required=True, help="directory for prediction.csv, .md and figures")
    e.add_argument("--train", type=Path, help="training dataset: train the methods whose model is missing")
    e.add_argument("--config", type=Path, help="TrainConfig TOML for the trainings (each method changes channels "
                                               "or model only)")
    e.add_argument("--epochs", type=positive_int)
    e.add_argument("--max-minutes", type=positive_float, help="wall-time budget of each training")
    e.add_argument("--jobs", type=positive_int, default=1,
                   help="trainings at once, each in its own process on cores // N torch threads (at most the "
                        "config's; default 1: one after the other, here)")
    add_ray_option(e)
    e.add_argument("--no-figures", action="store_true")
    e.add_argument("--no-progress", action="store_true")
    from offroad.commands.eval_weights import add_weight_parsers

    add_weight_parsers(sub)
    for parser in sub.choices.values():
        parser.add_argument("--force", action="store_true", help=FORCE_HELP)


FORCE_HELP = "write into a non-empty --out (its files of this subcommand's names are replaced, the rest kept)"
INPUTS = ("dataset", "models", "train", "config", "logs", "model", "learner", "sim_config", "closedloop_sim_config",
          "prediction")


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse --out (and `all`'s results page) where it is an input, or exists without --force
    (OutputError), before any experiment runs."""
    from foundation.output_file import check_output, check_output_directory

    names = [n for n in INPUTS if not (n == "logs" and args.eval_command == "closedloop")]  # there: the drives' logs
    inputs = [getattr(args, n, None) for n in names]
    resumed = getattr(args, "resume", False)  # closedloop --resume continues the run in --out
    check_output_directory(args.out, inputs, args.force or resumed, replaced=False)
    if args.eval_command == "all":
        check_output(args.results or args.out / "RESULTS.md", inputs, args.force, "--results")


def _prediction(args: argparse.Namespace) -> int:
    import numpy as np

    from foundation.config import load_config
    from foundation.output_file import atomic_write_text
    from lab.dataset.dataset_files import DatasetFiles
    from lab.evaluation.prediction_eval import check_targets, evaluate_methods, markdown, table_rows, write_csv
    from lab.evaluation.prediction_figure import pick_sample, prediction_figure
    from lab.evaluation.prediction_methods import ensure_all_trained, prediction_methods, seed_model_paths
    from lab.training.train_config import TrainConfig

    test = DatasetFiles(args.dataset)
    train = DatasetFiles(args.train) if args.train else None
    base = load_config(args.config, TrainConfig) if args.config else TrainConfig()
    update = {k: v for k, v in (("epochs", args.epochs), ("max_minutes", args.max_minutes)) if v is not None}
    base = base.model_copy(update=update)
    methods = prediction_methods((train or test).channels, base)
    files = ensure_all_trained(methods, args.models, train, progress=not args.no_progress, jobs=args.jobs,
                               ray_address=args.ray)
    idx = test.indices("validation")
    if len(idx) == 0:
        raise ValueError(f"{args.dataset}: no validation sample to evaluate on")
    seeds = {m.name: seed_model_paths(args.models, m.name) for m in methods if m.train is not None}
    results = evaluate_methods(methods, files, test, idx, seeds)
    scenarios = test.scenario_of(idx)
    rows = table_rows(results, scenarios, test.samples["run"][idx])
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(rows, args.out / "prediction.csv")
    from lab.training.metrics import ade_fde

    floor = ade_fde(test.samples["label_xy"][idx], test.samples["future_xy"][idx])
    md = markdown(results, rows, str(args.dataset)) + (
        f"\nThe labels themselves (each future fitted to its behaviour cluster, the paper's training target) "
        f"are ADE {floor[0]:.3f} m / FDE {floor[1]:.3f} m from the recorded futures.\n")
    targets = check_targets(rows)
    atomic_write_text(args.out / "prediction.md", md + "\n" + "\n".join(f"- {t}" for t in targets) + "\n")
    atomic_write_text(args.out / "prediction.json", json.dumps({
        "dataset": str(args.dataset), "samples": int(len(idx)), "label_floor_m": {"ade": floor[0], "fde": floor[1]},
        "models": {k: str(v) for k, v in files.items()},
        "seed_models": {k: [str(p) for p in v] for k, v in seeds.items() if v}, "rows": rows, "targets": targets},
        indent=1))
    if not args.no_figures:
        scen = np.asarray(scenarios)
        by_name = {r.method.name: r for r in results}
        shown = [n for n in ("full", "history_lstm", "constant_velocity") if n in by_name]
        for s in sorted(set(scenarios)):
            k = pick_sample(test, idx, scen == s)
            if k is None:
                continue
            row = int(np.flatnonzero(idx == k)[0])
            full = by_name.get("full")
            title = (f"{s}: sample {k}, {test.samples['speed_mps'][k]:.1f} m/s"
                     + (f"; CNN-LSTM ADE {full.ade[row]:.2f} m, FDE {full.fde[row]:.2f} m" if full else ""))
            prediction_figure(test, k, {n: by_name[n].predictions[row] for n in shown},
                              args.out / f"prediction_{s}.png", title)
    print(md)
    for t in targets:
        print(t)
    return 0


def run(args: argparse.Namespace) -> int:
    check_outputs(args)
    if args.eval_command == "prediction":
        return _prediction(args)
    from offroad.commands.eval_weights import WEIGHT_COMMANDS, run_weight_command

    if args.eval_command in WEIGHT_COMMANDS or args.eval_command in ("timing", "closedloop"):
        return run_weight_command(args)
    raise ValueError(f"unknown eval subcommand {args.eval_command!r}")
