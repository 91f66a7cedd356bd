"""`offroad export-onnx MODEL.pt --out DIR`: the CNN-LSTM as encoder.onnx + temporal.onnx +
predictor.json for onnxruntime, checked against torch to 1e-5 (lab/training/onnx_export.py). The three
files are written into a temporary directory beside DIR and it is renamed into place only once they
pass the check, so DIR never holds a mixed or failed export; DIR is never the model's directory, nor an
existing non-empty directory without --force (foundation/output_file.py)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("model", type=Path, help="a model file from offroad train (DIR/model.pt)")
    p.add_argument("--out", type=Path, required=True,
                   help="directory for the ONNX files (written under a temporary name, renamed once checked)")
    p.add_argument("--force", action="store_true", help="replace --out if it exists and is not empty")
    p.add_argument("--tolerance", type=float, default=1e-5, help="largest |onnxruntime − torch| accepted")


def run(args: argparse.Namespace) -> int:
    from foundation.output_file import check_output_directory, output_directory
    from lab.training.cnn_lstm import CnnLstm
    from lab.training.model_file import load_model
    from lab.training.onnx_export import export_onnx

    check_output_directory(args.out, [args.model], args.force)
    model, metrics = load_model(args.model)
    if not isinstance(model, CnnLstm):
        raise ValueError(f"{args.model}: a {model.kind} model; only the CNN-LSTM is exported")
    with output_directory(args.out, [args.model], args.force) as tmp:
        err = export_onnx(model, tmp, metrics, args.tolerance)
    print(f"offroad export-onnx: {args.out} (encoder.onnx, temporal.onnx, predictor.json); onnxruntime vs torch "
          f"max |difference| {err:.2g}")
    return 0
