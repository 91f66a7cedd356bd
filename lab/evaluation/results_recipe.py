"""How docs/RESULTS.md is made from a clean checkout: the collections it needs (fixed seeds,
lab/evaluation/configs/results.toml), the prediction test set built from them, the prediction table of
the kept models (docs/results/models/) and `offroad eval all` — each step an `offroad` command line.

What the page says about its data is checked here, not typed: that no evaluation run shares a terrain
draw or a human seed with the collections the models were trained on (docs/results/models/training.json),
and the machine it ran on (its core count).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from pydantic import Field

from foundation.config import StrictModel, load_config
from lab.training.result_models import RESULT_MODELS_DIR

RECIPE_FILE = Path(__file__).parent / "configs" / "results.toml"
TRAINING_FILE = RESULT_MODELS_DIR / "training.json"


class CollectionRecipe(StrictModel):
    scenarios: list[str] = Field(["all"], min_length=1)
    minutes: float = Field(gt=0.0)
    seed: int = Field(ge=0)
    max_run_time_s: float = Field(300.0, gt=0.0)

    def argv(self, out: Path, jobs: int, resume: bool) -> list[str]:
        return (["collect", "--scenarios", *self.scenarios, "--minutes", f"{self.minutes:g}", "--seed", str(self.seed),
                 "--max-run-time", f"{self.max_run_time_s:g}", "--jobs", str(jobs), "--out", str(out),
                 "--no-progress"] + (["--resume"] if resume else []))


class ResultsRecipe(StrictModel):
    evaluation: CollectionRecipe
    test: list[CollectionRecipe] = Field(min_length=1)


def load_recipe(path: Path = RECIPE_FILE) -> ResultsRecipe:
    return load_config(path, ResultsRecipe)


def collection_complete(out: Path) -> bool:
    index = out / "collection.json"
    return index.exists() and bool(json.loads(index.read_text()).get("complete"))


def collection_step(recipe: CollectionRecipe, out: Path, jobs: int) -> list[str] | None:
    """The collect command for ``out`` (resuming a started one); None: it is complete."""
    if collection_complete(out):
        return None
    return recipe.argv(out, jobs, resume=(out / "collection.json").exists())


def training_seeds(training_file: Path = TRAINING_FILE) -> tuple[set[int], set[int]]:
    """(terrain seeds, human seeds) every training run could have had: run k of a collection started at
    seed S over n scenarios draws terrain S + k // n and human seed S + k (offroad/commands/collect.py), for
    k below the number of training runs (the file's ``runs``, all collections together)."""
    data = json.loads(training_file.read_text())
    runs = int(data["runs"])
    terrain, human = set(), set()
    for c in data["collections"]:
        s, n = int(c["seed"]), int(c["scenarios"])
        terrain |= {s + k // n for k in range(runs)}
        human |= {s + k for k in range(runs)}
    return terrain, human


def shared_with_training(collections: list[Path], training_file: Path = TRAINING_FILE) -> list[str]:
    """The evaluation runs (``collection.json`` entries of ``collections``) that share a terrain draw or a
    human seed with a training run, named; [] when none does."""
    terrain, human = training_seeds(training_file)
    shared = []
    for out in collections:
        for run in json.loads((out / "collection.json").read_text())["runs"]:
            if run["terrain_seed"] in terrain or run["human_seed"] in human:
                shared.append(f"{out.name} run {run['run']} ({run['scenario']}: terrain {run['terrain_seed']}, "
                              f"human {run['human_seed']})")
    return shared


def data_statements(collections: list[Path], training_file: Path = TRAINING_FILE) -> list[str]:
    """The page's statements about its data, each checked here; a shared run raises ValueError naming it."""
    shared = shared_with_training(collections, training_file)
    if shared:
        raise ValueError(f"evaluation runs share a terrain draw or human seed with the training collections "
                         f"({training_file.name}): {', '.join(shared)}")
    n = sum(len(json.loads((c / "collection.json").read_text())["runs"]) for c in collections)
    return [f"No run of the {n} evaluation runs shares a terrain draw or a human seed with the training collections "
            f"(docs/results/models/training.json; checked by lab/evaluation/results_recipe.py).",
            f"Measured on a machine with {os.cpu_count()} cores."]
