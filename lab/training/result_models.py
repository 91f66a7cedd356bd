"""The trained predictors kept with the results (docs/results/models/): the CNN-LSTM the onboard ONNX
export was made from (``full``), the map ablations and the LSTM-only baseline of the paper's table. They
belong to the results, not to the vehicle install: they are read from a checkout."""

from __future__ import annotations

from pathlib import Path

RESULT_MODELS_DIR = Path(__file__).resolve().parents[2] / "docs" / "results" / "models"


def result_model(name: str = "full") -> Path:
    """Path of a result model file (``full``, ``without_<channel>``, ``history_lstm``)."""
    path = RESULT_MODELS_DIR / f"{name}.pt"
    if not path.exists():
        known = sorted(p.stem for p in RESULT_MODELS_DIR.glob("*.pt"))
        raise FileNotFoundError(f"no result model {name!r} in {RESULT_MODELS_DIR}; kept: {', '.join(known) or 'none'}")
    return path
