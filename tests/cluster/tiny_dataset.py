"""A small dataset in the built format (lab/dataset/dataset_files.py), drawn from a seeded generator."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from lab.dataset.dataset_builder import FORMAT
from lab.dataset.dataset_config import DatasetConfig
from lab.dataset.time_split import TRAIN, VALIDATION

CHANNELS = ["elevation_m", "roughness_m2"]
# A CNN-LSTM small enough to train on the tiny dataset in seconds: 3 chunks of up to 4 samples a batch, one
# torch thread (so a training's sums run in one order), 2 epochs
TINY_TRAINING_TOML = """width = 4
feature_dim = 8
lstm_hidden = 8
epochs = 2
patience = 10
chunk_len = 4
chunks_per_batch = 3
normalisation_frames = 16
threads = 1
"""
MAP_SHAPE = (64, 64)  # the smallest grid the AlexNet-style encoder takes down to one cell
CELL_M = 0.5


def write_tiny_dataset(root: Path, runs: int = 2, frames: int = 40, train_frames: int = 30, seed: int = 0) -> Path:
    """``runs`` runs of ``frames`` map stacks (T = 2, H = 4); in each run the samples of the first
    ``train_frames`` frames train, the rest validate. Maps, futures and histories are random."""
    rng = np.random.default_rng(seed)
    config = DatasetConfig(history_steps=2, horizon_steps=4, ego_history_steps=4)
    (root / "frames").mkdir(parents=True)
    names, rows = [], {k: [] for k in ("run", "frame", "split")}
    for r in range(runs):
        names.append(f"run{r}")
        maps = rng.normal(0.0, 1.0, (frames, len(CHANNELS), *MAP_SHAPE)).astype(np.float32)
        maps[:, 1] = np.abs(maps[:, 1]) * 1e-3  # roughness: m², positive
        np.save(root / "frames" / f"run{r}.npy", maps)
        for f in range(config.history_steps - 1, frames):
            rows["run"].append(r)
            rows["frame"].append(f)
            rows["split"].append(TRAIN if f < train_frames else VALIDATION)
    n = len(rows["run"])
    future = np.cumsum(rng.normal([1.0, 0.0], 0.2, (n, config.horizon_steps, 2)), axis=1).astype(np.float32)
    samples = {"run": np.array(rows["run"], np.int32), "frame": np.array(rows["frame"], np.int32),
               "split": np.array(rows["split"], np.int8), "t0_ns": np.arange(n, dtype=np.int64) * 100_000_000,
               "future_xy": future, "label_xy": future + rng.normal(0, 0.05, future.shape).astype(np.float32),
               "label_fit_m": np.full(n, 0.05, np.float32),
               "history_xy": rng.normal(0, 1, (n, config.ego_history_steps, 2)).astype(np.float32),
               "speed_mps": np.full(n, 2.0, np.float32), "yaw_rate_radps": np.zeros(n, np.float32),
               "block": np.array(rows["frame"], np.int32) // 10}
    np.savez(root / "samples.npz", **samples)
    (root / "manifest.json").write_text(json.dumps({
        "format": FORMAT, "config": config.model_dump(), "channels": CHANNELS, "map_shape": list(MAP_SHAPE),
        "cell_m": CELL_M, "map_origin_m": [-MAP_SHAPE[1] * CELL_M / 2, -MAP_SHAPE[0] * CELL_M / 2],
        "runs": [{"run": name, "scenario": "base"} for name in names]}))
    return root
