"""A trained predictor on disk: the weights with their PredictorConfig and metrics, one torch file.

``load_model(path, expect=...)`` refuses a file whose channels, T, H or map size differ from what the
caller will feed it, naming both; a file that is not a model is refused by name too.
"""

from __future__ import annotations

from pathlib import Path

import torch

from planning.prediction.cnn_lstm import CnnLstm
from planning.prediction.predictor_config import PredictorConfig

FORMAT = "offroad-pilot predictor 1"


class ModelFileError(ValueError):
    """A model file that is missing, not a model, or made for other inputs."""


def save_model(path, model: CnnLstm, metrics: dict | None = None) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"format": FORMAT, "config": model.config.model_dump(mode="json"), "state_dict": model.state_dict(),
                "metrics": metrics or {}}, path)
    return path


def load_model(path, expect: PredictorConfig | None = None) -> tuple[CnnLstm, dict]:
    """(model in eval mode, metrics). ``expect``: the inputs it will get (channels, T, H, map size)."""
    path = Path(path)
    if not path.exists():
        raise ModelFileError(f"{path}: no such model file")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - torch raises many kinds for a file that is not its own
        raise ModelFileError(f"{path}: not a model file ({type(exc).__name__}: {exc})") from exc
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        raise ModelFileError(f"{path}: not an {FORMAT!r} file")
    config = PredictorConfig(**blob["config"])
    if expect is not None:
        mine = (config.channels, config.history_steps, config.horizon_steps, tuple(config.map_shape))
        theirs = (expect.channels, expect.history_steps, expect.horizon_steps, tuple(expect.map_shape))
        if mine != theirs:
            raise ModelFileError(f"{path}: the model was trained for {config.describe()}; this configuration "
                                 f"feeds {expect.describe()}")
    model = CnnLstm(config)
    model.load_state_dict(blob["state_dict"])
    model.eval()
    return model, dict(blob.get("metrics", {}))
