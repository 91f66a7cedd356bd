"""The two halves of a CNN-LSTM that the onboard predictor calls each tick — encode one stack, run the
temporal part over the T cached encodings — from the exported ONNX files under onnxruntime."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from planning.prediction.predictor_config import ModelFileError, PredictorConfig

ENCODER_FILE, TEMPORAL_FILE, CONFIG_FILE = "encoder.onnx", "temporal.onnx", "predictor.json"


class OnnxBackend:
    """``directory`` written by ``export_onnx``: encoder.onnx, temporal.onnx and predictor.json."""

    def __init__(self, directory, threads: int = 2):
        import onnxruntime as ort

        directory = Path(directory)
        for name in (ENCODER_FILE, TEMPORAL_FILE, CONFIG_FILE):
            if not (directory / name).exists():
                raise ModelFileError(f"{directory}: no {name} (write one with: offroad export-onnx MODEL --out "
                                     f"{directory})")
        meta = json.loads((directory / CONFIG_FILE).read_text())
        self.config = PredictorConfig(**meta["config"])
        self.metrics = meta.get("metrics", {})
        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        # No spin-wait after a run: onnxruntime's pool otherwise spins for work on every thread after each
        # inference, taking CPU the 100 Hz control loop needs (docs/prediction.md, "Onboard inference").
        options.add_session_config_entry("session.intra_op.allow_spinning", "0")
        try:
            self._encoder = ort.InferenceSession(str(directory / ENCODER_FILE), options,
                                                 providers=["CPUExecutionProvider"])
            self._temporal = ort.InferenceSession(str(directory / TEMPORAL_FILE), options,
                                                  providers=["CPUExecutionProvider"])
        except Exception as exc:  # noqa: BLE001 - onnxruntime raises its own kinds for a bad file
            raise ModelFileError(f"{directory}: not a loadable ONNX model ({type(exc).__name__}: {exc})") from exc

    def encode(self, maps: np.ndarray) -> np.ndarray:
        return self._encoder.run(None, {"maps": maps[None]})[0][0]

    def predict(self, encodings: np.ndarray) -> np.ndarray:
        return self._temporal.run(None, {"encodings": np.ascontiguousarray(encodings[None])})[0][0]
