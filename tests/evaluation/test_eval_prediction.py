"""`offroad eval prediction`: the paper's ADE/FDE table end to end on the shared MANNED dataset with
tiny models (tests/conftest.py), the ratio arithmetic, and the target check."""

from __future__ import annotations

import csv
import json
import shutil

import pytest

from lab.evaluation.prediction_eval import check_targets
from lab.evaluation.prediction_methods import seed_model_paths
from lab.training.inference import constant_velocity, predict
from lab.training.metrics import ade_fde
from lab.training.model_file import load_model
from offroad.main import main

TINY = "width = 4\nfeature_dim = 16\nlstm_hidden = 16\nnormalisation_frames = 32\n"


@pytest.fixture(scope="module")
def tiny_models(manned_dataset, tmp_path_factory):
    """Every method of the table trained by `offroad eval prediction --train` (tiny, one epoch): the
    directory, the TOML and the table's output directory."""
    root = tmp_path_factory.mktemp("tiny_models")
    cfg = root / "tiny.toml"
    cfg.write_text(TINY)
    models, out = root / "models", root / "out"
    assert main(["eval", "prediction", "--dataset", str(manned_dataset.root), "--models", str(models), "--out",
                 str(out), "--train", str(manned_dataset.root), "--config", str(cfg), "--epochs", "1",
                 "--no-progress"]) == 0
    return models, cfg, out


def test_eval_prediction_trains_the_missing_methods_and_writes_the_table(manned_dataset, tiny_models, tmp_path,
                                                                          capsys):
    models, cfg, out = tiny_models
    ds = str(manned_dataset.root)
    # without a training dataset a missing model is refused, naming the way to get it
    assert main(["eval", "prediction", "--dataset", ds, "--models", str(tmp_path / "empty"), "--out",
                 str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "no model for 'full'" in err and "pass --train DS to train it" in err
    printed = (out / "prediction.md").read_text()  # what the fixture's run printed: the table and the targets
    assert "| CNN-LSTM, all four maps (ours) |" in printed and "full model ADE" in printed
    rows = list(csv.DictReader(open(out / "prediction.csv")))
    overall = {r["method"]: r for r in rows if r["scenario"] == "all"}
    # 1 full + 4 ablations + LSTM-only + constant velocity; scopes: all + base
    assert list(overall) == ["full", "without_elevation_m", "without_roughness_m2", "without_potential",
                             "without_momentum", "history_lstm", "constant_velocity"]
    assert len(rows) == 7 * 2
    for name in ("full", "without_potential", "history_lstm"):
        assert (models / name / "model.pt").exists()
    # the ratio column is ADE / ADE of LSTM-only (4 decimals in the CSV)
    r, base = overall["constant_velocity"], overall["history_lstm"]
    assert float(r["ade_vs_lstm_only"]) == pytest.approx(float(r["ade_m"]) / float(base["ade_m"]), abs=2e-4)
    assert float(base["ade_vs_lstm_only"]) == pytest.approx(1.0)
    # constant velocity's row is the baseline recomputed here on the validation samples
    idx = manned_dataset.indices("validation")
    ade, fde = ade_fde(constant_velocity(manned_dataset, idx), manned_dataset.samples["future_xy"][idx])
    assert float(r["ade_m"]) == pytest.approx(ade, abs=1e-4) and float(r["fde_m"]) == pytest.approx(fde, abs=1e-4)
    assert int(r["samples"]) == len(idx)
    # an ablation's row holds its ADE minus the full model's (paired, the same samples) and a 95 % interval
    ab, full = overall["without_potential"], overall["full"]
    assert float(ab["ade_minus_full_m"]) == pytest.approx(float(ab["ade_m"]) - float(full["ade_m"]), abs=2e-4)
    # its 21 validation samples are one block of ≤ 60: nothing to resample, so no interval, and the verdict says so
    assert ab["ade_minus_full_low_m"] == "nan" and ab["ade_minus_full_high_m"] == "nan"
    assert full["ade_minus_full_m"] == "" and "ADE − full (95 %)" in printed and "(one block: no interval)" in printed
    assert "too few samples to tell it from the test set's noise" in printed
    assert overall["full"]["paper_ade_m"] == "0.1360"  # the paper's figure next to ours
    # against the labels too: constant velocity vs the fitted labels, recomputed
    label_ade, _ = ade_fde(constant_velocity(manned_dataset, idx), manned_dataset.samples["label_xy"][idx])
    assert float(r["label_ade_m"]) == pytest.approx(label_ade, abs=1e-4)
    assert "The labels themselves" in (out / "prediction.md").read_text()
    js = json.loads((out / "prediction.json").read_text())
    assert js["samples"] == len(idx) and len(js["rows"]) == len(rows) and js["targets"][0].startswith("full model ADE")
    assert (out / "prediction_base.png").stat().st_size > 10_000
    assert "full model ADE" in (out / "prediction.md").read_text()
    # a second run finds every model (trained runs resume as finished): nothing retrained, same table
    assert main(["eval", "prediction", "--dataset", ds, "--models", str(models), "--out", str(out), "--train", ds,
                 "--config", str(cfg), "--epochs", "1", "--no-progress", "--no-figures", "--force"]) == 0
    again = {r["method"]: r for r in csv.DictReader(open(out / "prediction.csv")) if r["scenario"] == "all"}
    assert again == overall
    assert overall["full"]["seeds"] == "1" and overall["full"]["ade_seed_mean_m"] == ""
    assert "Over training seeds" not in printed


def test_methods_trained_with_more_seeds_are_compared_over_them(manned_dataset, tiny_models, tmp_path, capsys):
    trained, cfg, _ = tiny_models
    ds, models, out = str(manned_dataset.root), tmp_path / "models", tmp_path / "out"
    shutil.copytree(trained, models)
    common = ["--config", str(cfg), "--epochs", "1", "--no-progress"]
    # the full model trained a second time, with seed 1, beside the table's (seed 0)
    assert main(["train", ds, "--out", str(models / "full.seed1"), "--seed", "1", *common]) == 0
    assert seed_model_paths(models, "full") == [models / "full.seed1" / "model.pt"]
    assert main(["eval", "prediction", "--dataset", ds, "--models", str(models), "--out", str(out), "--train", ds,
                 *common, "--no-figures"]) == 0
    printed = capsys.readouterr().out
    overall = {r["method"]: r for r in csv.DictReader(open(out / "prediction.csv")) if r["scenario"] == "all"}
    full, ablation = overall["full"], overall["without_potential"]
    idx = manned_dataset.indices("validation")
    truth = manned_dataset.samples["future_xy"][idx]
    seed0 = ade_fde(predict(load_model(models / "full" / "model.pt")[0], manned_dataset, idx), truth)[0]
    seed1 = ade_fde(predict(load_model(models / "full.seed1" / "model.pt")[0], manned_dataset, idx), truth)[0]
    assert seed0 != pytest.approx(seed1, abs=1e-4)  # two seeds, two models
    # the table's row is seed 0's; the mean over seeds is (seed 0 + seed 1) / 2
    assert float(full["ade_m"]) == pytest.approx(seed0, abs=1e-4) and full["seeds"] == "2"
    assert float(full["ade_seed_mean_m"]) == pytest.approx((seed0 + seed1) / 2, abs=1e-4)
    # the ablation (one seed) against the full model's seed mean
    assert ablation["seeds"] == "1"
    assert float(ablation["ade_seeds_minus_full_m"]) == pytest.approx(
        float(ablation["ade_m"]) - (seed0 + seed1) / 2, abs=2e-4)
    assert "Over training seeds" in printed and f"| 2 | {seed0:.3f}, {seed1:.3f} |" in printed
    assert "over 1 and 2 training seeds (this row's, the full model's)" in printed
    js = json.loads((out / "prediction.json").read_text())
    assert js["seed_models"] == {"full": [str(models / "full.seed1" / "model.pt")]}


def test_seed_models_are_found_by_name_and_ordered_by_seed(tmp_path):
    for name in ("full.seed2.pt", "full.seed10.pt", "full.seed2x.pt", "fuller.seed1.pt", "without_momentum.seed1.pt"):
        (tmp_path / name).write_bytes(b"")
    (tmp_path / "full.seed3").mkdir()           # a run directory without a model yet: not a model
    (tmp_path / "full.seed2").mkdir()
    (tmp_path / "full.seed2" / "model.pt").write_bytes(b"")
    # seed 2's run directory wins over its file; 2 before 10 (numbers, not strings); no other names
    assert seed_model_paths(tmp_path, "full") == [tmp_path / "full.seed2" / "model.pt", tmp_path / "full.seed10.pt"]
    assert seed_model_paths(tmp_path / "absent", "full") == []


def test_targets_are_checked_against_the_lstm_only_row():
    rows = [{"method": "full", "scenario": "all", "ade_m": 0.3, "fde_m": 0.9, "ade_vs_lstm_only": 0.3 / 0.75,
             "fde_vs_lstm_only": 0.9 / 1.5},
            {"method": "without_potential", "scenario": "all", "ade_m": 0.35, "fde_m": 0.85},
            {"method": "history_lstm", "scenario": "all", "ade_m": 0.75, "fde_m": 1.5}]
    lines = check_targets(rows)
    # 0.3 / 0.75 = 0.40 ≤ 0.5: met; 0.9 / 1.5 = 0.60 > 0.5: not met
    assert lines[0] == "full model ADE 0.40 × LSTM-only (target ≤ 0.5): met"
    assert lines[1] == "full model FDE 0.60 × LSTM-only (target ≤ 0.5): NOT met"
    # the ablation is worse in ADE (0.35 > 0.3) but not in FDE (0.85 < 0.9)
    assert lines[2].endswith("NOT worse in both") and len(lines) == 3
