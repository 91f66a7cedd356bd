"""The predictor at 10 Hz onboard: each tick encodes only the newest map stack and runs the LSTM over
the last T cached encodings (the CNN is per stack, so older encodings stay valid), in ``step``. The
network runs exported, in onnxruntime (planning/prediction/onnx_backend.py); the offline tools can hand it
any backend with the same three members (lab/training/torch_backend.py)."""

from __future__ import annotations

from collections import deque
from pathlib import Path
from typing import Protocol

import numpy as np

from planning.prediction.onnx_backend import OnnxBackend
from planning.prediction.predictor_config import PredictorConfig
from planning.prediction.shipped import shipped_onnx


class PredictorBackend(Protocol):
    """The two halves of a CNN-LSTM: one stack (C, ny, nx) -> its encoding (F,); T encodings -> (H, 2)."""

    config: PredictorConfig

    def encode(self, maps: np.ndarray) -> np.ndarray: ...

    def predict(self, encodings: np.ndarray) -> np.ndarray: ...


class StreamingPredictor:
    def __init__(self, backend: PredictorBackend):
        self.backend = backend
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
        """The predictor of an exported ONNX directory; None: the shipped export. Anything else raises
        ValueError naming the path: the vehicle runs ONNX (``offroad export-onnx MODEL.pt --out DIR``)."""
        path = Path(path) if path is not None else shipped_onnx()
        if not path.is_dir():
            raise ValueError(f"{path}: not an exported ONNX directory; the vehicle runs the CNN-LSTM under "
                             f"onnxruntime (write one with: offroad export-onnx MODEL.pt --out DIR)")
        return cls.from_onnx(path, threads)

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
