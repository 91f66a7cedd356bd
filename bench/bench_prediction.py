"""Predictor speed per 10 Hz tick on 2 threads: the streaming predictor (encode the newest stack, LSTM
over the T cached encodings) in torch and in onnxruntime, against the peer that runs the whole
CNN-LSTM over all T stacks every tick (no caching; the paper's 108 ms network). p50 / p99 in ms.

Inputs: the validation map stacks of a dataset in order (``--dataset DS``) or, without one, seeded
random stacks around the model's channel statistics. Model: ``--model FILE``, else the torch model
``full.pt`` in planning/prediction/models/ where one has been put there (the repository ships only its
ONNX export, full_onnx/), else a fresh default-size network (the timing does not depend on the weights).

    python bench/bench_prediction.py [--dataset DS] [--model FILE] [--ticks 300] [--threads 2]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
import torch
from timing import timed

from lab.training.cnn_lstm import CnnLstm
from lab.training.model_file import load_model
from lab.training.onnx_export import export_onnx
from lab.training.torch_backend import TorchBackend
from planning.prediction.predictor_config import PredictorConfig
from planning.prediction.streaming_predictor import StreamingPredictor

SHIPPED = Path(__file__).resolve().parents[1] / "planning" / "prediction" / "models" / "full.pt"


def stacks_for(model: CnnLstm, dataset: str | None, n: int) -> np.ndarray:
    c = model.config
    if dataset:
        from lab.dataset.dataset_files import DatasetFiles
        from lab.training.inference import channel_index

        ds = DatasetFiles(dataset)
        idx = ds.indices("validation")[:n]
        ci = channel_index(ds, c.channels)
        return np.stack([ds.frames[int(ds.samples["run"][k])][int(ds.samples["frame"][k]), ci] for k in idx]
                        ).astype(np.float32)
    rng = np.random.default_rng(0)
    mean = np.asarray(c.channel_mean or [0.0] * len(c.channels), np.float32)[:, None, None]
    std = np.asarray(c.channel_std or [1.0] * len(c.channels), np.float32)[:, None, None]
    return (mean + std * rng.standard_normal((n, len(c.channels), *c.map_shape))).astype(np.float32)


def tick_times(step, stacks: np.ndarray) -> np.ndarray:
    k = iter(range(10 ** 9))
    return timed(lambda: step(stacks[next(k) % len(stacks)]), repeats=len(stacks) * 2, warmup=10)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dataset")
    ap.add_argument("--model", type=Path)
    ap.add_argument("--ticks", type=int, default=300)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    path = a.model or (SHIPPED if SHIPPED.exists() else None)
    if path:
        model, _ = load_model(path)
    else:
        torch.manual_seed(0)
        model = CnnLstm(PredictorConfig()).eval()
    stacks = stacks_for(model, a.dataset, a.ticks // 2)
    c = model.config
    print(f"model: {path or 'fresh default-size network'} — {c.describe()}, width {c.width}, "
          f"{sum(p.numel() for p in model.parameters()):,} parameters; {a.threads} threads")
    rows = []
    torch_stream = StreamingPredictor(TorchBackend(model, threads=a.threads))
    rows.append(("streaming, torch", tick_times(lambda s: torch_stream.step(s, 0), stacks)))
    with tempfile.TemporaryDirectory() as d:
        export_onnx(model, d)
        onnx_stream = StreamingPredictor.from_onnx(d, threads=a.threads)
        rows.append(("streaming, onnxruntime", tick_times(lambda s: onnx_stream.step(s, 0), stacks)))
    window: list[np.ndarray] = []

    def full_pass(s):
        window.append(s)
        del window[:-c.history_steps]
        with torch.inference_mode():
            model(torch.from_numpy(np.stack(window))[None])

    rows.append(("peer: all T stacks every tick, torch", tick_times(full_pass, stacks)))
    peer = float(np.median(rows[-1][1]))
    print(f"{'per tick':40s} {'p50 ms':>8s} {'p99 ms':>8s} {'peer / this (p50)':>18s}")
    for name, t in rows:
        print(f"{name:40s} {np.median(t):8.2f} {np.percentile(t, 99):8.2f} {peer / np.median(t):18.2f}")
    print("target: ≤ 15 ms p99 per tick with caching (paper: 108 ms)")


if __name__ == "__main__":
    main()
