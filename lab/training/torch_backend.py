"""The CNN-LSTM run by torch behind the onboard predictor's interface, for the offline tools: replaying a
run with a model file (.pt) that was never exported, and comparing torch with its ONNX export."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from lab.training.cnn_lstm import CnnLstm
from lab.training.model_file import load_model
from planning.prediction.streaming_predictor import StreamingPredictor


class TorchBackend:
    def __init__(self, model: CnnLstm, threads: int = 2):
        self.model = model.eval()
        self.config = model.config
        torch.set_num_threads(threads)  # process-wide: set once, not on every tick

    def encode(self, maps: np.ndarray) -> np.ndarray:
        """(C, ny, nx) float32 -> (F,)."""
        with torch.inference_mode():
            return self.model.encode(torch.from_numpy(maps)[None])[0].numpy()

    def predict(self, encodings: np.ndarray) -> np.ndarray:
        """(T, F) oldest first -> (H, 2)."""
        with torch.inference_mode():
            return self.model.predict_from_encodings(torch.from_numpy(encodings)[None])[0].numpy()


def load_streaming_predictor(path=None, threads: int = 2) -> StreamingPredictor:
    """The streaming predictor of a model file (.pt: torch) or an exported directory (onnxruntime); None:
    the shipped ONNX export. A model that is not a CNN-LSTM on the maps (the history-only baseline) raises
    ValueError naming the file."""
    if path is None or Path(path).is_dir():
        return StreamingPredictor.from_path(path, threads)
    model = load_model(Path(path))[0]
    if not isinstance(model, CnnLstm):
        raise ValueError(f"{path}: a {model.kind} model; the planner needs a CNN-LSTM on the maps")
    return StreamingPredictor(TorchBackend(model, threads))
