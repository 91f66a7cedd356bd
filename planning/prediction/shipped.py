"""The models that ship with the package (planning/prediction/models/): the CNN-LSTM trained on the
simulated human's driving (``full``), the map ablations and the LSTM-only baseline of the paper's
table, and the CNN-LSTM as ONNX (``full_onnx/``). ``models/README.md`` says how they were made."""

from __future__ import annotations

from pathlib import Path

MODELS_DIR = Path(__file__).resolve().parent / "models"


def shipped_model(name: str = "full") -> Path:
    """Path of a shipped model file (``full``, ``without_<channel>``, ``history_lstm``)."""
    path = MODELS_DIR / f"{name}.pt"
    if not path.exists():
        known = sorted(p.stem for p in MODELS_DIR.glob("*.pt"))
        raise FileNotFoundError(f"no shipped model {name!r} in {MODELS_DIR}; shipped: {', '.join(known) or 'none'}")
    return path


def shipped_onnx() -> Path:
    """Directory of the shipped CNN-LSTM's ONNX files (for StreamingPredictor.from_onnx)."""
    return MODELS_DIR / "full_onnx"
