"""`offroad export-onnx MODEL.pt --out DIR`: the CNN-LSTM as encoder.onnx + temporal.onnx +
predictor.json for onnxruntime, checked against torch to 1e-5 (lab/training/onnx_export.py)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("model", type=Path, help="a model file from offroad train (DIR/model.pt)")
    p.add_argument("--out", type=Path, required=True, help="directory for the ONNX files")
    p.add_argument("--tolerance", type=float, default=1e-5, help="largest |onnxruntime − torch| accepted")


def run(args: argparse.Namespace) -> int:
    from lab.training.cnn_lstm import CnnLstm
    from lab.training.model_file import load_model
    from lab.training.onnx_export import export_onnx

    model, metrics = load_model(args.model)
    if not isinstance(model, CnnLstm):
        raise ValueError(f"{args.model}: a {model.kind} model; only the CNN-LSTM is exported")
    err = export_onnx(model, args.out, metrics, args.tolerance)
    print(f"offroad export-onnx: {args.out} (encoder.onnx, temporal.onnx, predictor.json); onnxruntime vs torch "
          f"max |difference| {err:.2g}")
    return 0
