"""`offroad results`: the recipe that regenerates docs/RESULTS.md, the checks behind what the page says about
its data, and the command end to end on the test collection (its collections complete, so nothing drives)."""

from __future__ import annotations

import json
import shutil

import pytest

from lab.evaluation.results_recipe import (
    TRAINING_FILE,
    CollectionRecipe,
    collection_step,
    data_statements,
    load_recipe,
    shared_with_training,
    training_seeds,
)
from offroad.commands.collect import run_seeds
from offroad.main import main


def _training_file(tmp_path, seeds=(7000,), runs=35):
    path = tmp_path / "training.json"
    path.write_text(json.dumps({"collections": [{"seed": s, "scenarios": 6} for s in seeds], "runs": runs}))
    return path


def _collection(path, seeds, complete=True):
    path.mkdir(parents=True)
    runs = [{"run": k, "scenario": "base", "terrain_seed": t, "human_seed": h} for k, (t, h) in enumerate(seeds)]
    (path / "collection.json").write_text(json.dumps({"runs": runs, "complete": complete}))
    return path


def test_the_training_seeds_are_every_seed_a_training_run_could_have_had(tmp_path):
    terrain, human = training_seeds(_training_file(tmp_path))
    # runs k = 0 … 34 over 6 scenarios: terrain 7000 + k // 6 = 7000 … 7005, human 7000 + k = 7000 … 7034
    assert terrain == set(range(7000, 7006)) and human == set(range(7000, 7035))


def test_a_shared_terrain_draw_or_human_seed_is_named_and_refused(tmp_path):
    training = _training_file(tmp_path)
    fresh = _collection(tmp_path / "fresh", [(8000, 8000), (8000, 8001)])
    assert shared_with_training([fresh], training) == []
    statements = data_statements([fresh], training)
    assert statements[0].startswith("No run of the 2 evaluation runs shares")
    assert statements[1].startswith("Measured on a machine with ") and statements[1].endswith(" cores.")
    reused = _collection(tmp_path / "reused", [(8000, 8000), (7003, 8001), (8001, 7034)])
    assert shared_with_training([reused], training) == ["reused run 1 (base: terrain 7003, human 8001)",
                                                        "reused run 2 (base: terrain 8001, human 7034)"]
    with pytest.raises(ValueError, match="share a terrain draw or human seed .*reused run 1"):
        data_statements([fresh, reused], training)


def test_the_pages_recipe_never_meets_the_kept_models_training_runs():
    recipe = load_recipe()
    terrain, human = training_seeds(TRAINING_FILE)
    for c in [recipe.evaluation, *recipe.test]:
        n = 6 if c.scenarios == ["all"] else len(c.scenarios)
        # up to 200 runs of each collection (the page's have 6, 12 and 2): none shares a seed with training
        seeds = [run_seeds(k, n, c.seed) for k in range(200)]
        assert not {t for t, _ in seeds} & terrain and not {h for _, h in seeds} & human


def test_a_collection_step_resumes_a_started_collection_and_skips_a_complete_one(tmp_path):
    recipe = CollectionRecipe(scenarios=["base"], minutes=1.0, seed=5)
    out = tmp_path / "c"
    fresh = collection_step(recipe, out, jobs=2)
    assert fresh == ["collect", "--scenarios", "base", "--minutes", "1", "--seed", "5", "--max-run-time", "300",
                     "--jobs", "2", "--out", str(out), "--no-progress"]
    _collection(out, [(5, 5)], complete=False)
    assert collection_step(recipe, out, jobs=2) == fresh + ["--resume"]
    (out / "collection.json").write_text(json.dumps({"runs": [], "complete": True}))
    assert collection_step(recipe, out, jobs=2) is None


def test_offroad_results_end_to_end_on_the_test_collection(manned_collection, tmp_path, capsys):
    work = tmp_path / "work"
    for name in ("evaluation", "test0"):  # both complete: the command drives nothing
        shutil.copytree(manned_collection, work / "logs" / name)
    recipe = tmp_path / "recipe.toml"
    recipe.write_text("[evaluation]\nminutes = 0.1\nseed = 0\n\n[[test]]\nscenarios = ['base']\nminutes = 0.1\nseed = 0\n")
    out, page = tmp_path / "results", tmp_path / "RESULTS.md"
    assert main(["results", "--work", str(work), "--jobs", "1", "--out", str(out), "--page", str(page),
                 "--recipe", str(recipe), "--", "--max-frames", "20", "--timing-seconds", "0",
                 "--closedloop-seconds", "0"]) == 0
    printed = capsys.readouterr().out
    # the three steps that were not done yet, each printed as the offroad command it is
    assert "offroad results: offroad dataset build" in printed and "--held-out" in printed
    assert "offroad results: offroad eval prediction" in printed and "offroad results: offroad eval all" in printed
    assert "offroad results: offroad collect" not in printed  # complete collections are not driven again
    text = page.read_text()
    assert (f"Regenerate this page from a clean checkout: `offroad results --work {work} --jobs 1 --out {out} "
            f"--page {page} --recipe {recipe} -- --max-frames 20 --timing-seconds 0 --closedloop-seconds 0`") in text
    # the manned collection's one run (terrain 0, human 0) meets no training seed: the checked statement
    assert "No run of the 2 evaluation runs shares a terrain draw or a human seed with the training" in text
    assert "## Human-like trajectory prediction (paper §5.2)" in text  # the kept models on the test set
    assert (work / "datasets" / "test" / "manifest.json").exists() and (work / "prediction" / "prediction.md").exists()
