"""A trained predictor on disk: the weights with their configuration and metrics, one torch file.

Two kinds: ``cnn_lstm`` (the paper's network, PredictorConfig) and ``history_lstm`` (the LSTM-only
baseline, HistoryLstmConfig). ``load_model(path, expect=...)`` refuses a file of another kind, or a
CNN-LSTM whose channels, T, H or map size differ from what the caller will feed it, naming both; a
file that is not a model is refused by name too.
"""

from __future__ import annotations

from pathlib import Path

import torch

from lab.training.cnn_lstm import CnnLstm
from lab.training.history_lstm import HistoryLstm, HistoryLstmConfig
from planning.prediction.predictor_config import ModelFileError, PredictorConfig

FORMAT = "offroad-pilot predictor 1"
KINDS = {"cnn_lstm": (CnnLstm, PredictorConfig), "history_lstm": (HistoryLstm, HistoryLstmConfig)}


def save_model(path, model: CnnLstm | HistoryLstm, metrics: dict | None = None) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    blob = {"format": FORMAT, "kind": model.kind, "config": model.config.model_dump(mode="json"),
            "state_dict": model.state_dict(), "metrics": metrics or {}}
    tmp = path.with_name(path.name + ".part")
    torch.save(blob, tmp)
    tmp.replace(path)  # a crash while saving never leaves half a model under the real name
    return path


def _identity(config) -> tuple:
    if isinstance(config, PredictorConfig):
        return (list(config.channels), config.history_steps, config.horizon_steps, tuple(config.map_shape))
    return (config.ego_history_steps, config.horizon_steps)


def load_model(path, expect: PredictorConfig | HistoryLstmConfig | None = None) -> tuple[CnnLstm | HistoryLstm, dict]:
    """(model in eval mode, metrics). ``expect``: the inputs it will get (a CNN-LSTM: channels, T, H, map
    size; the history LSTM: history length and H)."""
    path = Path(path)
    if not path.exists():
        raise ModelFileError(f"{path}: no such model file")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - torch raises many kinds for a file that is not its own
        raise ModelFileError(f"{path}: not a model file ({type(exc).__name__}: {exc})") from exc
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        raise ModelFileError(f"{path}: not an {FORMAT!r} file")
    kind = blob.get("kind", "cnn_lstm")
    if kind not in KINDS:
        raise ModelFileError(f"{path}: a model of kind {kind!r}; this version reads {', '.join(KINDS)}")
    cls, config_cls = KINDS[kind]
    config = config_cls(**blob["config"])
    if expect is not None:
        if not isinstance(expect, config_cls):
            raise ModelFileError(f"{path}: a {kind} model ({config.describe()}); this caller needs a "
                                 f"{'cnn_lstm' if isinstance(expect, PredictorConfig) else 'history_lstm'} model")
        if _identity(config) != _identity(expect):
            raise ModelFileError(f"{path}: the model was trained for {config.describe()}; this configuration "
                                 f"feeds {expect.describe()}")
    model = cls(config)
    model.load_state_dict(blob["state_dict"])
    model.eval()
    return model, dict(blob.get("metrics", {}))
