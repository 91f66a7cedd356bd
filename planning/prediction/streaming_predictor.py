"""The predictor at 10 Hz onboard: each tick encodes only the newest map stack and runs the LSTM over
the last T cached encodings (the CNN is per stack, so older encodings stay valid), in ``step``. The
network runs in torch or, exported, in onnxruntime (planning/prediction/predictor_backends.py)."""

from __future__ import annotations

from collections import deque

import numpy as np

from planning.prediction.cnn_lstm import CnnLstm
from planning.prediction.predictor_backends import OnnxBackend, TorchBackend


class StreamingPredictor:
    def __init__(self, model: CnnLstm | TorchBackend | OnnxBackend, threads: int = 2):
        self.backend = TorchBackend(model, threads) if isinstance(model, CnnLstm) else model
        c = self.backend.config
        self.config = c
        self._shape = (len(c.channels), *c.map_shape)
        self._cache: deque[np.ndarray] = deque(maxlen=c.history_steps)
        self.rejected = 0

    @classmethod
    def from_onnx(cls, directory, threads: int = 2) -> "StreamingPredictor":
        return cls(OnnxBackend(directory, threads))

    @classmethod
    def from_path(cls, path=None, threads: int = 2) -> "StreamingPredictor":
        """The predictor of a model file (.pt: torch) or an exported directory (onnxruntime); None: the
        shipped ONNX export. A model that is not a CNN-LSTM on the maps (the history-only baseline)
        raises ValueError naming the file."""
        from pathlib import Path

        from planning.prediction.model_file import load_model
        from planning.prediction.shipped import shipped_onnx

        path = Path(path) if path is not None else shipped_onnx()
        if path.is_dir():
            return cls.from_onnx(path, threads)
        model = load_model(path)[0]
        if not isinstance(model, CnnLstm):
            raise ValueError(f"{path}: a {model.kind} model; the planner needs a CNN-LSTM on the maps")
        return cls(model, threads)

    def reset(self) -> None:
        """Forget the cached stacks (after a gap in the maps: the next T ticks fill it again)."""
        self._cache.clear()

    def step(self, maps: np.ndarray, now_ns: int) -> np.ndarray | None:
        """``maps`` (C, ny, nx), the newest stack -> (H, 2) predicted points in its ego frame, or None
        until T stacks are cached. A stack of another shape or with non-finite cells is counted in
        ``rejected`` and clears the cache (the sequence is broken), never raised."""
        a = np.ascontiguousarray(maps, dtype=np.float32)
        if a.shape != self._shape or not np.all(np.isfinite(a)):
            self.rejected += 1
            self.reset()
            return None
        self._cache.append(self.backend.encode(a))
        if len(self._cache) < self._cache.maxlen:
            return None
        return self.backend.predict(np.stack(self._cache)).astype(np.float64)
