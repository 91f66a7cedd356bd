"""The shipped predictor (planning/prediction/models/): what the issue asks of it, checked on the
files themselves — size, inputs, metrics, ONNX equal to torch, and better than the baselines on a
MANNED run the tests record (tests/conftest.py)."""

from __future__ import annotations

import json

import numpy as np

from lab.training.inference import constant_velocity, predict
from lab.training.metrics import ade_fde
from lab.training.model_file import load_model
from lab.training.onnx_export import onnx_vs_torch
from lab.training.result_models import RESULT_MODELS_DIR
from lab.training.result_models import result_model as shipped_model
from planning.prediction.onnx_backend import OnnxBackend
from planning.prediction.predictor_config import PredictorConfig
from planning.prediction.shipped import MODELS_DIR, shipped_onnx


def test_the_shipped_files_are_small_and_made_for_the_vehicles_maps():
    total = sum(p.stat().st_size for p in MODELS_DIR.rglob("*") if p.is_file())
    assert total <= 20 * 2 ** 20  # the 20 MB, every shipped file together
    model, metrics = load_model(shipped_model("full"), expect=PredictorConfig())  # 4 maps, T 5, H 60, 128²
    assert metrics["train_samples"] >= 20_000 and metrics["val_ade_m"] > 0
    for name in ("without_elevation_m", "without_roughness_m2", "without_potential", "without_momentum",
                 "history_lstm"):
        load_model(shipped_model(name))
    table = json.loads((RESULT_MODELS_DIR / "evaluation.json").read_text())
    assert {r["method"] for r in table["rows"]} >= {"full", "history_lstm", "constant_velocity"}


def test_the_shipped_onnx_equals_the_shipped_torch_model_within_1e_5():
    model, _ = load_model(shipped_model("full"))
    backend = OnnxBackend(shipped_onnx(), threads=2)
    assert backend.config == model.config
    # the predicted points (metres, up to ~20 m), onnxruntime end to end and on torch's encodings: measured
    # ≤ 1.9e-6 over seeds 0–5 (the encodings alone differ by float32 rounding, ~1e-5 absolute at |e| ≈ 14)
    assert max(onnx_vs_torch(model, backend, seed=s) for s in range(4)) <= 1e-5


def test_the_shipped_model_beats_constant_velocity_on_a_run_it_never_saw(manned_dataset):
    ds = manned_dataset  # `base` on a 200 m terrain of seed 0, recorded by the tests
    idx = np.arange(len(ds))
    truth = ds.samples["future_xy"][idx]
    model, _ = load_model(shipped_model("full"), expect=PredictorConfig())
    full = ade_fde(predict(model, ds, idx), truth)
    cv = ade_fde(constant_velocity(ds, idx), truth)
    assert full[0] < cv[0] and full[1] < cv[1], (full, cv)
