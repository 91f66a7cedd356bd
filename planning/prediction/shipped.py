"""The predictor that ships with the package: the CNN-LSTM trained on the simulated human's driving, as
ONNX (planning/prediction/models/full_onnx/, made by ``offroad export-onnx``; how it was trained:
docs/results/models/README.md)."""

from __future__ import annotations

from pathlib import Path

MODELS_DIR = Path(__file__).resolve().parent / "models"


def shipped_onnx() -> Path:
    """Directory of the shipped CNN-LSTM's ONNX files (for StreamingPredictor.from_onnx)."""
    return MODELS_DIR / "full_onnx"
