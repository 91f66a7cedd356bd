"""Predictions of a model (either kind) for dataset samples, in batches of consecutive samples that
share their encoded map stacks (lab/training/batches.py)."""

from __future__ import annotations

import numpy as np
import torch

from lab.dataset.dataset_files import DatasetFiles
from lab.training.batches import BatchInputs, batch_inputs, consecutive_chunks, mirror_frames, mirror_points
from lab.training.cnn_lstm import CnnLstm
from lab.training.history_lstm import HistoryLstm


def channel_index(ds: DatasetFiles, channels: list[str]) -> list[int]:
    missing = [c for c in channels if c not in ds.channels]
    if missing:
        raise ValueError(f"{ds.root}: the dataset has no map channel {', '.join(missing)} (it has "
                         f"{', '.join(ds.channels)})")
    return [ds.channels.index(c) for c in channels]


class BatchForward(torch.nn.Module):
    """A batch's forward pass as one module call: what DistributedDataParallel wraps (it synchronises the
    gradients of what runs through a module's forward)."""

    def __init__(self, model: CnnLstm | HistoryLstm):
        super().__init__()
        self.model = model

    def forward(self, *tensors: torch.Tensor) -> torch.Tensor:
        if isinstance(self.model, HistoryLstm):
            return self.model(tensors[0])
        frames, gather = tensors
        return self.model.predict_from_encodings(self.model.encode(frames)[gather])


def batch_tensors(model: CnnLstm | HistoryLstm, ds: DatasetFiles, samples: np.ndarray, mirror: bool = False,
                  inputs: BatchInputs | None = None) -> tuple[torch.Tensor, ...]:
    """The inputs of `BatchForward` for ``samples``, on the model's device: the ego histories, or the
    batch's distinct stacks and each sample's rows of them."""
    device = next(model.parameters()).device
    if isinstance(model, HistoryLstm):
        hist = ds.samples["history_xy"][samples]
        return (torch.from_numpy(mirror_points(hist) if mirror else np.asarray(hist, dtype=np.float32)).to(device),)
    if inputs is None:
        inputs = batch_inputs(ds, samples, channel_index(ds, model.config.channels))
    frames = mirror_frames(inputs.frames) if mirror else inputs.frames
    return torch.from_numpy(frames).to(device), torch.from_numpy(inputs.gather).to(device)


def forward_batch(model: CnnLstm | HistoryLstm, ds: DatasetFiles, samples: np.ndarray, mirror: bool = False,
                  inputs: BatchInputs | None = None) -> torch.Tensor:
    """(B, H, 2) predictions for ``samples`` (mirrored about x when ``mirror``: the inputs mirrored, the
    output in the mirrored frame)."""
    return BatchForward(model)(*batch_tensors(model, ds, samples, mirror, inputs))


def predict(model: CnnLstm | HistoryLstm, ds: DatasetFiles, idx: np.ndarray, chunk_len: int = 64) -> np.ndarray:
    """(len(idx), H, 2) predictions, in the order of ``idx``."""
    idx = np.asarray(idx)
    out = np.empty((len(idx), model.config.horizon_steps, 2), dtype=np.float64)
    position = {int(k): n for n, k in enumerate(idx)}
    model.eval()
    with torch.inference_mode():
        for chunk in consecutive_chunks(ds, idx, chunk_len):
            p = forward_batch(model, ds, chunk).cpu().numpy()
            for k, row in zip(chunk, p):
                out[position[int(k)]] = row
    return out


def constant_velocity(ds: DatasetFiles, idx: np.ndarray, window: int = 5) -> np.ndarray:
    """The constant-velocity baseline: the ego goes on at the mean velocity of its last ``window`` steps
    of ``history_xy`` (0.5 s), in a straight line."""
    hist = np.asarray(ds.samples["history_xy"][idx], dtype=np.float64)
    window = min(window, hist.shape[1] - 1)
    v = (hist[:, -1] - hist[:, -1 - window]) / window                       # m per step
    k = np.arange(1, ds.config.horizon_steps + 1, dtype=np.float64)
    return hist[:, -1][:, None, :] + k[None, :, None] * v[:, None, :]
