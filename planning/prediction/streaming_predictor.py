"""The predictor at 10 Hz onboard: each tick encodes only the newest map stack and runs the LSTM over
the last T cached encodings (the CNN is per stack, so older encodings stay valid), in ``step``."""

from __future__ import annotations

from collections import deque

import numpy as np
import torch

from planning.prediction.cnn_lstm import CnnLstm


class StreamingPredictor:
    def __init__(self, model: CnnLstm, threads: int = 2):
        self.model = model.eval()
        torch.set_num_threads(threads)  # process-wide: set once, not on every tick
        c = model.config
        self._shape = (len(c.channels), *c.map_shape)
        self._cache: deque[torch.Tensor] = deque(maxlen=c.history_steps)
        self.rejected = 0

    def reset(self) -> None:
        """Forget the cached stacks (after a gap in the maps: the next T ticks fill it again)."""
        self._cache.clear()

    def step(self, maps: np.ndarray, now_ns: int) -> np.ndarray | None:
        """``maps`` (C, ny, nx), the newest stack -> (H, 2) predicted points in its ego frame, or None
        until T stacks are cached. A stack of another shape or with non-finite cells is counted in
        ``rejected`` and clears the cache (the sequence is broken), never raised."""
        a = np.asarray(maps, dtype=np.float32)
        if a.shape != self._shape or not np.all(np.isfinite(a)):
            self.rejected += 1
            self.reset()
            return None
        with torch.inference_mode():
            self._cache.append(self.model.encode(torch.from_numpy(a)[None])[0])
            if len(self._cache) < self._cache.maxlen:
                return None
            out = self.model.predict_from_encodings(torch.stack(list(self._cache))[None])[0]
        return out.numpy().astype(np.float64)
