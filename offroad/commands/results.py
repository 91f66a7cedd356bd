"""`offroad results [--work DIR] [--jobs N] [-- EVAL-ALL OPTIONS]`: docs/RESULTS.md from a clean checkout.

Collects what the page needs with the fixed seeds of lab/evaluation/configs/results.toml (the weight
experiments' collection and the prediction table's test set, each resumed where an earlier call
stopped), builds the test set's dataset, evaluates the kept models (docs/results/models/) on it and runs
`offroad eval all`, which writes the tables and figures under docs/results/ and the page. Each step is
an `offroad` command, printed before it runs; a finished step is not run again. The page prints this
command and the checked statements about its data (lab/evaluation/results_recipe.py). Options after
`--` go to `offroad eval all` (e.g. `-- --max-frames 50 --closedloop-seconds 0` for a quick page). Run it
in the checkout's root: the page, its tables and the kept models are found under docs/ there. The page
and a non-empty --out already exist in a checkout: replacing them is --force (checked before any step
runs); the work directory is the command's own: it is continued and needs no --force.
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from lab.evaluation.results_recipe import RECIPE_FILE, collection_step, data_statements, load_recipe

# Relative to the checkout it runs in, as the page prints them.
RESULTS_DIR = Path("docs/results")
DEFAULT_PAGE = Path("docs/RESULTS.md")
MODELS_DIR = RESULTS_DIR / "models"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--work", type=Path, default=Path("results_work"),
                   help="where the collections, the test dataset and the replays are kept (default results_work/)")
    p.add_argument("--jobs", type=int, default=2,
                   help="runs driven or replayed at once (collections, the weight experiments' replays, closed-loop "
                        "drives)")
    p.add_argument("--out", type=Path, default=RESULTS_DIR, help="tables and figures (default docs/results)")
    p.add_argument("--page", type=Path, default=DEFAULT_PAGE, help="the results page (default docs/RESULTS.md)")
    p.add_argument("--recipe", type=Path, default=RECIPE_FILE, help="the collections' TOML (default: the page's)")
    p.add_argument("--models", type=Path, default=MODELS_DIR, help="the prediction table's models (default: kept)")
    p.add_argument("--force", action="store_true", help="replace an existing --page and --out's tables and figures")
    p.add_argument("eval_all", nargs=argparse.REMAINDER, help="after --: options of `offroad eval all`")


def _command(args: argparse.Namespace, extra: list[str]) -> str:
    words = ["offroad", "results", "--work", str(args.work), "--jobs", str(args.jobs)]
    for name, default in (("out", RESULTS_DIR), ("page", DEFAULT_PAGE), ("recipe", RECIPE_FILE),
                          ("models", MODELS_DIR)):
        value = getattr(args, name)
        if Path(value).resolve() != Path(default).resolve():
            words += [f"--{name}", str(value)]
    if args.force:
        words.append("--force")
    return shlex.join(words + (["--", *extra] if extra else []))


def _run_step(argv: list[str]) -> None:
    from offroad.main import main

    print("offroad results:", shlex.join(["offroad", *argv]), flush=True)
    status = main(argv)
    if status != 0:
        raise ValueError(f"step `offroad {argv[0]}` failed with exit status {status}")


def run(args: argparse.Namespace) -> int:
    if args.jobs < 1:
        raise ValueError(f"--jobs must be >= 1, got {args.jobs}")
    extra = [a for a in args.eval_all if a != "--"]
    from foundation.output_file import check_output, check_output_directory

    check_output_directory(args.out, [args.work, args.recipe, args.models], args.force, replaced=False)
    check_output(args.page, [args.recipe], args.force, "--page")
    recipe = load_recipe(args.recipe)
    logs = args.work / "logs"
    evaluation = logs / "evaluation"
    tests = [logs / f"test{i}" for i in range(len(recipe.test))]
    for collection, out in [(recipe.evaluation, evaluation), *zip(recipe.test, tests)]:
        step = collection_step(collection, out, args.jobs)
        if step is not None:
            _run_step(step)
    dataset = args.work / "datasets" / "test"
    if not (dataset / "manifest.json").exists():
        _run_step(["dataset", "build", *map(str, tests), "--out", str(dataset), "--held-out", "--no-progress",
                   "--force"])  # no manifest: whatever a stopped build left there is replaced
    prediction = args.work / "prediction"
    if not (prediction / "prediction.md").exists():
        _run_step(["eval", "prediction", "--dataset", str(dataset), "--models", str(args.models), "--out",
                   str(prediction), "--no-progress", "--force"])  # no table yet: a stopped run's files are replaced
    statements = data_statements([evaluation, *tests])
    from offroad.main import build_parser

    argv = ["eval", "all", "--logs", str(evaluation), "--out", str(args.out), "--results", str(args.page),
            "--prediction", str(prediction), "--jobs", str(args.jobs), "--cache", str(args.work / "replays"),
            "--no-progress", *(["--force"] if args.force else []), *extra]
    print("offroad results:", shlex.join(["offroad", *argv]), flush=True)
    page_args = build_parser("eval").parse_args(argv)
    page_args.page_command = _command(args, extra)
    page_args.data_statements = statements
    return int(page_args._run(page_args) or 0)
