"""`offroad eval prediction --train --jobs 2`: each missing method trained as a task of its own (lab/cluster),
the in-process run's models and table; a training stopped part way resumes from its checkpoint."""

from __future__ import annotations

import json
import shutil

import torch

from foundation.config import load_config
from foundation.output_file import resumable_directory_path
from lab.dataset.dataset_files import DatasetFiles
from lab.evaluation.prediction_methods import prediction_methods
from lab.training.train_config import TrainConfig
from lab.training.trainer import Trainer
from offroad.main import main
from tests.cluster.tiny_dataset import CHANNELS, TINY_TRAINING_TOML, write_tiny_dataset

# One torch thread in every training (TINY_TRAINING_TOML's, in-process and in each task: cores // jobs = 2 // 2
# = 1), so the sums run in one order and the models are equal to the bit.


def evaluate(ds, models, out, config, *extra: str) -> bytes:
    assert main(["eval", "prediction", "--dataset", str(ds), "--models", str(models), "--out", str(out), "--train",
                 str(ds), "--config", str(config), "--no-figures", "--no-progress", *extra]) == 0
    return (out / "prediction.csv").read_bytes()


def weights(run_dir) -> dict[str, torch.Tensor]:
    return torch.load(run_dir / "checkpoint.pt", map_location="cpu", weights_only=False)["model"]


def test_trainings_on_the_pool_are_the_in_process_ones_and_a_stopped_one_resumes(tmp_path):
    ds = write_tiny_dataset(tmp_path / "ds")
    config = tmp_path / "tiny.toml"
    config.write_text(TINY_TRAINING_TOML)
    serial = evaluate(ds, tmp_path / "serial", tmp_path / "serial_out", config)
    trained = sorted(p.name for p in (tmp_path / "serial").iterdir())
    # the full model, one ablation per channel of the dataset (2), the LSTM on the ego history
    assert trained == ["full", "history_lstm", "without_elevation_m", "without_roughness_m2"]

    models = tmp_path / "pool"
    models.mkdir()
    for name in ("full", "history_lstm"):  # two models already there (as shipped files): not trained again
        shutil.copy(tmp_path / "serial" / name / "model.pt", models / f"{name}.pt")
    # the roughness ablation stopped after its first epoch of two, in its build directory
    method = next(m for m in prediction_methods(CHANNELS, load_config(config, TrainConfig))
                  if m.name == "without_roughness_m2")
    stopped = resumable_directory_path(models / method.name)
    Trainer(DatasetFiles(ds), stopped, method.train.model_copy(update={"epochs": 1}), progress=False).run()
    first_epoch = json.loads((stopped / "history.json").read_text())
    assert len(first_epoch) == 1

    pool = evaluate(ds, models, tmp_path / "pool_out", config, "--jobs", "2")
    assert pool == serial  # the table, byte for byte
    assert sorted(p.name for p in models.iterdir()) == [  # each run renamed into place; no build directory left
        "full.pt", "history_lstm.pt", "without_elevation_m", "without_roughness_m2"]
    for name in ("without_elevation_m", "without_roughness_m2"):  # a task's model is the in-process one, to the bit
        ours, theirs = weights(models / name), weights(tmp_path / "serial" / name)
        assert ours.keys() == theirs.keys()
        assert all(torch.equal(ours[k], theirs[k]) for k in ours), name
    history = json.loads((models / method.name / "history.json").read_text())
    # resumed, not started again: epoch 1's record (its wall-clock seconds too) is the stopped run's, then epoch 2
    assert [r["epoch"] for r in history] == [1, 2] and history[0] == first_epoch[0]
