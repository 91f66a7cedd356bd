"""`offroad eval prediction`: the paper's ADE/FDE table end to end on the shared MANNED dataset with
tiny models (tests/conftest.py), the ratio arithmetic, and the target check."""

from __future__ import annotations

import csv
import json

import pytest

from planning.evaluation.prediction_eval import check_targets
from planning.prediction.inference import constant_velocity
from planning.prediction.metrics import ade_fde
from vehicle.cli.main import main


def test_eval_prediction_trains_the_missing_methods_and_writes_the_table(manned_dataset, tmp_path, capsys):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text("width = 4\nfeature_dim = 16\nlstm_hidden = 16\nnormalisation_frames = 32\n")
    ds = str(manned_dataset.root)
    models, out = tmp_path / "models", tmp_path / "out"
    # without a training dataset a missing model is refused, naming the way to get it
    assert main(["eval", "prediction", "--dataset", ds, "--models", str(models), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "no model for 'full'" in err and "pass --train DS to train it" in err
    assert main(["eval", "prediction", "--dataset", ds, "--models", str(models), "--out", str(out), "--train", ds,
                 "--config", str(cfg), "--epochs", "1", "--no-progress"]) == 0
    printed = capsys.readouterr().out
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
                 "--config", str(cfg), "--epochs", "1", "--no-progress", "--no-figures"]) == 0
    again = {r["method"]: r for r in csv.DictReader(open(out / "prediction.csv")) if r["scenario"] == "all"}
    assert again == overall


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
