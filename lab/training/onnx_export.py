"""ONNX export of a CNN-LSTM in the two halves the streaming predictor runs (encoder: one map stack ->
its encoding, batch dimension dynamic; temporal: T encodings -> H points), plus predictor.json with the
config and metrics. onnxruntime then runs it without torch (planning/prediction/onnx_backend.py).

Exported with torch's TorchScript-based exporter (``dynamo=False``; the newer one needs onnxscript),
opset 17. ``export_onnx`` checks the files against torch on a seeded random input and refuses to keep
an export that differs by more than ``tolerance``.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import torch
from torch import nn

from lab.training.cnn_lstm import CnnLstm
from planning.prediction.onnx_backend import CONFIG_FILE, ENCODER_FILE, TEMPORAL_FILE, OnnxBackend

OPSET = 17


class _Temporal(nn.Module):
    def __init__(self, model: CnnLstm):
        super().__init__()
        self.model = model

    def forward(self, encodings: torch.Tensor) -> torch.Tensor:
        return self.model.predict_from_encodings(encodings)


def export_onnx(model: CnnLstm, directory, metrics: dict | None = None, tolerance: float = 1e-5) -> float:
    """Write the ONNX pair to ``directory``; return the largest |onnxruntime − torch| found."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    model = model.eval()
    c = model.config
    maps = torch.zeros(1, len(c.channels), *c.map_shape)
    encodings = torch.zeros(1, c.history_steps, c.feature_dim)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the exporter's deprecation and RNN-batch notices
        torch.onnx.export(model.encoder, (maps,), directory / ENCODER_FILE, input_names=["maps"],
                          output_names=["encoding"], dynamic_axes={"maps": {0: "batch"}, "encoding": {0: "batch"}},
                          opset_version=OPSET, dynamo=False)
        torch.onnx.export(_Temporal(model), (encodings,), directory / TEMPORAL_FILE, input_names=["encodings"],
                          output_names=["points"], opset_version=OPSET, dynamo=False)
    (directory / CONFIG_FILE).write_text(json.dumps({"config": c.model_dump(mode="json"), "metrics": metrics or {}},
                                                    indent=1))
    err = onnx_vs_torch(model, OnnxBackend(directory, threads=1))
    if not err <= tolerance:
        for name in (ENCODER_FILE, TEMPORAL_FILE, CONFIG_FILE):
            (directory / name).unlink()
        raise ValueError(f"ONNX export differs from torch by {err:.3g} > {tolerance:g}; files removed")
    return err


def onnx_vs_torch(model: CnnLstm, backend: OnnxBackend, seed: int = 0) -> float:
    """Largest |difference| (metres) of the predicted points on seeded inputs drawn around the training
    statistics (channel mean ± 3 std): onnxruntime end to end (its encodings into its temporal network)
    and its temporal network on torch's encodings, each against torch. The encodings themselves are
    intermediate features of arbitrary scale (|e| up to ~14 on the shipped model), where float32 rounding
    in another summation order alone is ~1e-5 absolute (1e-6 relative); the outputs are what must agree."""
    c = model.config
    rng = np.random.default_rng(seed)
    mean = np.asarray(c.channel_mean or [0.0] * len(c.channels), np.float32)[:, None, None]
    std = np.asarray(c.channel_std or [1.0] * len(c.channels), np.float32)[:, None, None]
    stacks = (mean + 3 * std * rng.standard_normal((c.history_steps, len(c.channels), *c.map_shape))).astype(np.float32)
    with torch.inference_mode():
        enc_torch = model.encode(torch.from_numpy(stacks)).numpy()
        pts_torch = model.predict_from_encodings(torch.from_numpy(enc_torch)[None])[0].numpy()
    enc_onnx = np.stack([backend.encode(s) for s in stacks])
    end_to_end = backend.predict(enc_onnx)
    temporal = backend.predict(enc_torch)
    return float(max(np.abs(end_to_end - pts_torch).max(), np.abs(temporal - pts_torch).max()))
